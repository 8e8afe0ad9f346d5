"""Kernels of the peak proposal (:mod:`virtual_borders.detection.peaks`).

:func:`peak_maxima` lists the peaks of ``peaks._maxima`` that ``peaks._peak_hits`` marks (a
pixel whose key, contrast << 8 | channel value, is the largest of its 5 x 5 box and whose
contrast is above the offset: the reference's own test, in OpenCV), per channel in row-major
order, as ``np.nonzero`` gives them, so that the caller's ``argpartition`` picks the same ones
among ties.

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
def peak_maxima(shape: tuple[int, int, int], hits: Any, words: Any, keys: Any) -> tuple[Any, Any]:
    """The peaks of an (H, W, C) image (``shape``) whose flat (H W C) mask ``hits`` is
    nonzero at a peak (``words``: its first bytes read 8 at a time, to skip them fast;
    ``keys``: (H, W C) uint16 keys): (P, 3) int32 rows of (row, column, key) and the (C + 1)
    offsets of each channel's rows in it (channel k's are ``rows[starts[k]:starts[k + 1]]``,
    in row-major order, as ``np.nonzero`` of the channel gives them)."""
    _, w, nc = shape
    span = w * nc
    n = 0
    size = len(hits)
    count = np.zeros(nc + 1, np.int64)
    for i in range(len(words)):  # first the count of each channel's peaks
        if words[i] != 0:
            for j in range(8 * i, 8 * i + 8):
                if hits[j] != 0:
                    count[j % nc + 1] += 1
    for j in range(8 * len(words), size):
        if hits[j] != 0:
            count[j % nc + 1] += 1
    starts = np.cumsum(count)
    out = np.empty((starts[nc], 3), np.int32)
    at = starts[:nc].copy()
    j0 = 0
    while j0 < size:
        if j0 + 8 <= size and words[j0 // 8] == 0:  # eight bytes without a peak
            j0 += 8
            continue
        for j in range(j0, min(j0 + 8, size)):
            if hits[j] == 0:
                continue
            y, rest = j // span, j % span
            k = rest % nc
            n = at[k]
            out[n, 0], out[n, 1], out[n, 2] = y, rest // nc, keys[y, rest]
            at[k] = n + 1
        j0 += 8
    return out, starts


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
