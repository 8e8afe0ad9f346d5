"""Compiled (numba) loops of the fast renderer, each one pass over its rays or pixels.

The arithmetic is the reference renderer's (:mod:`virtual_borders.sim.render.reference`) in
the same order and precision, so that frames agree to the last digit almost everywhere:

- ``cast_rays`` is :meth:`World.cast` per ray (sphere tracing on the clearance map, then 8
  bisections), float64, and :meth:`World.face_shade` of the hit point;
- ``scene_pass`` classifies each pixel (floor, wall face, nothing) from the ray of its
  azimuth bin, shades the wall as ``_shade_walls`` (float32, rounded half to even as
  ``cv2.convertScaleAbs``) and samples the floor texture as ``cv2.remap`` with
  ``INTER_LINEAR`` and a constant border does in OpenCV 5 (float32 weights, ``p00 + a (p01 -
  p00)`` along x, then along y, rounded half to even); the texture coordinates are
  ``cv2.transform``'s, ``fma(m0, x, m1 y) + m2`` in float32;
- ``finish_pass`` applies the exposure gain, the colour noise (saturating add) and turns the
  geometric depth into the sensor's (noise, disparity steps, range, random holes, holes at
  saturated or dark pixels, millimetres), float32 as the reference;
- ``laser_light`` and ``splat`` add the spot's and an LED's light to a window (float64, as the
  reference), and ``redepth`` recomputes the depth holes of a window after that.

Flags per pixel: ``FLOOR`` (0), ``WALL`` (1), ``NOTHING`` (2: above the walls or no surface).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, cast

import numba
import numpy as np
import numpy.typing as npt

__all__ = [
    "FLOOR",
    "NOTHING",
    "WALL",
    "cast_rays",
    "compiled",
    "finish_pass",
    "laser_light",
    "redepth",
    "scene_pass",
    "splat",
    "wall_bins",
]

FLOOR = 0
WALL = 1
NOTHING = 2

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
U8 = npt.NDArray[np.uint8]
U16 = npt.NDArray[np.uint16]
U32 = npt.NDArray[np.uint32]
U64 = npt.NDArray[np.uint64]
I16 = npt.NDArray[np.int16]
I32 = npt.NDArray[np.int32]
Bools = npt.NDArray[np.bool_]
F = TypeVar("F", bound=Callable[..., object])


def compiled(fn: F) -> F:
    """``fn`` compiled by numba on first use and cached on disk, as the detector's kernels
    (``detection.kernels.jit.compiled``), with numpy's error model: a float division by zero
    gives inf or nan instead of raising, so loops with a division have no branch and
    vectorise (about ten times faster here)."""
    return cast(F, numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")(fn))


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


_M = np.float32(8388608.0)  # 2^23: (x + 2^23) - 2^23 is x rounded half to even, 0 <= x < 2^23


@compiled
def _rint_u8(x: np.float32) -> np.float32:  # pragma: no cover - compiled
    """``saturate_cast<uchar>`` of a float32 >= 0 (rounded half to even, at most 255), as a
    float32; branch-free, so that the loops calling it vectorise."""
    r = (x + _M) - _M
    return r if r < np.float32(255.0) else np.float32(255.0)


@compiled
def _row_gather(
    brow: I32, wall_dist: F32, wall_shade: F32, wdr: F32, shr: F32
) -> None:  # pragma: no cover - compiled
    """One row: the wall distance and face shade of each pixel's azimuth bin."""
    for u in range(brow.shape[0]):
        b = brow[u]
        wdr[u] = wall_dist[b]
        shr[u] = wall_shade[b]


@compiled
def _row_z(
    wdr: F32,
    fdist: F32,
    srow: F32,
    ihor: F32,
    fdepth: F32,
    cam_z: np.float32,
    wall_h: np.float32,
    zrow: F32,
) -> None:  # pragma: no cover - compiled
    """One row: the optical depth (m) of the wall or the floor."""
    for u in range(wdr.shape[0]):
        wd = wdr[u]
        wall = (wd < fdist[u]) & (cam_z + wd * srow[u] <= wall_h)
        zrow[u] = wd * ihor[u] if wall else fdepth[u]


@compiled
def _row_class(
    wdr: F32, fdist: F32, srow: F32, cam_z: np.float32, wall_h: np.float32, sel: I32
) -> int:  # pragma: no cover - compiled
    """One row: each pixel's class; the number of floor pixels."""
    n_floor = 0
    for u in range(wdr.shape[0]):
        wd = wdr[u]
        front = wd < fdist[u]
        wall = front & (cam_z + wd * srow[u] <= wall_h)
        s = np.int32(WALL) if wall else np.int32(NOTHING)
        s = s if front else np.int32(FLOOR)
        sel[u] = s
        n_floor += s == FLOOR
    return n_floor


@compiled
def _row_level(
    wdr: F32, shr: F32, srow: F32, consts: F32, level: F32
) -> None:  # pragma: no cover - compiled
    """One row: the wall's brightness (the reference's ``_shade_walls`` before the gains)."""
    cam_z, coef, bright, low_h, low_level = consts[0], consts[2], consts[3], consts[4], consts[5]
    for u in range(wdr.shape[0]):
        height = cam_z + wdr[u] * srow[u]
        lv = shr[u] * (bright + coef * height)
        level[u] = low_level if height < low_h else lv


@compiled
def _row_flags(sel: I32, frow: U8) -> None:  # pragma: no cover - compiled
    for u in range(sel.shape[0]):
        frow[u] = np.uint8(sel[u])


@compiled
def _row_classify(
    brow: I32,
    fdist: F32,
    fdepth: F32,
    ihor: F32,
    srow: F32,
    wall_dist: F32,
    wall_shade: F32,
    consts: F32,
    level: F32,
    sel: I32,
    zrow: F32,
    frow: U8,
    wdr: F32,
    shr: F32,
) -> int:  # pragma: no cover - compiled
    """One row: each pixel's class (``sel`` and ``frow``), optical depth and wall level; the
    number of floor pixels. Separate loops, each over few arrays: a loop writing several
    arrays needs more run-time overlap checks than LLVM makes, and would not vectorise."""
    cam_z, wall_h = consts[0], consts[1]
    _row_gather(brow, wall_dist, wall_shade, wdr, shr)
    _row_z(wdr, fdist, srow, ihor, fdepth, cam_z, wall_h, zrow)
    n_floor = _row_class(wdr, fdist, srow, cam_z, wall_h, sel)
    _row_level(wdr, shr, srow, consts, level)
    _row_flags(sel, frow)
    return n_floor


@compiled
def _row_coords(
    xrow: F32, yrow: F32, affine: F32, twp: int, thp: int, ax: F32, cy: F32, index: I32
) -> None:  # pragma: no cover - compiled
    """One row: texture coordinates (``cv2.transform``: ``fma(m0, x, m1 y) + m2``, float32),
    the bilinear fractions and the index of the top-left tap in the padded texture (clamped
    into its 2-texel border, which holds the border colour)."""
    m0, m1, m2, m3, m4, m5 = affine[0], affine[1], affine[2], affine[3], affine[4], affine[5]
    lo = np.float32(-2.0)
    hi_x, hi_y = np.float32(twp - 4), np.float32(thp - 4)
    for u in range(xrow.shape[0]):
        x = xrow[u]
        y = yrow[u]
        tx = np.float32(np.float64(m0) * np.float64(x) + np.float64(m1 * y)) + m2
        ty = np.float32(np.float64(m3) * np.float64(x) + np.float64(m4 * y)) + m5
        fx0 = np.floor(tx)
        fy0 = np.floor(ty)
        ax[u] = tx - fx0
        cy[u] = ty - fy0
        fx0 = fx0 if fx0 > lo else lo
        fx0 = fx0 if fx0 < hi_x else hi_x
        fy0 = fy0 if fy0 > lo else lo
        fy0 = fy0 if fy0 < hi_y else hi_y
        index[u] = (np.int32(fy0) + 2) * twp + np.int32(fx0) + 2


@compiled
def _row_fetch(
    pairs: U64, twp: int, index: I32, q00: U32, q01: U32, q10: U32, q11: U32
) -> None:  # pragma: no cover - compiled
    """One row: the four taps of each pixel, two loads of texel pairs."""
    for u in range(index.shape[0]):
        i = index[u]
        t0 = pairs[i]
        t1 = pairs[i + twp]
        q00[u] = np.uint32(t0 & 0xFFFFFFFF)
        q01[u] = np.uint32(t0 >> 32)
        q10[u] = np.uint32(t1 & 0xFFFFFFFF)
        q11[u] = np.uint32(t1 >> 32)


@compiled
def _row_channel(
    shift: np.uint32,
    gain: np.float32,
    back: np.float32,
    ax: F32,
    cy: F32,
    sel: I32,
    level: F32,
    q00: U32,
    q01: U32,
    q10: U32,
    q11: U32,
    plane: U8,
) -> None:  # pragma: no cover - compiled
    """One row, one channel: the floor's bilinear sample (``cv2.remap``'s float formula), the
    wall's shade or the background, selected by class."""
    for u in range(ax.shape[0]):
        a = ax[u]
        c = cy[u]
        s = sel[u]
        p00 = np.float32(np.int32((q00[u] >> shift) & 255))
        p01 = np.float32(np.int32((q01[u] >> shift) & 255))
        p10 = np.float32(np.int32((q10[u] >> shift) & 255))
        p11 = np.float32(np.int32((q11[u] >> shift) & 255))
        top = p00 + a * (p01 - p00)
        bot = p10 + a * (p11 - p10)
        floor = _rint_u8(top + c * (bot - top))
        shade = _rint_u8(gain * level[u])
        out = shade if s == WALL else back
        out = out if s != FLOOR else floor
        plane[u] = np.uint8(out)


@compiled
def _row_interleave(p0: U8, p1: U8, p2: U8, orow: U8) -> None:  # pragma: no cover - compiled
    for u in range(p0.shape[0]):
        orow[3 * u] = p0[u]
        orow[3 * u + 1] = p1[u]
        orow[3 * u + 2] = p2[u]


@compiled
def scene_pass(
    bins: I32,
    floor_x: F32,
    floor_y: F32,
    floor_dist: F32,
    floor_depth: F32,
    inv_horiz: F32,
    slope: F32,
    wall_dist: F32,
    wall_shade: F32,
    pairs: U64,
    pairs_width: int,
    affine: F32,
    consts: F32,
    base: U8,
    z: F32,
    flags: U8,
) -> None:  # pragma: no cover - compiled
    """The frame without noise: ``base`` colours, ``z`` optical depth (m) and ``flags``.

    ``pairs`` is the floor texture with a 2-texel border of the border colour, one texel per
    uint32 (B | G << 8 | R << 16) and each packed with its right neighbour into a uint64,
    flattened, ``pairs_width`` a row; ``affine`` the 2x3 base_link -> texture pixel map of
    this pose (float32, row-major, unpadded texture); ``consts`` = (camera height m, wall
    height m, 0.25 / wall height, 0.8, 0.07 m, 0.45, wall gains B, G, R, background B, G, R).
    Each row is a few short branch-free loops (classes, texture coordinates, taps, one loop
    per channel, interleave) over row buffers made once, so that they vectorise."""
    h, w = bins.shape
    thp = pairs.shape[0] // pairs_width
    g0, g1, g2, b0, b1, b2 = consts[6], consts[7], consts[8], consts[9], consts[10], consts[11]
    s0, s1, s2 = np.uint32(0), np.uint32(8), np.uint32(16)
    base2 = base.reshape(h, w * 3)
    level = np.empty(w, np.float32)
    sel = np.empty(w, np.int32)
    wdr = np.empty(w, np.float32)
    shr = np.empty(w, np.float32)
    ax = np.zeros(w, np.float32)
    cy = np.zeros(w, np.float32)
    index = np.zeros(w, np.int32)
    q00 = np.zeros(w, np.uint32)
    q01 = np.zeros(w, np.uint32)
    q10 = np.zeros(w, np.uint32)
    q11 = np.zeros(w, np.uint32)
    p0 = np.zeros(w, np.uint8)
    p1 = np.zeros(w, np.uint8)
    p2 = np.zeros(w, np.uint8)
    for v in range(h):
        n_floor = _row_classify(
            bins[v],
            floor_dist[v],
            floor_depth[v],
            inv_horiz[v],
            slope[v],
            wall_dist,
            wall_shade,
            consts,
            level,
            sel,
            z[v],
            flags[v],
            wdr,
            shr,
        )
        if n_floor > 0:
            _row_coords(floor_x[v], floor_y[v], affine, pairs_width, thp, ax, cy, index)
            _row_fetch(pairs, pairs_width, index, q00, q01, q10, q11)
        _row_channel(s0, g0, b0, ax, cy, sel, level, q00, q01, q10, q11, p0)
        _row_channel(s1, g1, b1, ax, cy, sel, level, q00, q01, q10, q11, p1)
        _row_channel(s2, g2, b2, ax, cy, sel, level, q00, q01, q10, q11, p2)
        _row_interleave(p0, p1, p2, base2[v])


@compiled
def _depth_mm(
    z: np.float32,
    flag: np.uint8,
    noise: np.float32,
    random_hole: bool,
    b: np.uint8,
    g: np.uint8,
    r: np.uint8,
    dconsts: F32,
    iconsts: I32,
) -> np.uint16:  # pragma: no cover - compiled
    """One pixel's depth in mm (0: hole); ``finish_pass`` explains the constants."""
    dn, k, eps, one = dconsts[0], dconsts[1], dconsts[4], dconsts[5]
    z = z + dn * z * z * noise
    if k > 0:
        zc = z if z > eps else eps
        steps = (k / zc + _M) - _M
        steps = steps if steps > one else one
        z = k / steps
    sat, dark = iconsts[0], iconsts[1]
    hole = (flag == NOTHING) | (z < dconsts[2]) | (z > dconsts[3])
    hole = hole | (random_hole & (iconsts[2] != 0))
    hole = hole | ((b >= sat) & (g >= sat) & (r >= sat))
    hole = hole | ((b <= dark) & (g <= dark) & (r <= dark))
    return np.uint16(0) if hole else np.uint16(z * dconsts[6] + dconsts[7])


@compiled
def finish_pass(
    base: U8,
    z: F32,
    flags: U8,
    gain: np.float32,
    color_bank: I16,
    depth_bank: F32,
    hole_bank: Bools,
    oy: int,
    ox: int,
    dconsts: F32,
    iconsts: I32,
    img: U8,
    depth: U16,
) -> None:  # pragma: no cover - compiled
    """The sensor: exposure ``gain`` (``cv2.convertScaleAbs``; 0: none), colour noise from the
    bank at offset (oy, ox) (a saturating add) into ``img``; the depth image (mm, 0: hole)
    into ``depth``.

    ``dconsts`` = (noise per m (0: none), disparity constant k (0: no steps), min m, max m,
    1e-3, 1, 1000, 0.5); ``iconsts`` = (saturation DN, dark DN, random holes on). The depth
    loop is branch-free (selects, and the 2^23 rounding trick) so that it vectorises."""
    h, w = flags.shape
    dn, k, zmin, zmax, eps, one = (
        dconsts[0],
        dconsts[1],
        dconsts[2],
        dconsts[3],
        dconsts[4],
        dconsts[5],
    )
    thousand, half = dconsts[6], dconsts[7]
    sat, dark, holes = iconsts[0], iconsts[1], iconsts[2] != 0
    zero, top = np.float32(0.0), np.float32(255.0)
    base2 = base.reshape(h, w * 3)
    img2 = img.reshape(h, w * 3)
    bank2 = color_bank.reshape(color_bank.shape[0], color_bank.shape[1] * 3)
    use_gain = gain != 0
    for v in range(h):
        brow = base2[v]
        orow = img2[v]
        crow = bank2[oy + v, 3 * ox : 3 * ox + 3 * w]
        if use_gain:
            for i in range(3 * w):
                x = _rint_u8(np.float32(brow[i]) * gain)
                x = x + np.float32(crow[i])
                orow[i] = np.uint8(min(max(x, zero), top))
        else:
            for i in range(3 * w):
                x = np.float32(brow[i]) + np.float32(crow[i])
                orow[i] = np.uint8(min(max(x, zero), top))
        zrow = z[v]
        frow = flags[v]
        drow = depth_bank[oy + v, ox : ox + w]
        hrow = hole_bank[oy + v, ox : ox + w]
        dout = depth[v]
        for u in range(w):
            zz = zrow[u]
            zz = zz + dn * zz * zz * drow[u]
            if k > 0:
                zc = zz if zz > eps else eps
                steps = (k / zc + _M) - _M
                steps = steps if steps > one else one
                zz = k / steps
            b, g, r = orow[3 * u], orow[3 * u + 1], orow[3 * u + 2]
            hole = (frow[u] == NOTHING) | (zz < zmin) | (zz > zmax) | (hrow[u] & holes)
            hole = hole | ((b >= sat) & (g >= sat) & (r >= sat))
            hole = hole | ((b <= dark) & (g <= dark) & (r <= dark))
            dout[u] = np.uint16(0) if hole else np.uint16(zz * thousand + half)


@compiled
def redepth(
    img: U8,
    z: F32,
    flags: U8,
    depth_bank: F32,
    hole_bank: Bools,
    oy: int,
    ox: int,
    dconsts: F32,
    iconsts: I32,
    window: I32,
    depth: U16,
) -> None:  # pragma: no cover - compiled
    """``finish_pass``'s depth again inside ``window`` = (v_lo, v_hi, u_lo, u_hi), after the
    spot or an LED changed the colours there (saturated pixels lose their depth)."""
    for v in range(window[0], window[1]):
        for u in range(window[2], window[3]):
            depth[v, u] = _depth_mm(
                z[v, u],
                flags[v, u],
                depth_bank[oy + v, ox + u],
                hole_bank[oy + v, ox + u],
                img[v, u, 0],
                img[v, u, 1],
                img[v, u, 2],
                dconsts,
                iconsts,
            )


@compiled
def laser_light(
    img: U8,
    window: I32,
    u0: float,
    v0: float,
    inv_cov: F64,
    inv_halo: F64,
    peak: float,
    params: F64,
) -> None:  # pragma: no cover - compiled
    """The reference's ``_laser_light`` in ``window`` = (v_lo, v_hi, u_lo, u_hi): red light of
    two Gaussians (inverse covariances ``inv_cov``, ``inv_halo``, row-major 2x2) scaled by the
    window's red reflectance, crosstalk into green and blue, whitening of the overflow.
    ``params`` = (glow, crosstalk green, crosstalk blue, bloom DN, white red DN, 0.25, 1.2)."""
    v_lo, v_hi, u_lo, u_hi = window[0], window[1], window[2], window[3]
    total = 0.0
    for v in range(v_lo, v_hi):
        for u in range(u_lo, u_hi):
            total += float(img[v, u, 2])
    mean = total / ((v_hi - v_lo) * (u_hi - u_lo))
    reflectance = min(max(mean / params[4], params[5]), params[6])
    glow, green, blue, bloom = params[0], params[1], params[2], params[3]
    a0, a1, a3 = inv_cov[0], inv_cov[1], inv_cov[3]
    h0, h1, h3 = inv_halo[0], inv_halo[1], inv_halo[3]
    for v in range(v_lo, v_hi):
        dv = v - v0
        for u in range(u_lo, u_hi):
            du = u - u0
            q = a0 * du * du + 2 * a1 * du * dv + a3 * dv * dv
            qh = h0 * du * du + 2 * h1 * du * dv + h3 * dv * dv
            red = peak * reflectance * (np.exp(-0.5 * q) + glow * np.exp(-0.5 * qh))
            wb = float(img[v, u, 0]) + red * blue
            wg = float(img[v, u, 1]) + red * green
            wr = float(img[v, u, 2]) + red * 1.0
            excess = max(wr - 255.0, 0.0)
            whiten = 1.0 - np.exp(-excess / bloom)
            wb += (255.0 - min(wb, 255.0)) * whiten
            wg += (255.0 - min(wg, 255.0)) * whiten
            img[v, u, 0] = np.uint8(min(max(wb, 0.0), 255.0))
            img[v, u, 1] = np.uint8(min(max(wg, 0.0), 255.0))
            img[v, u, 2] = np.uint8(min(max(wr, 0.0), 255.0))


@compiled
def splat(
    img: U8,
    window: I32,
    u0: float,
    v0: float,
    inv_cov: F64,
    peak: float,
    bgr_gain: F64,
) -> None:  # pragma: no cover - compiled
    """The reference's ``_splat``: add a Gaussian (inverse covariance ``inv_cov``, row-major
    2x2) of peak ``peak`` DN times ``bgr_gain`` to ``window`` = (v_lo, v_hi, u_lo, u_hi)."""
    a0, a1, a3 = inv_cov[0], inv_cov[1], inv_cov[3]
    for v in range(window[0], window[1]):
        dv = v - v0
        for u in range(window[2], window[3]):
            du = u - u0
            q = a0 * du * du + 2 * a1 * du * dv + a3 * dv * dv
            energy = peak * np.exp(-0.5 * q)
            for c in range(3):
                x = float(img[v, u, c]) + energy * bgr_gain[c]
                img[v, u, c] = np.uint8(min(max(x, 0.0), 255.0))
