"""Depth kernels: the spot's robust depth and the metric filters of ``stages.depth_filter``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from virtual_borders.detection.kernels.jit import compiled

__all__ = ["DEPTH_PARAMS", "depth_rows", "metric_filter", "spot_depths"]


@compiled
def spot_depths(
    depth: Any,
    millimetres: bool,
    us: Any,
    vs: Any,
    windows: tuple[int, int, int],
    range_m: tuple[float, float],
) -> Any:
    """:func:`~virtual_borders.detection.depth.spot_depth_m` at every (u, v) (NaN: no depth),
    with ``windows`` = (radius_px, max_radius_px, min_valid_px) and ``range_m`` = (min, max)
    valid depth; ``millimetres``: the depth is uint16 mm (times 0.001, as there), else metres."""
    radius_px, max_radius_px, min_valid = windows
    min_m, max_m = range_m
    h, w = depth.shape
    out = np.full(len(us), np.nan)
    buffer = np.empty((2 * max_radius_px + 1) ** 2, np.float64)
    for k in range(len(us)):
        if not (math.isfinite(us[k]) and math.isfinite(vs[k])):
            continue
        col, row = math.floor(us[k] + 0.5), math.floor(vs[k] + 0.5)
        radius = max(0, radius_px)
        while True:
            r = min(radius, max_radius_px)
            n = 0
            for y in range(max(0, row - r), min(h, row + r + 1)):
                for x in range(max(0, col - r), min(w, col + r + 1)):
                    z = np.float64(depth[y, x])
                    if millimetres:
                        z *= 0.001
                    if z >= min_m and z <= max_m:  # NaN fails both, inf the second
                        buffer[n] = z
                        n += 1
            if n >= min_valid:
                z_sorted = np.sort(buffer[:n])
                out[k] = (z_sorted[(n - 1) // 2] + z_sorted[n // 2]) / 2.0
                break
            if r >= max_radius_px:
                break
            radius = max(1, 2 * r)
    return out


@compiled
def metric_filter(
    us: Any,
    vs: Any,
    axes_px: Any,
    zs: Any,
    intrinsics: tuple[float, float, float, float],
    floor: tuple[float, float, float, float, bool],
    limits: tuple[float, float, float, float],
) -> tuple[Any, Any]:
    """The verdicts (True: kept) of ``stages.depth_filter`` and the spots' diameters (m; NaN
    without depth) for spots at (u, v) with major axes ``axes_px`` and depths ``zs`` (m; NaN:
    none, kept), with the same floating-point operations:
    ``intrinsics`` = (fx, fy, cx, cy) of an undistorted camera, ``floor`` = the optical-to-base
    rotation's last row, the camera height (m) and whether to check the height at all,
    ``limits`` = (min_diameter_m, max_diameter_m, blur_allowance_px, max_height_m)."""
    fx, fy, cx, cy = intrinsics
    r0, r1, r2, z_m, check_height = floor
    min_d, max_d, blur, max_height = limits
    focal = math.sqrt(fx * fy)
    ok = np.ones(len(us), np.bool_)
    diameters = np.full(len(us), np.nan)
    for k in range(len(us)):
        z = zs[k]
        if math.isnan(z):
            continue
        diameter = diameters[k] = axes_px[k] * z / focal
        largest = max_d + blur * z / focal
        if not min_d <= diameter <= largest:
            ok[k] = False
        elif check_height:
            x, y = (us[k] - cx) / fx * z, (vs[k] - cy) / fy * z
            ok[k] = not abs(r0 * x + r1 * y + r2 * z + z_m) > max_height
    return ok, diameters


# what depth_rows reads from its parameter array, in order
DEPTH_PARAMS = (
    "radius_px",
    "max_radius_px",
    "min_valid_px",
    "min_depth_m",
    "max_depth_m",
    "fx",
    "fy",
    "cx",
    "cy",
    "r0",
    "r1",
    "r2",
    "z_m",
    "check_height",
    "min_diameter_m",
    "max_diameter_m",
    "blur_allowance_px",
    "max_height_m",
)


@compiled
def depth_rows(depth: Any, millimetres: bool, us: Any, vs: Any, axes_px: Any, params: Any) -> Any:
    """:func:`spot_depths` then :func:`metric_filter` in one call, their arguments read from
    ``params`` (float64, :data:`DEPTH_PARAMS`; one plain array: numba types it fast at each
    call, where tuples of mixed types cost microseconds). Returns (N, 3) rows: the depth (m;
    NaN: none), kept (1.0 / 0.0), the diameter (m; NaN without depth)."""
    windows = (int(params[0]), int(params[1]), int(params[2]))
    zs = spot_depths(depth, millimetres, us, vs, windows, (params[3], params[4]))
    intrinsics = (params[5], params[6], params[7], params[8])
    floor = (params[9], params[10], params[11], params[12], params[13] != 0.0)
    limits = (params[14], params[15], params[16], params[17])
    ok, diameters = metric_filter(us, vs, axes_px, zs, intrinsics, floor, limits)
    out = np.empty((len(us), 3), np.float64)
    for k in range(len(us)):
        out[k, 0], out[k, 1], out[k, 2] = zs[k], 1.0 if ok[k] else 0.0, diameters[k]
    return out
