"""The spot's depth and its 3-D position: optical frame, ``base_link`` and ``map``.

Depth images are registered to the colour image: uint16 millimetres or float32 metres, the
optical z of each pixel (not the ray length). 0, NaN, inf and negative values are holes. A laser
spot often sits in a hole (the saturated spot confuses the depth sensor), so the depth is the
median of the valid depths in growing square windows around it; when none of them holds enough
valid pixels the answer is None ("no depth"), never an invented value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount, undistort_points
from virtual_borders.detection.config import SpotDetection
from virtual_borders.errors import DetectionError
from virtual_borders.frames import Pose2D

__all__ = ["DepthImage", "SpotLocation", "check_depth", "locate_spot", "spot_depth_m"]

DepthImage = npt.NDArray[np.uint16] | npt.NDArray[np.float32]
# spot_depth_m's defaults: window half-sizes (first, largest), valid pixels needed; depth range
RADIUS_PX, MAX_RADIUS_PX, MIN_VALID_PX = 3, 12, 3
MIN_DEPTH_M, MAX_DEPTH_M = 0.1, 10.0


def check_depth(
    depth: npt.NDArray[np.generic[object]], shape: tuple[int, int] | None = None
) -> None:
    """Raise :class:`DetectionError` unless ``depth`` is a (H, W) uint16 (mm) or float32/64 (m)
    image, of size ``shape`` (H, W) when given."""
    if not isinstance(depth, np.ndarray) or depth.ndim != 2:
        raise DetectionError("depth must be a 2-D array (H, W)")
    if depth.dtype not in (np.uint16, np.float32, np.float64):
        raise DetectionError(
            f"depth must be uint16 millimetres or float32 metres, got dtype {depth.dtype}"
        )
    if shape is not None and depth.shape != shape:
        raise DetectionError(
            f"depth is {depth.shape[1]}x{depth.shape[0]} but the colour image is "
            f"{shape[1]}x{shape[0]}"
        )


def spot_depth_m(
    depth: npt.NDArray[np.generic[object]],
    u: float,
    v: float,
    *,
    radius_px: int = RADIUS_PX,
    max_radius_px: int = MAX_RADIUS_PX,
    min_valid_px: int = MIN_VALID_PX,
    min_depth_m: float = MIN_DEPTH_M,
    max_depth_m: float = MAX_DEPTH_M,
) -> float | None:
    """Robust depth (metres, optical z) at pixel (u, v), or None when there is none.

    Looks at square windows of half-size ``radius_px``, then twice and four times that (at most
    ``max_radius_px``), centred on the pixel nearest (u, v); the first window with at least
    ``min_valid_px`` valid depths (finite, in [``min_depth_m``, ``max_depth_m``]) gives their
    median. uint16 is read as millimetres, floats as metres.
    """
    check_depth(depth)
    if not (math.isfinite(u) and math.isfinite(v)):
        return None
    h, w = depth.shape
    col, row = math.floor(u + 0.5), math.floor(v + 0.5)
    radius = max(0, radius_px)
    while True:
        r = min(radius, max_radius_px)
        x0, x1 = max(0, col - r), min(w, col + r + 1)
        y0, y1 = max(0, row - r), min(h, row + r + 1)
        if x0 < x1 and y0 < y1:
            z = _valid_metres(depth[y0:y1, x0:x1], min_depth_m, max_depth_m)
            if z.size >= min_valid_px:
                z.sort()
                n = z.size
                return float((z[(n - 1) // 2] + z[n // 2]) / 2.0)  # the median
        if r >= max_radius_px:
            return None
        radius = max(1, 2 * r)


def _valid_metres(
    window: npt.NDArray[np.generic[object]], min_depth_m: float, max_depth_m: float
) -> npt.NDArray[np.float64]:
    z = window.astype(np.float64).ravel()
    if window.dtype == np.uint16:
        z *= 0.001
    # NaN fails both comparisons; inf fails the upper bound
    with np.errstate(invalid="ignore"):
        valid: npt.NDArray[np.float64] = z[(z >= min_depth_m) & (z <= max_depth_m)]
    return valid


@dataclass(frozen=True, eq=False)
class SpotLocation:
    """The spot's 3-D position in metres in three frames.

    Attributes:
        optical: (3,) in the camera's optical frame (z forward, x right, y down).
        base: (3,) in ``base_link`` (x forward, y left, z up; z is the height above the floor).
        map: (3,) in ``map``.
        depth_m: the depth used (optical z, metres).
    """

    optical: npt.NDArray[np.float64]
    base: npt.NDArray[np.float64]
    map: npt.NDArray[np.float64]
    depth_m: float


def pixel_to_optical(
    u: float, v: float, z_m: float, camera_info: CameraInfo
) -> npt.NDArray[np.float64]:
    """Back-project raw pixel (u, v) at depth ``z_m``: undistort (plumb_bob), then the paper's
    L = ((u-cx)/fx Z, (v-cy)/fy Z, Z) in the optical frame."""
    ((ui, vi),) = undistort_points(camera_info, [[u, v]])
    return camera_info.back_project(float(ui), float(vi), z_m)


def locate_spot(
    det: SpotDetection,
    depth: npt.NDArray[np.generic[object]] | None,
    camera_info: CameraInfo,
    mount: CameraMount,
    robot_pose: Pose2D,
) -> SpotLocation | None:
    """Where the detected spot is: None when there is no depth (no image, or no valid depth
    around the spot). The depth is :func:`spot_depth_m` at the detection's pixel."""
    if depth is None:
        return None
    check_depth(depth, (camera_info.height, camera_info.width))
    z = spot_depth_m(depth, det.u, det.v)
    if z is None:
        return None
    optical = pixel_to_optical(det.u, det.v, z, camera_info)
    base = mount.optical_to_base(optical)[0]
    world = CameraMount.base_to_map(base, robot_pose)[0]
    return SpotLocation(optical=optical, base=base, map=world, depth_m=z)
