"""The straightforward detector: every stage over the whole frame (or the whole search window).

It is the yardstick of the fast :class:`~virtual_borders.detection.LaserSpotDetector`: tests
check that both give the same detections and ``benchmarks/bench_detection.py`` measures the
speed-up. It is also what ``debug_masks`` shows.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.detection.config import DEFAULT_CONFIG, DetectorConfig, SpotDetection
from virtual_borders.detection.depth import check_depth
from virtual_borders.detection.stages import (
    Geometry,
    StageMasks,
    compute_stages,
    evaluate_blob,
    rank,
)
from virtual_borders.errors import DetectionError

__all__ = [
    "ReferenceDetector",
    "WindowedDetector",
    "check_frame",
    "search_window",
    "whole_frame_candidates",
]


def check_frame(
    bgr: npt.NDArray[np.generic],
    depth: npt.NDArray[np.generic] | None,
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


def whole_frame_candidates(
    bgr: npt.NDArray[np.uint8],
    crop_x: int,
    crop_y: int,
    config: DetectorConfig,
    geometry: Geometry,
) -> tuple[StageMasks, list[SpotDetection]]:
    """All stages over ``bgr`` (which starts at (crop_x, crop_y) of the frame); unranked.

    Straightforward: every blob within the area limits goes through every filter.
    """
    stages = compute_stages(bgr, config)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(stages.combined, connectivity=8)
    areas = stats[:, cv2.CC_STAT_AREA]
    ok = (areas >= config.min_area_px) & (areas <= config.max_area_px)
    ok[0] = False
    found: list[SpotDetection] = []
    for label in np.flatnonzero(ok):
        x, y, w, h = (int(s) for s in stats[label, :4])
        blob = (labels[y : y + h, x : x + w] == label).astype(np.uint8)
        det = evaluate_blob(
            blob, stages, (x, y), (crop_x, crop_y), config=config, geometry=geometry
        )
        if det is not None:
            found.append(det)
    return stages, found


class WindowedDetector:
    """What both detectors share: input checks, the optional search window, ranking.

    A subclass supplies ``_find(image, x0, y0, geometry)``: the candidates of ``image``, a
    window of the frame starting at pixel (x0, y0), in whole-frame pixel coordinates.
    """

    def __init__(self, config: DetectorConfig = DEFAULT_CONFIG) -> None:
        self.config = config

    def detect(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic] | None = None,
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
        depth: npt.NDArray[np.generic] | None = None,
        camera_info: CameraInfo | None = None,
        *,
        near: tuple[float, float] | None = None,
        mount: CameraMount | None = None,
    ) -> list[SpotDetection]:
        """Every blob that passed every stage, brightest first."""
        frame = check_frame(bgr, depth, camera_info)
        x0, y0, x1, y1 = search_window(frame.shape[:2], near, self.config)
        if x1 <= x0 or y1 <= y0:
            return []
        geometry = Geometry(depth, camera_info, mount)
        return rank(self._find(frame[y0:y1, x0:x1], x0, y0, geometry))

    def _find(
        self, image: npt.NDArray[np.uint8], ox: int, oy: int, geometry: Geometry
    ) -> list[SpotDetection]:
        raise NotImplementedError


class ReferenceDetector(WindowedDetector):
    """Same interface and results as the fast detector, with every stage on every pixel."""

    def _find(
        self, image: npt.NDArray[np.uint8], ox: int, oy: int, geometry: Geometry
    ) -> list[SpotDetection]:
        _, found = whole_frame_candidates(image, ox, oy, self.config, geometry)
        return found
