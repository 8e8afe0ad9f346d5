"""Resolution independence: the detector works on a copy of the frame at a working width.

The pixel limits of :class:`~virtual_borders.detection.config.DetectorConfig` (the blob area,
the local-mean window, the blur allowance, the search window, the verifier's patch) are tuned
for 640 x 480 frames. A phone photo (4000 x 3000) shows the same spot over ~40 times the pixels,
so a frame wider than ``working_width_px`` is first reduced to that width (OpenCV INTER_AREA,
the aspect ratio kept, the height rounded to whole pixels), the depth image with it (nearest
neighbour: invalid zeros are not averaged into valid depth) and the intrinsics consistently
(fx, fy times the scale; cx, cy through the pixel-centre convention below); ``near`` is mapped
in. The detections are mapped back to the original frame's pixels: a working pixel centre
``u'`` is the original coordinate ``(u' + 0.5) / s - 0.5`` (``s``: working / original width,
per axis, the mapping INTER_AREA itself uses), the area is divided by ``s_x s_y``; value,
circularity, diameter, depth and score are what the working copy measured. Frames at most
``working_width_px`` wide are used as they are, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import cast

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo
from virtual_borders.detection.config import SpotDetection

__all__ = ["WorkingFrame", "to_working", "working_size"]


def working_size(width: int, height: int, working_width_px: int | None) -> tuple[int, int]:
    """(width, height) of the working copy of a ``width`` x ``height`` frame."""
    if working_width_px is None or width <= working_width_px:
        return width, height
    return working_width_px, max(1, round(height * working_width_px / width))


@dataclass(frozen=True, eq=False)
class WorkingFrame:
    """A frame (and its depth, intrinsics and ``near``) at the working size, with the scale
    (``sx``, ``sy``: working pixels per original pixel; 1.0 when the frame is used as it is)."""

    bgr: npt.NDArray[np.uint8]
    depth: npt.NDArray[np.generic[object]] | None
    camera_info: CameraInfo | None
    near: tuple[float, float] | None
    sx: float = 1.0
    sy: float = 1.0

    @property
    def scaled(self) -> bool:
        return self.sx != 1.0 or self.sy != 1.0

    def to_original(self, det: SpotDetection) -> SpotDetection:
        """``det`` (working pixels) in the original frame's pixels."""
        if not self.scaled:
            return det
        return replace(
            det,
            u=(det.u + 0.5) / self.sx - 0.5,
            v=(det.v + 0.5) / self.sy - 0.5,
            area_px=det.area_px / (self.sx * self.sy),
        )

    def mask_to_original(
        self, mask: npt.NDArray[np.uint8], size: tuple[int, int]
    ) -> npt.NDArray[np.uint8]:
        """A working-size 0/255 mask enlarged (nearest neighbour) to ``size`` (width, height)."""
        if not self.scaled:
            return mask
        out = cv2.resize(mask, size, interpolation=cv2.INTER_NEAREST)
        return np.asarray(out, dtype=np.uint8)


def to_working(
    bgr: npt.NDArray[np.uint8],
    depth: npt.NDArray[np.generic[object]] | None,
    camera_info: CameraInfo | None,
    near: tuple[float, float] | None,
    working_width_px: int | None,
) -> WorkingFrame:
    """The working copy of a checked frame (see the module docstring)."""
    h, w = bgr.shape[:2]
    ww, wh = working_size(w, h, working_width_px)
    if (ww, wh) == (w, h):
        return WorkingFrame(bgr, depth, camera_info, near)
    sx, sy = ww / w, wh / h
    small = np.ascontiguousarray(
        cv2.resize(bgr, (ww, wh), interpolation=cv2.INTER_AREA), dtype=np.uint8
    )
    small_depth: npt.NDArray[np.generic[object]] | None = None
    if depth is not None:  # uint16 mm or float32 m (checked by check_frame)
        src = cast("npt.NDArray[np.float32]", depth)
        small_depth = np.ascontiguousarray(
            cv2.resize(src, (ww, wh), interpolation=cv2.INTER_NEAREST)
        )
    info = None if camera_info is None else _scaled_info(camera_info, sx, sy, ww, wh)
    small_near = None if near is None else ((near[0] + 0.5) * sx - 0.5, (near[1] + 0.5) * sy - 0.5)
    return WorkingFrame(small, small_depth, info, small_near, sx, sy)


def _scaled_info(info: CameraInfo, sx: float, sy: float, ww: int, wh: int) -> CameraInfo:
    K = np.array(info.K, dtype=np.float64)
    K[0, 0] *= sx
    K[0, 1] *= sx
    K[1, 1] *= sy
    K[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
    K[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
    return replace(info, width=ww, height=wh, K=K)
