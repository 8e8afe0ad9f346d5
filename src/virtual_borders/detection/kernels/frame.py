"""The default path's whole frame in one compiled call: seed cells, their regions, each
region's stages and blobs.

Each step is the kernel it was when Python called them one by one (:func:`.seed_cells`,
:func:`.cell_groups`, :func:`.region_spots`), with the same arguments; only the Python glue
between them (the regions of :func:`~virtual_borders.detection.regions.seed_regions`, the
whole-frame rule: the whole frame is one region when the regions, without the box window's
margins, cover more than ``full_frame_fraction`` of it; the loop over the regions) moved
in here, so a frame costs one dispatch from Python instead of one per region, plus one per
tuple of arrays it unpacks. A region
whose blob may continue beyond its edge is handed back (its own rectangle, not grown): the
detector grows it (:func:`~virtual_borders.detection.regions.grown`) and runs it alone.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from virtual_borders.detection.kernels.blobs import cell_groups, region_spots
from virtual_borders.detection.kernels.depth import DEPTH_PARAMS, depth_rows
from virtual_borders.detection.kernels.jit import compiled
from virtual_borders.detection.kernels.pixels import seed_cells

__all__ = [
    "DETECTION_FIELDS",
    "FRAME_FLOATS",
    "FRAME_INTS",
    "NO_DEPTH",
    "frame_detections",
    "frame_spots",
]

# what frame_spots reads from its two parameter arrays, in order
FRAME_INTS = (
    "cell_px",
    "pad_px",
    "min_value",
    "core_min_value",
    "least_contrast",
    "local_window_px",
    "local_offset",
)
FRAME_FLOATS = (
    "min_area_px",
    "max_area_px",
    "min_colour_fraction",
    "min_circularity",
    "full_frame_fraction",
)
# frame_detections' output rows: a SpotDetection's fields (NaN: None)
DETECTION_FIELDS = ("u", "v", "value", "area_px", "circularity", "diameter_m", "depth_m")
# frame_detections' depth modes: no depth filter, uint16 millimetres, float metres
NO_DEPTH, DEPTH_MM, DEPTH_M = 0, 1, 2


@compiled
def frame_spots(
    flat: Any,
    w: int,
    ints: Any,
    floats: Any,
    tables: Any,
    divisors: Any,
    ox: int,
    oy: int,
) -> tuple[Any, Any]:
    """The default path's blobs of a searched image (``flat``: its (H, 3 W) interleaved BGR
    bytes; it starts at (``ox``, ``oy``) of the frame) in the frame's pixels: rows of
    :data:`.SPOT_FIELDS` (each blob once, in the order the regions give them), and the
    regions ((k, 4) x0, y0, x1, y1) whose blob may continue beyond them, to be grown and run
    again.

    ``ints`` (int64) are :data:`FRAME_INTS`, ``floats`` (float64)
    :data:`FRAME_FLOATS`; ``tables`` (5, 256) uint8 stacks the (3, 256) code bits and the
    (2, 256) verdicts, ``divisors`` (2, 256) int32 OpenCV's sdiv and hdiv tables. Plain
    arrays, not tuples: numba types them fast at each call."""
    h = flat.shape[0]
    cell, pad = ints[0], ints[1]
    limits = (ints[2], ints[3], ints[4])
    bits, verdicts = tables[0:3], tables[3:5]
    sdiv, hdiv = divisors[0], divisors[1]
    stages = (ints[5], ints[6], bits, verdicts, sdiv, hdiv)
    area_limits = (floats[0], floats[1])
    blob_limits = (floats[2], floats[3], ints[2])
    cells, count = seed_cells(flat, w, cell, limits, (bits, verdicts, sdiv, hdiv))
    none = np.empty((0, 4), np.int64)
    if count == 0:
        return np.empty((0, 6), np.float64), none
    rects = _regions(cell_groups(cells), cell, pad, w, h)
    # the rectangles themselves, not their box margins: a bright rug's 21 scattered regions
    # whose margins add up to 56 % of the frame cost 0.6 of the whole frame's stages
    if _area(rects, 0, w, h) > floats[4] * h * w:
        rects = np.array([[0, 0, w, h]], np.int64)  # the stages once over the frame
    found = np.empty((0, 6), np.float64)
    open_ended = np.zeros(len(rects), np.bool_)
    for k in range(len(rects)):
        x0, y0, x1, y1 = rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3]
        rows, more = region_spots(
            flat,
            (x0, y0, x1, y1),
            stages,
            (x0 > 0, y0 > 0, x1 < w, y1 < h),
            area_limits,
            blob_limits,
            (ox, oy),
        )
        if more:
            open_ended[k] = True
        elif len(rows):
            found = _append_new(found, rows)
    return found, rects[open_ended]


@compiled
def _regions(groups: Any, cell: int, pad: int, w: int, h: int) -> Any:
    """:func:`~virtual_borders.detection.regions.seed_regions` of the cell groups' boxes."""
    rects = np.empty((len(groups), 4), np.int64)
    for k in range(len(groups)):
        left, top, right, bottom = groups[k, 0], groups[k, 1], groups[k, 2], groups[k, 3]
        rects[k, 0] = max(0, left * cell - pad)
        rects[k, 1] = max(0, top * cell - pad)
        rects[k, 2] = min(w, (right + 1) * cell + pad)
        rects[k, 3] = min(h, (bottom + 1) * cell + pad)
    return rects


@compiled
def _area(rects: Any, margin: int, w: int, h: int) -> int:
    """:func:`~virtual_borders.detection.regions.area_px`."""
    total = 0
    for k in range(len(rects)):
        x0, y0, x1, y1 = rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3]
        total += (min(w, x1 + margin) - max(0, x0 - margin)) * (
            min(h, y1 + margin) - max(0, y0 - margin)
        )
    return total


@compiled
def _append_new(found: Any, rows: Any) -> Any:
    """``found`` followed by the rows of ``rows`` not already in it (a blob that two regions
    saw gives the same row, bit for bit, from both)."""
    keep = np.ones(len(rows), np.bool_)
    for i in range(len(rows)):
        for j in range(len(found)):
            same = True
            for c in range(found.shape[1]):
                if found[j, c] != rows[i, c]:
                    same = False
                    break
            if same:
                keep[i] = False
                break
    return np.concatenate((found, rows[keep]))


@compiled
def frame_detections(
    flat: Any,
    depth: Any,
    mode: int,
    ints: Any,
    floats: Any,
    tables: Any,
    divisors: Any,
    out: Any,
) -> tuple[int, int]:
    """The default detector's whole answer for a frame at its own size (``flat``: its (H, 3 W)
    interleaved BGR bytes), written into ``out`` ((K, 7) float64, :data:`DETECTION_FIELDS`):
    :func:`frame_spots`' rows, through the depth filters (:func:`.depth_rows` when ``mode`` is
    :data:`DEPTH_MM` or :data:`DEPTH_M`: a row without depth keeps its pixel verdict, one with
    depth is kept or dropped by the metric filters and gets its diameter and depth), each
    detection once and ranked as ``stages.rank`` ranks them (brightest first; ties go to the
    larger blob, then the upper-left one; stable); then, after them, the regions whose blob
    may continue beyond them (x0, y0, x1, y1 in the first four columns). Returns (the number
    of detections, the number of such regions); (-1, the rows it needs) when ``out`` is too
    short (nothing of it is then meaningful).

    ``ints`` are :data:`FRAME_INTS`, ``floats`` :data:`FRAME_FLOATS` followed by
    :data:`.DEPTH_PARAMS` (read only with depth), ``tables`` and ``divisors`` those of
    :func:`frame_spots`; ``depth`` is the registered depth image (any array when ``mode`` is
    :data:`NO_DEPTH`). One call that returns two integers: numba's dispatch types a plain
    array in well under a microsecond, where each array it returns costs a few (the caller
    owns ``out``)."""
    w = flat.shape[1] // 3
    rows, open_ended = frame_spots(
        flat, w, ints, floats[: len(FRAME_FLOATS)], tables, divisors, 0, 0
    )
    n = len(rows)
    keep = np.ones(n, np.bool_)
    diameter = np.full(n, np.nan)
    depth_m = np.full(n, np.nan)
    if mode != NO_DEPTH and n > 0:
        start = len(FRAME_FLOATS)
        measured = depth_rows(
            depth,
            mode == DEPTH_MM,
            np.ascontiguousarray(rows[:, 0]),
            np.ascontiguousarray(rows[:, 1]),
            np.ascontiguousarray(rows[:, 5]),
            floats[start : start + len(DEPTH_PARAMS)],
        )
        for k in range(n):
            if not math.isnan(measured[k, 0]):
                keep[k] = measured[k, 1] != 0.0
                diameter[k], depth_m[k] = measured[k, 2], measured[k, 0]
    order = _ranked(rows, keep, diameter, depth_m)
    if len(order) + len(open_ended) > len(out):
        return -1, len(order) + len(open_ended)
    for j in range(len(order)):
        k = order[j]
        out[j, 0:5] = rows[k, 0:5]
        out[j, 5], out[j, 6] = diameter[k], depth_m[k]
    for j in range(len(open_ended)):
        out[len(order) + j, 0:4] = open_ended[j]
    return len(order), len(open_ended)


@compiled
def _same(a: float, b: float) -> bool:
    """Two optional fields equal as Python compares them (NaN stands for None)."""
    return a == b or (math.isnan(a) and math.isnan(b))


@compiled
def _ranked(rows: Any, keep: Any, diameter: Any, depth_m: Any) -> Any:
    """The indices of the kept rows, each detection once (the first of equal ones, as
    ``dict.fromkeys`` keeps it), in the order of ``stages.rank``: by (-value, -area, v, u),
    stable (an insertion sort: a frame has few detections)."""
    order = np.empty(len(rows), np.int64)
    n = 0
    for k in range(len(rows)):
        if not keep[k]:
            continue
        seen = False
        for j in range(n):
            i = order[j]
            if (
                rows[i, 0] == rows[k, 0]
                and rows[i, 1] == rows[k, 1]
                and rows[i, 2] == rows[k, 2]
                and rows[i, 3] == rows[k, 3]
                and rows[i, 4] == rows[k, 4]
                and _same(diameter[i], diameter[k])
                and _same(depth_m[i], depth_m[k])
            ):
                seen = True
                break
        if not seen:
            order[n] = k
            n += 1
    for a in range(1, n):  # insertion sort: stable
        k = order[a]
        b = a
        while b > 0 and _before(rows, k, order[b - 1]):
            order[b] = order[b - 1]
            b -= 1
        order[b] = k
    return order[:n]


@compiled
def _before(rows: Any, i: int, j: int) -> bool:
    """Whether row ``i`` ranks strictly before row ``j``: the key (-value, -area, v, u)
    compared as Python compares tuples."""
    if rows[i, 2] != rows[j, 2]:
        return bool(-rows[i, 2] < -rows[j, 2])
    if rows[i, 3] != rows[j, 3]:
        return bool(-rows[i, 3] < -rows[j, 3])
    if rows[i, 1] != rows[j, 1]:
        return bool(rows[i, 1] < rows[j, 1])
    return bool(rows[i, 0] < rows[j, 0])
