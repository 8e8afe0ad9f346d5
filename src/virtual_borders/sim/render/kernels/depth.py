"""The sensor: exposure, colour noise and the depth image with its noise, steps and holes."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from virtual_borders.sim.render.kernels.common import (
    F32,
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

Noise = npt.NDArray[np.int8] | npt.NDArray[np.int16]  # the colour noise bank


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
    color_bank: Noise,
    depth_bank: F32,
    hole_bank: Bools,
    oy: int,
    ox: int,
    dconsts: F32,
    iconsts: I32,
    rect: I32,
    img: U8,
    depth: U16,
) -> None:  # pragma: no cover - compiled
    """The sensor, in the pixels of ``rect`` = (v_lo, v_hi, u_lo, u_hi) (half-open; each
    pixel's noise is the banks' at its own position moved by (oy, ox), so a pixel comes out
    the same in any rectangle): exposure ``gain`` (``cv2.convertScaleAbs``; 0: none), colour
    noise from the bank at offset (oy, ox) (a saturating add; int8, or int16 when the noise
    does not fit) into ``img``; the depth image (mm, 0: hole) into ``depth``.

    ``dconsts`` = (noise per m (0: none), disparity constant k (0: no steps), min m, max m,
    1e-3, 1, 1000, 0.5); ``iconsts`` = (saturation DN, dark DN, random holes on). Per row, one
    loop of colour that also marks the pixels whose colour leaves no depth, then one of depth
    that reads those marks (not the interleaved colours), both branch-free (selects, the 2^23
    rounding trick) so that they vectorise."""
    h, w = flags.shape
    one_gain = gain if gain != 0 else np.float32(1.0)  # rint of an integer DN times 1: itself
    base2 = base.reshape(h, w * 3)
    img2 = img.reshape(h, w * 3)
    bank2 = color_bank.reshape(color_bank.shape[0], color_bank.shape[1] * 3)
    v_lo, v_hi, u_lo, u_hi = rect[0], rect[1], rect[2], rect[3]
    by_colour = np.empty(u_hi - u_lo, np.uint8)
    for v in range(v_lo, v_hi):
        _row_colour(
            base2[v, 3 * u_lo : 3 * u_hi],
            bank2[oy + v, 3 * (ox + u_lo) : 3 * (ox + u_hi)],
            one_gain,
            np.float32(iconsts[0]),
            np.float32(iconsts[1]),
            img2[v, 3 * u_lo : 3 * u_hi],
            by_colour,
        )
        _row_depth(
            z[v, u_lo:u_hi],
            flags[v, u_lo:u_hi],
            depth_bank[oy + v, ox + u_lo : ox + u_hi],
            hole_bank[oy + v, ox + u_lo : ox + u_hi],
            by_colour,
            dconsts,
            iconsts[2] != 0,
            depth[v, u_lo:u_hi],
        )


@compiled
def _row_colour(
    brow: U8,
    crow: Noise,
    gain: np.float32,
    sat: np.float32,
    dark: np.float32,
    orow: U8,
    by_colour: U8,
) -> None:  # pragma: no cover - compiled
    """One row of colour: ``rint_u8(base * gain)`` plus the noise, saturated, per channel;
    ``by_colour`` 1 where the result has no depth (every channel at or above ``sat`` or at
    or below ``dark``)."""
    zero, top = np.float32(0.0), np.float32(255.0)
    for u in range(by_colour.shape[0]):
        b = rint_u8(np.float32(brow[3 * u]) * gain) + np.float32(crow[3 * u])
        g = rint_u8(np.float32(brow[3 * u + 1]) * gain) + np.float32(crow[3 * u + 1])
        r = rint_u8(np.float32(brow[3 * u + 2]) * gain) + np.float32(crow[3 * u + 2])
        b = min(max(b, zero), top)
        g = min(max(g, zero), top)
        r = min(max(r, zero), top)
        orow[3 * u] = np.uint8(b)
        orow[3 * u + 1] = np.uint8(g)
        orow[3 * u + 2] = np.uint8(r)
        hole = (min(b, g, r) >= sat) | (max(b, g, r) <= dark)
        by_colour[u] = np.uint8(hole)


@compiled
def _row_depth(
    zrow: F32,
    frow: U8,
    drow: F32,
    hrow: Bools,
    by_colour: U8,
    dconsts: F32,
    holes: bool,
    dout: U16,
) -> None:  # pragma: no cover - compiled
    """One row of depth (``finish_pass``'s constants), branch-free so that it vectorises."""
    dn, k, zmin, zmax, eps, one = (
        dconsts[0],
        dconsts[1],
        dconsts[2],
        dconsts[3],
        dconsts[4],
        dconsts[5],
    )
    thousand, half = dconsts[6], dconsts[7]
    steps_on = k > 0
    for u in range(zrow.shape[0]):
        zz = zrow[u]
        zz = zz + dn * zz * zz * drow[u]
        zc = zz if zz > eps else eps
        steps = (k / zc + ROUND_MAGIC) - ROUND_MAGIC
        steps = steps if steps > one else one
        zz = k / steps if steps_on else zz
        hole = (frow[u] == NOTHING) | (zz < zmin) | (zz > zmax) | (hrow[u] & holes)
        hole = hole | (by_colour[u] != 0)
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
