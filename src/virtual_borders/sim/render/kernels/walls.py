"""The walls: the ray march through the grid per azimuth bin and the shade of the face hit."""

from __future__ import annotations

import numpy as np

from virtual_borders.sim.render.kernels.common import F32, F64, Bools, compiled

__all__ = ["cast_rays", "wall_bins"]


@compiled
def _blocked(
    col: float, row: float, occupied: Bools, pw: int
) -> bool:  # pragma: no cover - compiled
    """``World._blocked`` of one point (padded-grid cells)."""
    c = min(max(col, 0.0), pw - 1.0)
    flat = int(row) * pw + int(c)
    flat = min(max(flat, 0), occupied.shape[0] - 1)
    return bool(occupied[flat]) or col < 0.0 or row < 0.0


@compiled
def _safe(col: float, row: float, safe: F64, pw: int) -> float:  # pragma: no cover - compiled
    c = min(max(col, 0.0), pw - 1.0)
    flat = int(row) * pw + int(c)
    flat = min(max(flat, 0), safe.shape[0] - 1)
    return float(safe[flat])


@compiled
def cast_rays(
    lx: float,
    ly: float,
    dxs: F64,
    dys: F64,
    inv: float,
    max_r: float,
    occupied: Bools,
    safe: F64,
    pw: int,
    out: F64,
) -> None:  # pragma: no cover - compiled
    """``World.cast``: write into ``out`` the distance (m) along each ray (grid-frame
    direction ``dxs, dys``) from (lx, ly) (padded-grid cells) to the first obstacle, ``inf``
    when there is none within ``max_r``."""
    for i in range(dxs.shape[0]):
        dx, dy = dxs[i], dys[i]
        t = 0.0
        step = 0.0
        hit = False
        for _ in range(64):
            if _blocked(lx + t * inv * dx, ly + t * inv * dy, occupied, pw):
                hit = True
                break
            if not t < max_r:
                break
            step = _safe(lx + t * inv * dx, ly + t * inv * dy, safe, pw)
            t = t + step
        lo = max(t - (step if hit else 0.0), 0.0)
        hi = t
        for _ in range(8):
            mid = 0.5 * (lo + hi)
            if _blocked(lx + mid * inv * dx, ly + mid * inv * dy, occupied, pw):
                hi = mid
            else:
                lo = mid
        out[i] = hi if hit and hi <= max_r else np.inf


@compiled
def wall_bins(
    cam_x: float,
    cam_y: float,
    dist: F64,
    cos_a: F64,
    sin_a: F64,
    origin: F64,
    res: float,
    wall_dist: F32,
    wall_shade: F32,
) -> None:  # pragma: no cover - compiled
    """Per azimuth bin: the wall's distance as float32 (``min(dist, 1e6)``) and the shade of
    the face hit (``World.face_shade``: 0.78 across the grid's columns, 1.0 across its rows).
    ``origin`` is (x, y, cos yaw, sin yaw) of the grid's origin."""
    ox, oy, oc, os_ = origin[0], origin[1], origin[2], origin[3]
    for i in range(dist.shape[0]):
        d = dist[i]
        reach = d if np.isfinite(d) else 0.0
        px = cam_x + reach * cos_a[i]
        py = cam_y + reach * sin_a[i]
        ddx, ddy = px - ox, py - oy
        gc = (oc * ddx + os_ * ddy) / res
        gr = (-os_ * ddx + oc * ddy) / res
        fc = gc - np.floor(gc)
        fr = gr - np.floor(gr)
        to_col = min(fc, 1.0 - fc)
        to_row = min(fr, 1.0 - fr)
        wall_shade[i] = 0.78 if to_col < to_row else 1.0
        wall_dist[i] = np.float32(min(d, 1e6))
