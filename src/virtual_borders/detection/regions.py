"""Where a spot can be: the fast detector's cells and regions of interest.

A blob survives only with V >= ``min_value`` at its centre pixel, and V is the largest of
B, G, R, so a 16 x 16 cell whose largest byte is below ``min_value`` cannot hold a blob centre.
One compiled pass over the frame (the only one on an ordinary frame) computes V and marks the
"hot" cells; groups of hot cells at most one cell apart, padded,
become the rectangles the stages run on.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from virtual_borders.detection import kernels

__all__ = ["CELL_PX", "PAD_PX", "Rect", "area_px", "grown", "seed_regions", "value_and_hot_cells"]

Rect = tuple[int, int, int, int]  # x0, y0, x1, y1 (exclusive), pixels

CELL_PX = 16  # side of the cells
PAD_PX = 8  # a region reaches this far beyond its hot cells before it has to grow


def value_and_hot_cells(
    image: npt.NDArray[np.uint8], min_value: int
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.bool_]]:
    """V = max(B, G, R) of a (H, W, 3) uint8 BGR image (OpenCV's HSV V), and its
    (ceil(H/16), ceil(W/16)) cells holding a pixel with V >= ``min_value``: one pass."""
    h, w = image.shape[:2]
    flat = np.ascontiguousarray(image).reshape(h, w * 3)
    value = np.empty((h, w), np.uint8)
    cells = kernels.value_and_cells(flat, w, CELL_PX, value)
    return value, np.asarray(cells >= min_value, dtype=np.bool_)


def seed_regions(cells: npt.NDArray[np.bool_], h: int, w: int) -> list[Rect]:
    """Padded rectangles (pixels, clipped to h x w) around groups of hot cells; cells at most
    one cell apart share a group (fewer regions, and no blob seen by two).

    A group's dilated box is its hot cells' box grown by one cell; the region is the hot
    cells' box padded by PAD_PX.
    """
    return [
        (
            max(0, left * CELL_PX - PAD_PX),
            max(0, top * CELL_PX - PAD_PX),
            min(w, (right + 1) * CELL_PX + PAD_PX),
            min(h, (bottom + 1) * CELL_PX + PAD_PX),
        )
        for left, top, right, bottom in kernels.cell_groups(cells).tolist()
    ]


def area_px(rects: list[Rect], margin: int, w: int, h: int) -> int:
    """Pixels covered by ``rects`` each grown by ``margin`` (clipped; overlaps count twice)."""
    return sum(
        (min(w, x1 + margin) - max(0, x0 - margin)) * (min(h, y1 + margin) - max(0, y0 - margin))
        for x0, y0, x1, y1 in rects
    )


def grown(rect: Rect, w: int, h: int) -> Rect:
    """``rect`` grown on every side by a quarter of its half-perimeter plus 32 px (clipped),
    for a region whose blob continues beyond it."""
    x0, y0, x1, y1 = rect
    grow = 4 * PAD_PX + (x1 - x0 + y1 - y0) // 4
    return max(0, x0 - grow), max(0, y0 - grow), min(w, x1 + grow), min(h, y1 + grow)
