"""The fast laser-spot detector: the paper's stages, run only where a spot can be.

Where the time goes: a straightforward detector converts every pixel to HSV, box-filters V and
labels the whole mask, several milliseconds per 640 x 480 frame on one core. Almost all of that
is wasted, because a surviving blob must have its centre on a pixel with V >= ``min_value``
that is in the colour-or-core mask (a "seed"; V is the largest of B, G, R). So one compiled
read of the frame marks the 16 x 16 cells that hold a seed (:func:`~.kernels.seed_cells`: the
largest byte of each column per band of cells, SIMD; only where it reaches ``min_value`` a
necessary test in bytes, then the HSV verdict at the pixels that pass it). Groups of such
cells, padded, become rectangles (:mod:`.regions`), and each goes through
:func:`~.kernels.region_spots`: V over the rectangle plus half the box window, its exact box
mean (integer running sums, rounded as ``cv2.blur`` rounds), the contrast and colour tests
converting only the locally bright pixels to HSV, and the blobs labelled and filtered from
the AND mask's pixels (:mod:`.blobs`). When the rectangles (without the box window's
margins; the red path's below with them, its box means being OpenCV's) would cover more than
``full_frame_fraction`` of the frame, the whole frame is one rectangle. All of that is one
compiled call per frame (:func:`~.kernels.frame_spots`); a rectangle whose blob may continue
beyond its edge comes back, and is grown and run again from here. With the red path on
(``verified()``), whose blobs need no colour, the cells are V's own
(:func:`~.regions.value_and_hot_cells`) and the rectangles go through :mod:`.masks`. The
results are exactly those of :class:`~virtual_borders.detection.reference.ReferenceDetector`
(tests check it, down to the last bit of every float).
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection import kernels
from virtual_borders.detection.base import WindowedDetector, check_frame
from virtual_borders.detection.blobs import (
    FastParams,
    _depth_params,
    blob_spots,
    fast_params,
    frame_spots,
    region_spots,
)
from virtual_borders.detection.camera import CameraInfo, CameraMount, kinect_camera_info
from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.masks import rect_masks
from virtual_borders.detection.reference import whole_frame_candidates
from virtual_borders.detection.regions import (
    Rect,
    area_px,
    grown,
    seed_regions,
    value_and_hot_cells,
)
from virtual_borders.detection.stages import Geometry, rank
from virtual_borders.detection.verify import FEATURES, default_verifier

__all__ = ["LaserSpotDetector"]

Floats = npt.NDArray[np.float64]
_ROWS = 256  # the direct path's room for detections (more: a second call with room for all)
_NO_DEPTH = np.zeros((1, 1), np.uint16)  # frame_detections' depth argument without depth


class LaserSpotDetector(WindowedDetector):
    """Finds the laser spot in BGR uint8 frames (see the module docstring for how, fast).

    ``detect`` gives the brightest candidate or None; ``candidates`` all of them, brightest
    first; ``debug_masks`` each stage's whole-frame mask. With ``depth`` (registered, uint16 mm
    or float32 m) and ``camera_info`` the metric diameter filter applies; with a ``mount`` too,
    spots off the floor plane are refused. ``near`` (u, v) restricts the search to the
    ``search_window_px`` square around it, treated as an image of its own.
    """

    _cached_params: tuple[DetectorConfig, FastParams] | None = None
    # the direct path's float parameters for the last (config, camera info, mount), found by
    # identity (a robot's frames share their camera info and mount objects), and whether the
    # camera needs the per-spot depth path (a mount and a distorted camera)
    _cached_floats: (
        tuple[DetectorConfig, CameraInfo | None, CameraMount | None, Floats, bool] | None
    ) = None

    def candidates(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None = None,
        camera_info: CameraInfo | None = None,
        *,
        near: tuple[float, float] | None = None,
        mount: CameraMount | None = None,
    ) -> list[SpotDetection]:
        """See :meth:`WindowedDetector.candidates`. The common case (the whole frame at its
        own size, blobs only: no verifier, no peak proposal, no paper detection, no red path)
        is one compiled call that returns the detections ranked, through the depth filters
        (:meth:`_direct`): the general path would give the same list (the window is the frame,
        the working copy is the frame itself and maps back unchanged, the merge of blobs alone
        is their ranked list cut at ``max_candidates``, and no verifier keeps them all) at
        about 80 us more a frame, a sixth of the detector's time."""
        cfg = self.config
        if (
            near is not None
            or self.verifier is not None
            or self._paper is not None
            or cfg.peak_offset is not None
        ):
            return super().candidates(bgr, depth, camera_info, near=near, mount=mount)
        image = check_frame(bgr, depth, camera_info)
        if cfg.working_width_px is not None and image.shape[1] > cfg.working_width_px:
            return super().candidates(bgr, depth, camera_info, near=near, mount=mount)
        if not cfg.red_path:
            return self._direct(image, depth, camera_info, mount)[: cfg.max_candidates]
        found = self._find(image, 0, 0, Geometry(depth, camera_info, mount))
        return rank(list(dict.fromkeys(found)))[: cfg.max_candidates]

    def debug_masks(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None = None,
        camera_info: CameraInfo | None = None,
        *,
        near: tuple[float, float] | None = None,
        mount: CameraMount | None = None,
    ) -> dict[str, npt.NDArray[np.uint8]]:
        """Each stage's mask over the searched area (0/255 uint8, in pipeline order):
        ``colour`` (hue/saturation/V, with the white core), ``bright`` (locally bright),
        ``combined`` (their AND), ``red`` (the red path's mask, only when it is on),
        ``accepted`` (the blobs that passed every filter). A frame
        wider than ``working_width_px`` is searched at that width and its masks enlarged to
        the frame's pixels (nearest neighbour)."""
        win = self._working_window(bgr, depth, camera_info, near, mount)
        work, (x0, y0, x1, y1) = win.work, win.rect
        stages, found = whole_frame_candidates(
            work.bgr[y0:y1, x0:x1], x0, y0, self.config, win.geometry
        )
        accepted = np.zeros_like(stages.combined)
        for mask in (stages.combined, stages.red):  # a red-path blob is one of the red mask
            _, labels = cv2.connectedComponents(mask, connectivity=8)
            for det in found:
                label = labels[math.floor(det.v + 0.5) - y0, math.floor(det.u + 0.5) - x0]
                if label > 0:
                    accepted[labels == label] = 255
        masks = {
            "colour": stages.colour | stages.core,
            "bright": stages.bright,
            "combined": stages.combined,
            **({"red": stages.red} if self.config.red_path else {}),
            "accepted": accepted,
        }
        if not work.scaled:
            return masks
        if near is None:  # back to the original frame's pixels
            size = (bgr.shape[1], bgr.shape[0])
        else:  # the searched window's size there
            size = (max(1, round((x1 - x0) / work.sx)), max(1, round((y1 - y0) / work.sy)))
        return {k: work.mask_to_original(m, size) for k, m in masks.items()}

    def warm_up(self) -> None:
        """Compile the detector's kernels now rather than on the first camera frame (numba
        compiles them on first use, about 11 s once per installation, then loads them from its
        disk cache): one small frame with a spot and a blob that outgrows its region, with
        uint16 and with float32 depth, with and without the red path and a distorted camera;
        the verifier's trees."""
        h, w = 240, 320  # large enough that the regions do not become the whole frame
        img = np.full((h, w, 3), 40, np.uint8)
        cv2.circle(img, (48, 48), 5, (40, 40, 250), -1)
        cv2.circle(img, (48, 48), 2, (255, 255, 255), -1)
        # a dim red disc around a white core: it outgrows its region, which then grows
        cv2.circle(img, (200, 40), 16, (20, 25, 180), -1)
        cv2.circle(img, (200, 40), 3, (255, 255, 255), -1)
        info = kinect_camera_info(w, h)
        mount = CameraMount(z_m=0.5, pitch_rad=0.55)
        red_path = LaserSpotDetector(
            replace(self.config, red_excess_offset=20, grey_offset=20, verify=False)
        )
        distorted = replace(info, D=(0.01, 0.0, 0.0, 0.0, 0.0))  # the per-spot depth path
        for depth in (np.full((h, w), 1000, np.uint16), np.ones((h, w), np.float32)):
            self.candidates(img, depth, info, mount=mount)
            self.candidates(img, depth, distorted, mount=mount)
            red_path.candidates(img, depth, info, mount=mount)
        default_verifier().scores(np.zeros((1, len(FEATURES))))  # the verifier's trees

    # -- the fast path -------------------------------------------------------------------------
    def _find(
        self, image: npt.NDArray[np.uint8], ox: int, oy: int, geometry: Geometry
    ) -> list[SpotDetection]:
        cfg = self.config
        h, w = image.shape[:2]
        image = np.ascontiguousarray(image)  # a search window is a view
        flat = image.reshape(h, w * 3)
        params = self._params()
        if not cfg.red_path:  # the whole frame in one compiled call
            spots, open_ended = frame_spots(
                flat, (ox, oy), params=params, config=cfg, geometry=geometry
            )
            found = dict.fromkeys(spots)
            for rect in open_ended:  # a blob continues beyond it: grow it
                more = self._box_region(
                    flat, (w, h), grown(rect, w, h), (ox, oy), geometry=geometry, params=params
                )
                found.update(dict.fromkeys(more))
            return list(found)
        # the red path's blobs need no colour: V's hot cells
        value, cells = value_and_hot_cells(image, cfg.min_value)
        if not cells.any():
            return []
        rects = seed_regions(cells, h, w)
        if area_px(rects, cfg.local_window_px // 2, w, h) > cfg.full_frame_fraction * h * w:
            rects = [(0, 0, w, h)]  # the box mean once over the frame is cheaper
        found = {}
        for rect in rects:
            for det in self._region(image, value, rect, (ox, oy), geometry):
                found[det] = None  # a blob two regions (or both paths) saw counts once
        return list(found)

    def _direct(
        self,
        image: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.generic[object]] | None,
        info: CameraInfo | None,
        mount: CameraMount | None,
    ) -> list[SpotDetection]:
        """The default path's ranked detections of a checked frame at its own size, through
        the depth filters: :func:`~.kernels.frame_detections` (seed cells, regions, blobs,
        depths, metric filters, each detection once, ranked), then only the rare regions whose
        blob continues beyond them (:meth:`_box_region`) from Python; the reference's
        per-spot depth path for a distorted camera with a mount (:meth:`_find`)."""
        h, w = image.shape[:2]
        flat = image.reshape(h, w * 3)
        params = self._params()
        floats, distorted = self._floats(info, mount)
        depth_image: npt.NDArray[np.generic[object]]
        if depth is None or info is None:
            mode, depth_image = kernels.NO_DEPTH, _NO_DEPTH
        elif distorted:  # rare: the per-spot depth path of blobs.depth_filter_all
            return rank(list(dict.fromkeys(self._find(image, 0, 0, Geometry(depth, info, mount)))))
        else:
            mode = kernels.DEPTH_MM if depth.dtype == np.uint16 else kernels.DEPTH_M
            depth_image = depth
        size = _ROWS
        while True:
            out = np.empty((size, len(kernels.DETECTION_FIELDS)), np.float64)
            n, n_open = kernels.frame_detections(
                flat,
                depth_image,
                mode,
                params.frame_ints,
                floats,
                params.frame_tables,
                params.frame_divisors,
                out,
            )
            if n >= 0:
                break
            size = n_open  # too many: the rows it needs
        rows = out[: n + n_open].tolist()
        found = [
            SpotDetection(u, v, int(value), area, circularity)
            if math.isnan(depth_m)  # no depth: the pixel verdict stands
            else SpotDetection(u, v, int(value), area, circularity, diameter, depth_m)
            for u, v, value, area, circularity, diameter, depth_m in rows[:n]
        ]
        if not n_open:
            return found
        geometry = Geometry(depth, info, mount)
        for x0, y0, x1, y1, *_ in rows[n:]:  # a blob continues beyond it: grow it
            rect = grown((int(x0), int(y0), int(x1), int(y1)), w, h)
            found += self._box_region(flat, (w, h), rect, (0, 0), geometry=geometry, params=params)
        return rank(list(dict.fromkeys(found)))

    def _floats(self, info: CameraInfo | None, mount: CameraMount | None) -> tuple[Floats, bool]:
        """:func:`~.kernels.frame_detections`' float parameters (:data:`~.kernels.FRAME_FLOATS`
        and :data:`~.kernels.DEPTH_PARAMS`) for the current ``config``, this camera and mount,
        and whether a distorted camera with a mount needs the per-spot depth path instead."""
        cached = self._cached_floats
        if (
            cached is not None
            and cached[0] is self.config
            and cached[1] is info
            and cached[2] is mount
        ):
            return cached[3], cached[4]
        frame_floats = self._params().frame_floats
        if info is None:
            depth_params, distorted = np.zeros(len(kernels.DEPTH_PARAMS)), False
        else:
            depth_params, distorted = _depth_params(info, mount, self.config)
        floats = np.ascontiguousarray(np.concatenate([frame_floats, depth_params]))
        self._cached_floats = (self.config, info, mount, floats, distorted)
        return floats, distorted

    def _params(self) -> FastParams:
        """The kernels' arguments for the current ``config`` (made once per configuration)."""
        cached = self._cached_params
        if cached is None or cached[0] is not self.config:
            cached = self._cached_params = (self.config, fast_params(self.config))
        return cached[1]

    def _box_region(
        self,
        flat: npt.NDArray[np.uint8],
        size: tuple[int, int],
        rect: Rect,
        origin: tuple[int, int],
        *,
        geometry: Geometry,
        params: FastParams,
    ) -> list[SpotDetection]:
        """The default path's spots of ``rect`` of the searched image (``flat``: its (H, 3 W)
        bytes, ``size`` (W, H); it starts at ``origin`` of the frame), growing ``rect`` until
        no blob that may pass leaves it: one compiled call per try."""
        w, h = size
        while True:
            x0, y0, x1, y1 = rect
            edges = (x0 > 0, y0 > 0, x1 < w, y1 < h)
            found = region_spots(
                flat, rect, edges, origin, params=params, config=self.config, geometry=geometry
            )
            if found is not None:
                return found
            rect = grown(rect, w, h)

    def _region(
        self,
        image: npt.NDArray[np.uint8],
        value: npt.NDArray[np.uint8],
        rect: Rect,
        origin: tuple[int, int],
        geometry: Geometry,
    ) -> list[SpotDetection]:
        """The red path's spots of ``rect`` (pixels of the searched ``image``, whose V is
        ``value`` and which starts at ``origin`` of the frame), growing ``rect`` until no blob
        that may pass leaves it."""
        h, w = value.shape
        while True:
            x0, y0, x1, y1 = rect
            edges = (x0 > 0, y0 > 0, x1 < w, y1 < h)
            masks = rect_masks(image, value, rect, self.config)
            at = (x0 + origin[0], y0 + origin[1])
            found = blob_spots(masks, edges, at, self.config, geometry)
            if found is not None and masks.red is not None:  # the red path's own blobs
                more = blob_spots(masks.red, edges, at, self.config, geometry)
                found = None if more is None else found + more
            if found is not None:
                return found
            rect = grown(rect, w, h)
