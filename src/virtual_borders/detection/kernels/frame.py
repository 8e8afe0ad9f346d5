"""The default path's whole frame in one compiled call: seed cells, their regions, each
region's stages and blobs.

Each step is the kernel it was when Python called them one by one (:func:`.seed_cells`,
:func:`.cell_groups`, :func:`.region_spots`), with the same arguments; only the Python glue
between them (the regions of :func:`~virtual_borders.detection.regions.seed_regions`, the
whole-frame rule, the loop over the regions) moved in here, so a frame costs one dispatch
from Python instead of one per region, plus one per tuple of arrays it unpacks. A region
whose blob may continue beyond its edge is handed back (its own rectangle, not grown): the
detector grows it (:func:`~virtual_borders.detection.regions.grown`) and runs it alone.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from virtual_borders.detection.kernels.blobs import cell_groups, region_spots
from virtual_borders.detection.kernels.jit import compiled
from virtual_borders.detection.kernels.pixels import seed_cells

__all__ = ["FRAME_FLOATS", "FRAME_INTS", "frame_spots"]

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
    if _area(rects, ints[5] // 2, w, h) > floats[4] * h * w:
        rects = np.array([[0, 0, w, h]], np.int64)  # the box mean once over the frame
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
