"""What both laser-spot detectors share: input checks, the search window, the candidates'
ranking and their verification (:mod:`.verify`).

:class:`~virtual_borders.detection.reference.ReferenceDetector` (every stage on every pixel,
the readable specification) and :class:`~virtual_borders.detection.LaserSpotDetector` (the
compiled fast path) subclass :class:`WindowedDetector` and supply only ``_find``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.detection.config import DEFAULT_CONFIG, DetectorConfig, SpotDetection
from virtual_borders.detection.depth import MAX_RADIUS_PX, check_depth
from virtual_borders.detection.peaks import BLOB, Proposals, merged, peak_candidates
from virtual_borders.detection.scale import WorkingFrame, to_working
from virtual_borders.detection.stages import Geometry, rank
from virtual_borders.detection.verify import Verifier, default_verifier, verify
from virtual_borders.errors import DetectionError

__all__ = ["WindowedDetector", "WorkingWindow", "check_frame", "search_window"]


@dataclass(frozen=True, eq=False)
class WorkingWindow:
    """Where a detector looks: the frame's working copy (:mod:`.scale`), the searched window
    (x0, y0, x1, y1) in its pixels, and the depth, intrinsics and mount at that size."""

    work: WorkingFrame
    rect: tuple[int, int, int, int]
    geometry: Geometry


def check_frame(
    bgr: npt.NDArray[np.generic[object]],
    depth: npt.NDArray[np.generic[object]] | None,
    camera_info: CameraInfo | None,
) -> npt.NDArray[np.uint8]:
    """The colour frame as a C-contiguous uint8 (H, W, 3) array; raises DetectionError for a
    bad frame, a depth image of another size or intrinsics of another size."""
    if not isinstance(bgr, np.ndarray) or bgr.dtype != np.uint8:
        raise DetectionError("the colour image must be a uint8 numpy array")
    if bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.shape[0] < 1 or bgr.shape[1] < 1:
        raise DetectionError(f"the colour image must be (H, W, 3) BGR, got shape {bgr.shape}")
    h, w = bgr.shape[:2]
    if depth is not None:
        check_depth(depth, (h, w))
    if camera_info is not None and (camera_info.width, camera_info.height) != (w, h):
        raise DetectionError(
            f"camera info is {camera_info.width}x{camera_info.height} but the image is {w}x{h}"
        )
    return np.ascontiguousarray(bgr, dtype=np.uint8)


def search_window(
    shape: tuple[int, int], near: tuple[float, float] | None, config: DetectorConfig
) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) searched: the whole frame, or the ``search_window_px`` square centred
    on the pixel nearest ``near``, clipped to the frame."""
    h, w = shape
    size = config.search_window_px
    if near is None or size is None:
        return 0, 0, w, h
    u, v = near
    if not (np.isfinite(u) and np.isfinite(v)):
        raise DetectionError(f"near must be finite pixel coordinates, got {near}")
    cu, cv = int(np.floor(u + 0.5)), int(np.floor(v + 0.5))
    half = size // 2
    x0, y0 = min(max(0, cu - half), w), min(max(0, cv - half), h)
    x1, y1 = max(min(w, cu - half + size), x0), max(min(h, cv - half + size), y0)
    return x0, y0, x1, y1


class WindowedDetector:
    """What both detectors share: input checks, the optional search window, ranking and
    verification.

    A subclass supplies ``_find(image, x0, y0, geometry)``: the candidates of ``image``, a
    window of the frame starting at pixel (x0, y0), in whole-frame pixel coordinates.
    """

    def __init__(
        self, config: DetectorConfig = DEFAULT_CONFIG, verifier: Verifier | None = None
    ) -> None:
        """``verifier``: the verification model (default: the shipped one); none at all when
        ``config.verify`` is False."""
        self.config = config
        self.verifier = (verifier or default_verifier()) if config.verify else None
        # the paper's pipeline on the same window (keep_default_detection)
        self._paper = (
            type(self)(replace(DEFAULT_CONFIG, hue_ranges=config.hue_ranges))
            if config.keep_default_detection
            else None
        )

    def reads(
        self, shape: tuple[int, int], near: tuple[float, float]
    ) -> tuple[int, int, int, int] | None:
        """The pixels (x0, y0, x1, y1; may reach beyond the frame) of an (H, W) frame that
        :meth:`candidates` with ``near`` reads, colour and depth: the search window, which it
        treats as an image of its own, widened by the largest depth window read round a
        candidate (:data:`.depth.MAX_RADIUS_PX`, the metric filter's). None when it may read
        anywhere: no search window, a verifier (its patches and rings reach beyond the
        window), the peak proposal, the paper's detection alongside, the red path, or a
        working copy of another size (made from the whole frame). Kept beside the code that
        reads, so that a reader that renders frames lazily asks for the right pixels; the
        simulator's poisoned-pixel tests (tests/sim/test_region_teaching.py) fail if it does
        not hold.

        >>> LaserSpotDetector().reads((480, 640), (320.0, 240.0))
        (228, 148, 412, 332)
        >>> LaserSpotDetector(DetectorConfig.verified()).reads((480, 640), (320.0, 240.0))
        """
        cfg = self.config
        h, w = shape
        if (
            cfg.search_window_px is None
            or cfg.verify
            or cfg.peak_offset is not None
            or cfg.keep_default_detection
            or cfg.red_path
            or (cfg.working_width_px is not None and w > cfg.working_width_px)
        ):
            return None
        x0, y0, x1, y1 = search_window((h, w), near, cfg)
        m = MAX_RADIUS_PX
        return x0 - m, y0 - m, x1 + m, y1 + m

    def detect(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None = None,
        camera_info: CameraInfo | None = None,
        *,
        near: tuple[float, float] | None = None,
        mount: CameraMount | None = None,
    ) -> SpotDetection | None:
        """The brightest blob that passed every stage, or None."""
        found = self.candidates(bgr, depth, camera_info, near=near, mount=mount)
        return found[0] if found else None

    def candidates(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None = None,
        camera_info: CameraInfo | None = None,
        *,
        near: tuple[float, float] | None = None,
        mount: CameraMount | None = None,
    ) -> list[SpotDetection]:
        """Every blob that passed every stage and the verifier, best first (the verifier's
        score; without one: brightest first). A frame wider than ``working_width_px`` is
        searched at that width and the results mapped back to its pixels (:mod:`.scale`)."""
        win = self._working_window(bgr, depth, camera_info, near, mount)
        x0, y0, x1, y1 = win.rect
        if x1 <= x0 or y1 <= y0:
            return []
        found, sources = self._merged(win)
        kept = verify(win.work.bgr, found, self.verifier, win.geometry, sources)
        return [win.work.to_original(d) for d in kept]

    def proposed(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None = None,
        camera_info: CameraInfo | None = None,
        *,
        near: tuple[float, float] | None = None,
        mount: CameraMount | None = None,
    ) -> tuple[list[SpotDetection], list[int], Geometry]:
        """What the verifier is handed: the candidates (in the pixels of the frame's working
        copy, :mod:`.scale`), where each came from (:data:`.peaks.BLOB`, ``PEAK``,
        ``PAPER``) and the geometry at that size (for training the verifier)."""
        win = self._working_window(bgr, depth, camera_info, near, mount)
        x0, y0, x1, y1 = win.rect
        if x1 <= x0 or y1 <= y0:
            return [], [], win.geometry
        found, sources = self._merged(win)
        return found, sources or [BLOB] * len(found), win.geometry

    def _merged(self, win: WorkingWindow) -> tuple[list[SpotDetection], list[int] | None]:
        """The capped candidate list and its sources (None: blobs only, no peak proposal and
        no paper detection asked for)."""
        proposals = self._proposals(win)
        if self.config.peak_offset is None and self._paper is None:
            return proposals.blobs[: self.config.max_candidates], None
        return merged(proposals, self.config.max_candidates)

    def _proposals(self, win: WorkingWindow) -> Proposals:
        """Every proposal of the searched window, in working-copy pixels: the blobs (ranked,
        brightest first), the peaks (strongest first) and the paper pipeline's detection."""
        x0, y0, x1, y1 = win.rect
        window = win.work.bgr[y0:y1, x0:x1]
        # a blob both paths found (or two regions saw) counts once
        blobs = rank(list(dict.fromkeys(self._find(window, x0, y0, win.geometry))))
        paper: list[SpotDetection] = []
        if self._paper is not None:
            paper = rank(self._paper._find(window, x0, y0, win.geometry))[:1]
        peaks = self._peaks(window, (x0, y0), self.config, win.geometry)
        return Proposals(blobs, peaks, paper)

    def _peaks(
        self,
        image: npt.NDArray[np.uint8],
        origin: tuple[int, int],
        config: DetectorConfig,
        geometry: Geometry,
    ) -> list[SpotDetection]:
        """The peak proposals of ``image`` (:func:`~virtual_borders.detection.peaks.
        peak_candidates`, compiled); the reference detector overrides it with the readable
        version."""
        return peak_candidates(image, origin, config, geometry)

    def _working_window(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None,
        camera_info: CameraInfo | None,
        near: tuple[float, float] | None,
        mount: CameraMount | None,
    ) -> WorkingWindow:
        """The checked frame's working copy, the window searched in it and its geometry:
        what ``candidates`` and ``debug_masks`` both start from."""
        work = to_working(
            check_frame(bgr, depth, camera_info),
            depth,
            camera_info,
            near,
            self.config.working_width_px,
        )
        rect = search_window(work.bgr.shape[:2], work.near, self.config)
        return WorkingWindow(work, rect, Geometry(work.depth, work.camera_info, mount))

    def _find(
        self, image: npt.NDArray[np.uint8], ox: int, oy: int, geometry: Geometry
    ) -> list[SpotDetection]:
        raise NotImplementedError
