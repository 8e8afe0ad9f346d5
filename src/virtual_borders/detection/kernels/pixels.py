"""Pixel kernels: V and the hot cells in one read of the frame, OpenCV's 8-bit BGR -> HSV, and a
rectangle's contrast, colour test and AND mask in one pass.

The default path (:func:`seed_cells`, :func:`rect_stages_box`) never writes V for the whole
frame: its one full read keeps, per band of 16 rows, the largest byte of each column (the
largest V of each pixel column, without separating the channels: one SIMD max per byte), and
only cells whose largest byte reaches ``min_value`` are looked at pixel by pixel. A rectangle's
V and its box mean are then computed over the rectangle (plus half the box window) alone.
"""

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
    "rect_stages_box",
    "rect_stages_red",
    "red_and_grey",
    "reflect_101",
    "seed_cells",
    "seed_limits",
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
def reflect_101(p: int, n: int) -> int:
    """OpenCV's ``borderInterpolate`` for BORDER_REFLECT_101: index ``p`` of a row of ``n``."""
    if n == 1:
        return 0
    while p < 0 or p >= n:
        p = -p if p < 0 else 2 * n - 2 - p
    return p


@compiled
def seed_cells(
    flat: Any, w: int, cell: int, limits: tuple[int, int, int], tables: tuple[Any, Any, Any, Any]
) -> tuple[Any, int]:
    """The (ceil(H / cell), ceil(W / cell)) cells of the frame (its (H, 3 W) interleaved BGR
    bytes) that hold a seed, and how many they are. A seed is a pixel with V >= ``min_value``
    whose colour-or-core verdict holds (``tables`` = bits, verdicts, sdiv, hdiv as
    :func:`rect_stages` reads them). A blob can pass only with its centre on a seed: the
    centre lies on the blob, every blob pixel is in the colour or core mask, and the centre's
    V must reach ``min_value``.

    ``limits`` = (min_value, core_min_value, the least V - min(B, G, R) of a saturation >=
    min_saturation at V >= min_value: see :func:`seed_limits`). One read of the frame keeps
    the largest byte of each column per band of ``cell`` rows (SIMD). Only in a band where a
    cell's largest byte reaches ``min_value``, a necessary test in bytes (V >= min_value and
    either V >= core_min_value, as the core needs, or V - min(B, G, R) at least the third
    limit, as every colour box's saturation needs; vectorised) runs along each row of the
    band from its first to its last such cell, and the HSV conversion and the verdict only
    at the pixels that pass it in such a cell not yet known to hold a seed
    (:func:`_seed_band`)."""
    min_value = limits[0]
    h = flat.shape[0]
    gh, gw = (h + cell - 1) // cell, (w + cell - 1) // cell
    cells = np.zeros((gh, gw), np.bool_)
    n = 3 * w
    top = np.empty(n, np.uint8)  # the largest byte of each column within the band of cells
    hot = np.zeros(gw, np.bool_)  # cells of the band whose largest byte reaches min_value
    cell_of = np.empty(w, np.int64)  # each column's cell
    for x in range(w):
        cell_of[x] = x // cell
    buffers = (np.empty(3 * w, np.uint8), np.empty(w, np.int64), cell_of)
    count = 0
    for cy in range(gh):
        ya, yb = cy * cell, min(h, cy * cell + cell)
        first = flat[ya]
        for i in range(n):
            top[i] = first[i]
        for y in range(ya + 1, yb):
            row = flat[y]
            for i in range(n):  # one byte-wise max per row (vectorised by the compiler)
                top[i] = max(top[i], row[i])
        band = np.uint8(0)
        for i in range(n):  # one vectorised reduction: most bands of a frame hold no seed
            band = max(band, top[i])
        if band < min_value:
            continue
        some = False
        for cx in range(gw):
            seg = top[3 * cx * cell : 3 * min(w, cx * cell + cell)]
            best = np.uint8(0)
            for i in range(len(seg)):
                best = max(best, seg[i])
            hot[cx] = best >= min_value
            some |= hot[cx]
        if some:
            _seed_band(flat, (ya, yb), cell, hot, cells[cy], buffers, limits, tables)
            for cx in range(gw):
                count += cells[cy, cx]
    return cells, count


def seed_limits(min_value: int, core_min_value: int, min_saturation: int) -> tuple[int, int, int]:
    """:func:`seed_cells`' limits: (min_value, core_min_value, the least V - min(B, G, R) of
    a pixel with V >= min_value and OpenCV's saturation >= min_saturation). The saturation is
    round(4096 * 255 / V) (V - min) / 4096 rounded, at most (V - min) 255 / V + 0.5 + 1 / 32,
    so it reaches min_saturation S > 0 only with 255 (V - min) > (S - 1) V >= (S - 1)
    min_value."""
    least = 0 if min_saturation <= 0 else (min_saturation - 1) * min_value // 255 + 1
    return int(min_value), int(core_min_value), int(least)


@compiled
def _seed_band(
    flat: Any,
    rows: tuple[int, int],
    cell: int,
    hot: Any,
    out: Any,
    buffers: tuple[Any, Any, Any],
    limits: tuple[int, int, int],
    tables: tuple[Any, Any, Any, Any],
) -> None:
    """Decide the ``hot`` cells of one band (rows ``rows``) of :func:`seed_cells`: ``out[cx]``
    becomes True where the cell holds a seed. ``buffers`` (uint8 room for a row's bytes,
    int64 room for a row's pixels, each column's cell) are scratch space.

    The necessary test at every byte from the first to the last hot cell, OR-ed over the
    band (contiguous and in bytes, the difference truncated to 8 bits, as it fits:
    vectorised; only each pixel's first byte counts, :func:`_necessary`), gives the cells
    where it holds somewhere; then row by row over the columns from the first to the last of
    those, until each holds a seed: the test again, the columns of the pixels that pass it,
    found without a branch, and the HSV verdict only at those whose cell holds no seed yet.
    One loop per row over the span rather than one per cell and row: a fraction of the loop
    overhead on bright floors, where most cells of a band are hot and hold no seed."""
    flags, picked, cell_of = buffers
    bits, verdicts, sdiv, hdiv = tables
    w = flat.shape[1] // 3
    first, last, left = _tested_cells(flat, rows, cell, hot, flags, limits)
    if left == 0:
        return
    xa, xb = first * cell, min(w, (last + 1) * cell)
    n = xb - xa
    for y in range(rows[0], rows[1]):
        # two bytes beyond the span where the row has them: the last pixel's test
        seg = flat[y, 3 * xa : min(3 * w, 3 * xb + 2)]
        row = flags[: len(seg)]
        _necessary(seg, row, limits, False)
        k = 0
        for x in range(n):  # without a branch: on a bright texture it would be mispredicted
            picked[k] = x
            k += row[3 * x]
        for j in range(k):
            x = picked[j]
            c = cell_of[xa + x]
            if out[c]:
                continue
            i = 3 * x
            hue, sat, val = _hsv(
                np.int32(seg[i]), np.int32(seg[i + 1]), np.int32(seg[i + 2]), sdiv, hdiv
            )
            if verdicts[0, bits[0, hue] + bits[1, sat] + bits[2, val]] != 0:
                out[c] = True
                left -= 1
        if left == 0:
            return


@compiled
def _tested_cells(
    flat: Any,
    rows: tuple[int, int],
    cell: int,
    hot: Any,
    flags: Any,
    limits: tuple[int, int, int],
) -> tuple[int, int, int]:
    """The first and the last of the ``hot`` cells of a band of :func:`_seed_band` where the
    necessary test holds at some pixel, and how many they are: the test at every byte from
    the first to the last hot cell, OR-ed over the band's rows into ``flags`` (scratch)."""
    gw, w = len(hot), flat.shape[1] // 3
    first, last = gw, -1  # the hot cells of the band lie within these
    for cx in range(gw):
        if hot[cx]:
            first, last = min(first, cx), cx
    xa, xb = first * cell, min(w, (last + 1) * cell)
    acc = flags[: 3 * (xb - xa)]
    acc[:] = 0
    for y in range(rows[0], rows[1]):
        _necessary(flat[y, 3 * xa : 3 * xb], acc, limits, True)
    hot_first, hot_last = first, last
    count = 0
    first, last = gw, -1
    for c in range(hot_first, hot_last + 1):
        some = np.uint8(0)
        if hot[c]:
            for x in range(c * cell - xa, min(w, c * cell + cell) - xa):
                some |= acc[3 * x]
        if some:
            count += 1
            first, last = min(first, c), c
    return first, last, count


@compiled
def _necessary(seg: Any, acc: Any, limits: tuple[int, int, int], accumulate: bool) -> None:
    """The necessary test of :func:`seed_cells` at every byte of ``seg`` (a row's interleaved
    bytes) but the last two, into ``acc`` (OR-ed into it with ``accumulate``): 1 where the
    pixel starting at that byte may be a seed."""
    mv, cm, dmin = np.uint8(limits[0]), np.uint8(limits[1]), np.uint8(limits[2])
    keep = np.uint8(1 if accumulate else 0)  # no branch in the loop: it stays vectorised
    for i in range(len(seg) - 2):
        v = max(seg[i], seg[i + 1], seg[i + 2])
        d = np.uint8(v - min(seg[i], seg[i + 1], seg[i + 2]))
        acc[i] = (acc[i] & keep) | (np.uint8(v >= mv) & (np.uint8(v >= cm) | np.uint8(d >= dmin)))


@compiled
def rect_stages_box(
    flat: Any,
    rect: tuple[int, int, int, int],
    win: int,
    offset: int,
    bits: Any,
    verdicts: Any,
    sdiv: Any,
    hdiv: Any,
) -> tuple[Any, Any, Any, Any]:
    """:func:`rect_stages` computing V and its box mean itself: V over ``rect`` grown by half
    the ``win`` x ``win`` box (mirrored at the frame's edges as OpenCV's BORDER_REFLECT_101),
    the box sums by running column sums and a prefix sum along each row (exact integers), and
    the mean rounded as ``cv2.blur`` rounds it (``win`` odd: a sum is never half-way between
    two means, so rounding the float quotient is exact; a test checks every sum). Returns the
    rectangle's V, then what :func:`rect_stages` returns."""
    x0, y0, x1, y1 = rect
    big_h, big_w = flat.shape[0], flat.shape[1] // 3
    m = win // 2
    h, w = y1 - y0, x1 - x0
    cw = w + 2 * m
    crop = _value_crop(flat, (x0 - m, y0 - m, x1 + m, y1 + m), big_w, big_h)
    size = max(16, h * w // 16)
    points = np.empty((size, 2), np.int32)
    contrast = np.empty(size, np.uint8)
    colour = np.empty(size, np.uint8)
    bright = np.empty(w, np.int64)  # the columns of a row's locally bright pixels
    above = np.empty(w, np.int32)  # V - mean along a row
    column = np.zeros(cw, np.int32)  # sums of V over the box's rows, per crop column
    prefix = np.zeros(cw + 1, np.int32)
    for i in range(2 * m + 1):
        row = crop[i]
        for j in range(cw):
            column[j] += row[j]
    inv = 1.0 / (win * win)
    # rows read through flat views with unsigned indices, not row slices (see _value_crop)
    crop1, flat1 = crop.reshape(crop.size), flat.reshape(flat.size)
    one, span = np.uint64(1), np.uint64(2 * m + 1)
    n = 0
    for y in range(h):
        if y > 0:
            enter, leave = np.uint64((y + 2 * m) * cw), np.uint64((y - 1) * cw)
            for j in range(cw):
                uj = np.uint64(j)
                column[j] += np.int32(crop1[enter + uj]) - np.int32(crop1[leave + uj])
        total = np.int32(0)
        for j in range(cw):
            total += column[j]
            prefix[j + 1] = total
        vrow = np.uint64((y + m) * cw + m)
        for x in range(w):
            ux = np.uint64(x)
            mean = np.int32((prefix[span + ux] - prefix[ux]) * inv + 0.5)
            above[x] = np.int32(crop1[vrow + ux]) - mean
        if n + w > len(contrast):  # room for a whole row (not inside the loops: it slows them)
            points, contrast, colour = _grow(points, contrast, colour, n + w)
        src = np.uint64((y0 + y) * flat.shape[1] + 3 * x0)
        k = 0
        for x in range(w):  # without a branch (see rect_stages)
            bright[k] = x
            k += int(above[x] > offset)
        for j in range(k):
            x = bright[j]
            at = src + np.uint64(3 * x)
            hue, sat, val = _hsv(
                np.int32(flat1[at]),
                np.int32(flat1[at + one]),
                np.int32(flat1[at + one + one]),
                sdiv,
                hdiv,
            )
            code = bits[0, hue] + bits[1, sat] + bits[2, val]
            if verdicts[0, code] == 0:
                continue
            points[n, 0], points[n, 1] = x, y
            contrast[n], colour[n] = above[x], verdicts[1, code]
            n += 1
    return crop[m : m + h, m : m + w], points[:n], contrast[:n], colour[:n]


@compiled
def _value_crop(flat: Any, rect: tuple[int, int, int, int], big_w: int, big_h: int) -> Any:
    """V of ``rect`` (x0, y0, x1, y1; may reach beyond the frame, whose pixels are then
    mirrored as BORDER_REFLECT_101 mirrors them) of the frame (its interleaved bytes,
    C-contiguous).

    The columns inside the frame are read through flat views with unsigned indices: a
    row's slices would cost more than its pixels in a small crop (each view is made and
    reference-counted), and the compiler then knows no index is negative."""
    x0, y0, x1, y1 = rect
    ch, cw = y1 - y0, x1 - x0
    crop = np.empty((ch, cw), np.uint8)
    xa, xb = max(0, x0), min(big_w, x1)  # the columns inside the frame
    n = max(0, xb - xa)
    flat1, crop1 = flat.reshape(flat.size), crop.reshape(crop.size)
    one, three, stride = np.uint64(1), np.uint64(3), np.uint64(flat.shape[1])
    mirrored = x0 < 0 or x1 > big_w
    for i in range(ch):
        y = reflect_101(y0 + i, big_h)
        src = np.uint64(y) * stride + three * np.uint64(xa)
        dst = np.uint64(i * cw + xa - x0)
        for j in range(n):
            at = src + three * np.uint64(j)
            crop1[dst + np.uint64(j)] = max(flat1[at], flat1[at + one], flat1[at + one + one])
        if mirrored:
            row, out = flat[y], crop[i]
            for j in range(xa - x0):  # the mirrored columns on the left
                k = 3 * reflect_101(x0 + j, big_w)
                out[j] = max(row[k], row[k + 1], row[k + 2])
            for j in range(xb - x0, cw):  # and on the right
                k = 3 * reflect_101(x0 + j, big_w)
                out[j] = max(row[k], row[k + 1], row[k + 2])
    return crop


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
