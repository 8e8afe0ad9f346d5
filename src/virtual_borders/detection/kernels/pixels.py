"""Pixel kernels: V and the hot cells in one read of the frame, OpenCV's 8-bit BGR -> HSV, and a
rectangle's contrast, colour test and AND mask in one pass."""

from __future__ import annotations

from typing import Any

import numpy as np

from virtual_borders.detection.kernels.jit import compiled

__all__ = [
    "HDIV",
    "HSV_SHIFT",
    "SDIV",
    "bgr_to_hsv",
    "rect_stages",
    "rect_stages_red",
    "red_and_grey",
    "value_and_cells",
]

HSV_SHIFT = 12  # OpenCV's hsv_shift
# OpenCV's tables: saturate_cast<int>((255 << 12) / i), saturate_cast<int>((180 << 12) / (6 i));
# no quotient is a tie at .5 for i <= 255, so rounding half up is OpenCV's rounding.
_I = np.arange(1, 256, dtype=np.float64)
SDIV = np.concatenate([[0], np.floor((255 << HSV_SHIFT) / _I + 0.5)]).astype(np.int32)
HDIV = np.concatenate([[0], np.floor((180 << HSV_SHIFT) / (6.0 * _I) + 0.5)]).astype(np.int32)
_HALF = 1 << (HSV_SHIFT - 1)


@compiled
def _hsv(b: Any, g: Any, r: Any, sdiv: Any, hdiv: Any) -> tuple[int, int, int]:
    """OpenCV's 8-bit BGR -> HSV (hue 0..179) of one pixel."""
    v = max(b, g, r)
    diff = v - min(b, g, r)
    s = (diff * sdiv[v] + _HALF) >> HSV_SHIFT
    if v == r:
        h = g - b
    elif v == g:
        h = b - r + 2 * diff
    else:
        h = r - g + 4 * diff
    h = (h * hdiv[diff] + _HALF) >> HSV_SHIFT
    if h < 0:
        h += 180
    return h, s, v


@compiled
def bgr_to_hsv(bgr: Any, sdiv: Any, hdiv: Any) -> Any:
    """(N, 3) BGR uint8 -> (N, 3) HSV uint8, as ``cv2.cvtColor(..., COLOR_BGR2HSV)``."""
    out = np.empty_like(bgr)
    for i in range(bgr.shape[0]):
        h, s, v = _hsv(np.int32(bgr[i, 0]), np.int32(bgr[i, 1]), np.int32(bgr[i, 2]), sdiv, hdiv)
        out[i, 0], out[i, 1], out[i, 2] = h, s, v
    return out


@compiled
def value_and_cells(flat: Any, w: int, cell: int, value: Any) -> Any:
    """Write V = max(B, G, R) of the frame, given as its (H, 3 W) interleaved bytes, into
    ``value`` (H, W) and return the (ceil(H / cell), ceil(W / cell)) largest V of each cell."""
    h = flat.shape[0]
    gh, gw = (h + cell - 1) // cell, (w + cell - 1) // cell
    cells = np.zeros((gh, gw), np.uint8)
    top = np.empty(w, np.uint8)  # the largest V of each column within the band of cells
    for cy in range(gh):
        top[:] = 0
        for y in range(cy * cell, min(h, cy * cell + cell)):
            src, dst = flat[y], value[y]
            # two simple loops (each vectorised by the compiler) rather than one
            for x in range(w):
                dst[x] = max(src[3 * x], src[3 * x + 1], src[3 * x + 2])
            for x in range(w):
                top[x] = max(top[x], dst[x])
        for cx in range(gw):
            best = np.uint8(0)
            for x in range(cx * cell, min(w, cx * cell + cell)):
                best = max(best, top[x])
            cells[cy, cx] = best
    return cells


@compiled
def rect_stages(
    flat: Any,
    value: Any,
    mean: Any,
    origin: tuple[int, int],
    rect: tuple[int, int, int, int],
    offset: int,
    bits: Any,
    verdicts: Any,
    sdiv: Any,
    hdiv: Any,
) -> tuple[Any, Any, Any]:
    """The pixel stages of ``rect`` (x0, y0, x1, y1, frame pixels) of the frame (``flat``: its
    (H, 3 W) interleaved BGR bytes) with its V channel ``value``; ``mean`` is the box mean of V
    over a rectangle starting at ``origin`` (x, y) that holds ``rect``. ``bits`` (3, 256) are
    the per-channel code bits, ``verdicts`` (2, 256) the (colour OR core, colour) verdicts of a
    code (0 / 255).

    Returns the AND mask's pixels ((N, 2) int32 x, y in ``rect``'s pixels, raster order) with
    their contrast (V - mean, uint8) and true-colour verdict (0 / 255).
    """
    x0, y0, x1, y1 = rect
    ox, oy = origin
    h, w = y1 - y0, x1 - x0
    size = max(16, h * w // 16)
    points = np.empty((size, 2), np.int32)
    contrast = np.empty(size, np.uint8)
    colour = np.empty(size, np.uint8)
    bright = np.empty(w, np.int64)  # the columns of a row's locally bright pixels
    n = 0
    for y in range(h):
        # row slices indexed from 0: the compiler then knows no index is negative
        vrow, mrow = value[y0 + y, x0:x1], mean[y0 + y - oy, x0 - ox : x1 - ox]
        src = flat[y0 + y, 3 * x0 : 3 * x1]
        if n + w > len(contrast):  # room for a whole row (not inside the loops: it slows them)
            points, contrast, colour = _grow(points, contrast, colour, n + w)
        # without a branch (the bright pixels of a texture are scattered: a branch per pixel
        # would be mispredicted at every one of them)
        m = 0
        for x in range(w):
            bright[m] = x
            m += int(np.int32(vrow[x]) - np.int32(mrow[x]) > offset)
        for j in range(m):
            x = bright[j]
            i = 3 * x
            hue, sat, val = _hsv(
                np.int32(src[i]), np.int32(src[i + 1]), np.int32(src[i + 2]), sdiv, hdiv
            )
            code = bits[0, hue] + bits[1, sat] + bits[2, val]
            if verdicts[0, code] == 0:
                continue
            points[n, 0], points[n, 1] = x, y
            contrast[n], colour[n] = vrow[x] - mrow[x], verdicts[1, code]
            n += 1
    return points[:n], contrast[:n], colour[:n]


@compiled
def rect_stages_red(
    flat: Any,
    value: Any,
    means: tuple[Any, Any, Any],
    origin: tuple[int, int],
    rect: tuple[int, int, int, int],
    offsets: tuple[int, int, int],
    bits: Any,
    verdicts: Any,
    sdiv: Any,
    hdiv: Any,
) -> tuple[Any, Any, Any, Any, Any, Any]:
    """:func:`rect_stages` with the red path: ``means`` are the box means of V, of the red
    excess R - max(G, B) (saturated at 0) and of the grey level (B + G + R) // 3, each over
    the same rectangle starting at ``origin``; ``offsets`` are (local_offset,
    red_excess_offset, grey_offset), -1 for a test that is off. Returns the AND mask's pixels,
    contrast and colour as :func:`rect_stages` does, then the red path's pixels (red excess or
    grey level above its mean by more than its offset), their contrast (the larger of the two
    tests' level - mean, saturated at 0) and colour verdict."""
    x0, y0, x1, y1 = rect
    ox, oy = origin
    mean, red_mean, grey_mean = means
    offset, red_offset, grey_offset = offsets
    h, w = y1 - y0, x1 - x0
    size = max(16, h * w // 16)
    points = np.empty((size, 2), np.int32)
    contrast = np.empty(size, np.uint8)
    colour = np.empty(size, np.uint8)
    rpoints = np.empty((size, 2), np.int32)
    rcontrast = np.empty(size, np.uint8)
    rcolour = np.empty(size, np.uint8)
    picked = np.empty(w, np.int64)  # the columns of a row's bright or red-path pixels
    above = np.empty(w, np.int32)  # the red path's contrast, -1 where it does not pass
    n = nr = 0
    for y in range(h):
        vrow, mrow = value[y0 + y, x0:x1], mean[y0 + y - oy, x0 - ox : x1 - ox]
        rrow = red_mean[y0 + y - oy, x0 - ox : x1 - ox]
        grow = grey_mean[y0 + y - oy, x0 - ox : x1 - ox]
        src = flat[y0 + y, 3 * x0 : 3 * x1]
        if n + w > len(contrast):
            points, contrast, colour = _grow(points, contrast, colour, n + w)
        if nr + w > len(rcontrast):
            rpoints, rcontrast, rcolour = _grow(rpoints, rcontrast, rcolour, nr + w)
        _red_row(src, rrow, grow, (red_offset, grey_offset), above)
        m = 0
        for x in range(w):
            picked[m] = x
            m += int((np.int32(vrow[x]) - np.int32(mrow[x]) > offset) | (above[x] >= 0))
        for j in range(m):
            x = picked[j]
            i = 3 * x
            hue, sat, val = _hsv(
                np.int32(src[i]), np.int32(src[i + 1]), np.int32(src[i + 2]), sdiv, hdiv
            )
            code = bits[0, hue] + bits[1, sat] + bits[2, val]
            if np.int32(vrow[x]) - np.int32(mrow[x]) > offset and verdicts[0, code] != 0:
                points[n, 0], points[n, 1] = x, y
                contrast[n], colour[n] = vrow[x] - mrow[x], verdicts[1, code]
                n += 1
            if above[x] >= 0:
                rpoints[nr, 0], rpoints[nr, 1] = x, y
                rcontrast[nr], rcolour[nr] = above[x], verdicts[1, code]
                nr += 1
    return points[:n], contrast[:n], colour[:n], rpoints[:nr], rcontrast[:nr], rcolour[:nr]


@compiled
def red_and_grey(flat: Any, rect: tuple[int, int, int, int]) -> tuple[Any, Any]:
    """The red excess R - max(G, B) (saturated at 0) and the grey level (B + G + R) // 3 of
    ``rect`` (x0, y0, x1, y1) of the frame given as its (H, 3 W) interleaved BGR bytes, as
    ``stages.red_excess`` and ``stages.grey_level`` give them, in one pass."""
    x0, y0, x1, y1 = rect
    h, w = y1 - y0, x1 - x0
    red = np.empty((h, w), np.uint8)
    grey = np.empty((h, w), np.uint8)
    for y in range(h):
        src, rrow, grow = flat[y0 + y, 3 * x0 : 3 * x1], red[y], grey[y]
        for x in range(w):
            b, g, r = np.int32(src[3 * x]), np.int32(src[3 * x + 1]), np.int32(src[3 * x + 2])
            top = g if g > b else b
            rrow[x] = r - top if r > top else np.int32(0)
            grow[x] = (b + g + r) // np.int32(3)
    return red, grey


@compiled
def _red_row(src: Any, red_mean: Any, grey_mean: Any, offsets: tuple[int, int], above: Any) -> None:
    """The red path's test along one row (``src``: its interleaved BGR bytes; the two box
    means; (red_excess_offset, grey_offset), -1 for off): ``above`` gets each pixel's contrast
    where it passes, else -1."""
    red_offset, grey_offset = offsets
    red_on, grey_on = red_offset >= 0, grey_offset >= 0
    for x in range(len(red_mean)):
        i = 3 * x
        b, g, r = np.int32(src[i]), np.int32(src[i + 1]), np.int32(src[i + 2])
        c = np.int32(0)
        passed = np.int32(0)
        if red_on:
            top = g if g > b else b
            e = (r - top if r > top else np.int32(0)) - np.int32(red_mean[x])
            c = e if e > c else c
            passed |= np.int32(e > red_offset)
        if grey_on:
            e = (b + g + r) // np.int32(3) - np.int32(grey_mean[x])
            c = e if e > c else c
            passed |= np.int32(e > grey_offset)
        above[x] = c if passed else np.int32(-1)


@compiled
def _grow(points: Any, contrast: Any, colour: Any, needed: int) -> tuple[Any, Any, Any]:
    """The three buffers, copied into ones at least twice as long and ``needed`` long."""
    n = len(contrast)
    size = max(2 * n, needed)
    more = (np.empty((size, 2), np.int32), np.empty(size, np.uint8), np.empty(size, np.uint8))
    more[0][:n], more[1][:n], more[2][:n] = points, contrast, colour
    return more
