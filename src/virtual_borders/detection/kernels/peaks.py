"""Kernels of the peak proposal (:mod:`virtual_borders.detection.peaks`).

:func:`peak_maxima` is ``peaks._maxima``'s search in one pass: a pixel is a peak when its
contrast is above the offset and its key (contrast << 8 | channel value) is the largest of the
5 x 5 box around it, the box clipped to the image (``cv2.dilate`` with BORDER_REPLICATE takes
the maximum over exactly those pixels: a replicated pixel repeats one inside). The contrast
test comes first, so the 25 keys are read only around the few pixels above the offset (a key
below the offset's cannot be a peak whatever its neighbours: the same decision). Peaks come
out per channel in row-major order, as ``np.nonzero`` gives them, so that the caller's
``argpartition`` picks the same ones among ties.

:func:`describe_peak` is ``peaks._describe`` in compiled code, bit for bit: the rise above the
ring is an integer (uint8 minus an integer, in float32, exact), so its sums (total and first
moments) are exact integers in any order; the second moments are float64 sums of rounded
products, which are summed in numpy's order (:func:`pairwise_sum`, numpy's ``pairwise_sum``
for the at most 25 values of a 5 x 5 box: one by one below 8, else eight running sums
combined as ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)) and the rest added one by one), and the
formulas are the reference's in the same order.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from virtual_borders.detection.kernels.jit import compiled

__all__ = ["describe_peak", "pairwise_sum", "peak_maxima"]

_HALF_PX = 2  # the 5 x 5 box of the local maximum and of the centroid


@compiled
def peak_maxima(contrast: Any, channels: Any, hits: Any, words: Any) -> tuple[Any, Any]:
    """The peaks of the (H, W, C) uint8 ``contrast`` whose channel values are ``channels``:
    (P, 3) int32 rows of (row, column, key) and the (C + 1) offsets of each channel's rows
    in it (channel k's peaks are ``rows[starts[k]:starts[k + 1]]``, row-major). ``hits``: the
    flat (H W C) candidates, nonzero where the contrast is above the offset and the largest
    of its 5 x 5 box; ``words``: its first bytes read 8 at a time (uint64), to skip them fast.

    A peak's key (contrast << 8 | value) is the largest of its box, so its contrast (the
    key's high byte) is the box's largest contrast: a peak is a candidate, and each
    candidate is held to the full test on the keys."""
    _, w, nc = contrast.shape
    cap = 256
    found = np.empty((cap, 4), np.int32)
    n = 0
    size = len(hits)
    j0 = 0
    while j0 < size:
        if j0 + 8 <= size and words[j0 // 8] == 0:  # eight bytes without a candidate
            j0 += 8
            continue
        for j in range(j0, min(j0 + 8, size)):
            if hits[j] == 0:
                continue
            y, rest = j // (w * nc), j % (w * nc)
            x, k = rest // nc, rest % nc
            if not _is_peak(contrast, channels, y, x, k):
                continue
            if n == cap:
                cap *= 2
                more = np.empty((cap, 4), np.int32)
                more[:n] = found[:n]
                found = more
            found[n, 0], found[n, 1] = y, x
            found[n, 2], found[n, 3] = _key(contrast, channels, y, x, k), k
            n += 1
        j0 += 8
    out = np.empty((n, 3), np.int32)
    starts = np.zeros(nc + 1, np.int64)
    m = 0
    for k in range(nc):  # by channel, each in the order found (row-major)
        for i in range(n):
            if found[i, 3] == k:
                out[m, 0], out[m, 1], out[m, 2] = found[i, 0], found[i, 1], found[i, 2]
                m += 1
        starts[k + 1] = m
    return out, starts


@compiled
def _is_peak(contrast: Any, channels: Any, y: int, x: int, k: int) -> bool:
    """Whether the key at (y, x) of channel k is the largest of its 5 x 5 box (clipped)."""
    h, w = contrast.shape[0], contrast.shape[1]
    key = _key(contrast, channels, y, x, k)
    for yy in range(max(0, y - _HALF_PX), min(h, y + _HALF_PX + 1)):
        for xx in range(max(0, x - _HALF_PX), min(w, x + _HALF_PX + 1)):
            if _key(contrast, channels, yy, xx, k) > key:
                return False
    return True


@compiled
def _key(contrast: Any, channels: Any, y: int, x: int, k: int) -> Any:
    """The peak key of (y, x) in channel k: contrast << 8 | the channel's value (int32)."""
    return (np.int32(contrast[y, x, k]) << 8) | np.int32(channels[y, x, k])


@compiled
def pairwise_sum(values: Any, n: int) -> Any:
    """numpy's sum of the first ``n`` (at most 128) float64 ``values``, in its order."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += values[i]
        return res
    r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
    r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
    i = 8
    while i < n - (n % 8):
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += values[i]
        i += 1
    return res


@compiled
def _rise(level: Any, ring: int) -> int:
    """How far ``level`` (uint8) rises above ``ring``, 0 below it (the reference's float32
    ``max(channel - ring, 0)``: an integer, exact)."""
    rise = int(level) - ring
    return rise if rise > 0 else 0


@compiled
def describe_peak(channel: Any, ring: int, row: int, col: int, value: Any) -> Any:
    """``peaks._describe`` at (``row``, ``col``) of the (H, W) uint8 ``channel`` (possibly a
    strided view) whose ring mean there is ``ring``: float64 [u, v, V, area, circularity,
    major axis px], or an empty array when nothing rises above the ring."""
    h, w = channel.shape
    k = _HALF_PX
    y0, y1 = max(0, row - k), min(h, row + k + 1)
    x0, x1 = max(0, col - k), min(w, col + k + 1)
    total = 0
    sx = 0
    sy = 0
    top = 0
    for y in range(y0, y1):
        for x in range(x0, x1):
            rise = _rise(channel[y, x], ring)
            total += rise
            sx += rise * x
            sy += rise * y
            top = max(top, rise)
    if total <= 0:
        return np.empty(0)
    # exact integers (at most 25 x 255 x the image's size), so the float quotients are the
    # reference's float sums divided by its float total
    cu, cv = float(sx) / float(total), float(sy) / float(total)
    du = np.empty(25)
    dv = np.empty(25)
    n = 0
    for y in range(y0, y1):  # row-major, as boolean indexing gives them
        for x in range(x0, x1):
            rise = _rise(channel[y, x], ring)
            if 2 * rise >= top:  # rise >= float32(0.5) * max: exact, both are integers
                du[n] = x - cu
                dv[n] = y - cv
                n += 1
    prod = np.empty(25)
    for i in range(n):
        prod[i] = du[i] * du[i]
    a = pairwise_sum(prod, n) / n + 1.0 / 12.0
    for i in range(n):
        prod[i] = dv[i] * dv[i]
    b = pairwise_sum(prod, n) / n + 1.0 / 12.0
    for i in range(n):
        prod[i] = du[i] * dv[i]
    c = pairwise_sum(prod, n) / n
    d = a - b
    half = math.sqrt(max(0.0, 0.25 * (d * d) + c * c))
    major, minor = 0.5 * (a + b) + half, max(0.5 * (a + b) - half, 1e-12)
    out = np.empty(6)
    out[0], out[1] = cu, cv
    out[2] = value[math.floor(cv + 0.5), math.floor(cu + 0.5)]
    out[3] = n
    out[4] = math.sqrt(minor / major)
    out[5] = 4.0 * math.sqrt(major)
    return out
