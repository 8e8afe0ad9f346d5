"""The sensor: exposure, colour noise and the depth image with its noise, steps and holes."""

from __future__ import annotations

import numpy as np

from virtual_borders.sim.render.kernels.common import (
    F32,
    I16,
    I32,
    NOTHING,
    ROUND_MAGIC,
    U8,
    U16,
    Bools,
    compiled,
    rint_u8,
)

__all__ = ["finish_pass", "redepth"]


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
        steps = (k / zc + ROUND_MAGIC) - ROUND_MAGIC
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
                x = rint_u8(np.float32(brow[i]) * gain)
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
                steps = (k / zc + ROUND_MAGIC) - ROUND_MAGIC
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
