"""Low-level rasterisation on cell arrays: 8-connected chains and rays, 4-connected fill.

Coordinates here are grid coordinates (col, row) as given by
:meth:`~virtual_borders.maps.grid.OccupancyGrid.world_to_grid`: cell (c, r) spans
[c, c+1) x [r, r+1), so its centre is (c + 0.5, r + 0.5). Chains are drawn 8-connected at
sub-cell precision by a vectorised DDA (:func:`segment_cells`): every drawn cell's centre is
within half a cell of the true segment. (OpenCV's sub-pixel ``cv2.LINE_8`` was tried first;
it strays up to a full cell near vertices that fall on cell edges.) Rays use
``skimage.draw.line`` and the fill ``cv2.floodFill``. An 8-connected line is a barrier to a
4-connected fill: that is why the fill uses connectivity 4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
import skimage.draw

__all__ = [
    "Window",
    "chain_cells",
    "draw_chain",
    "flood_fill_4",
    "flood_fill_4_inplace",
    "ray_cells",
    "segment_cells",
    "touches_inner_edge",
]

#: A cell value at or above this blocks rays and the fill (OccupancyGrid's obstacle threshold).
_BLOCKING = 65

BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.intp]


@dataclass(frozen=True)
class Window:
    """A rectangle of cells: rows ``row0 <= r < row1`` and columns ``col0 <= c < col1``."""

    row0: int
    row1: int
    col0: int
    col1: int

    @classmethod
    def full(cls, height: int, width: int) -> Window:
        """The whole map of ``height`` x ``width`` cells."""
        return cls(0, height, 0, width)

    @property
    def slices(self) -> tuple[slice[int, int, None], slice[int, int, None]]:
        """(row slice, column slice) to index a full-map array."""
        return slice(self.row0, self.row1), slice(self.col0, self.col1)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns)."""
        return self.row1 - self.row0, self.col1 - self.col0

    def contains(self, col: int, row: int) -> bool:
        """True when map cell (col, row) lies in the window."""
        return self.row0 <= row < self.row1 and self.col0 <= col < self.col1

    def is_full(self, height: int, width: int) -> bool:
        """True when the window covers a ``height`` x ``width`` map."""
        return self == Window.full(height, width)


def segment_cells(a: npt.ArrayLike, b: npt.ArrayLike) -> tuple[IntArray, IntArray]:
    """(cols, rows) of the cells of segment ``a``-``b`` (grid coordinates), 8-connected.

    A digital differential analyser: one cell per column (or row, along the longer axis),
    the one the segment crosses at that column's centre, clamped to the segment, so both end
    cells are the cells holding ``a`` and ``b`` and no cell centre lies more than half a cell
    (along the shorter axis) from the segment.
    """
    pa = np.asarray(a, dtype=np.float64)
    pb = np.asarray(b, dtype=np.float64)
    d = pb - pa
    major = 0 if abs(d[0]) >= abs(d[1]) else 1
    minor = 1 - major
    if d[major] == 0:
        cell = np.floor(pa).astype(np.intp)
        return cell[:1], cell[1:]
    k0, k1 = math.floor(pa[major]), math.floor(pb[major])
    ks = np.arange(min(k0, k1), max(k0, k1) + 1, dtype=np.intp)
    t = np.clip((ks + 0.5 - pa[major]) / d[major], 0.0, 1.0)
    ms = np.floor(pa[minor] + t * d[minor]).astype(np.intp)
    return (ks, ms) if major == 0 else (ms, ks)


def chain_cells(colrow: npt.ArrayLike, *, closed: bool) -> tuple[IntArray, IntArray]:
    """(cols, rows) of the cells of a chain (N, 2) of grid coordinates drawn 8-connected (see
    :func:`segment_cells`); ``closed`` adds the closing segment. Cells may repeat."""
    pts = np.asarray(colrow, dtype=np.float64).reshape(-1, 2)
    if closed:
        pts = np.vstack([pts, pts[:1]])
    parts = [segment_cells(pts[i], pts[i + 1]) for i in range(len(pts) - 1)]
    if not parts:
        parts = [segment_cells(pts[0], pts[0])]
    return np.concatenate([c for c, _ in parts]), np.concatenate([r for _, r in parts])


def draw_chain(
    shape: tuple[int, int],
    colrow: npt.ArrayLike,
    *,
    closed: bool,
    col0: int = 0,
    row0: int = 0,
) -> BoolArray:
    """:func:`chain_cells` as a mask of ``shape`` whose cell (0, 0) is map cell (``col0``,
    ``row0``); cells outside are clipped."""
    all_cols, all_rows = chain_cells(colrow, closed=closed)
    cols = all_cols - col0
    rows = all_rows - row0
    inside = (cols >= 0) & (cols < shape[1]) & (rows >= 0) & (rows < shape[0])
    img = np.zeros(shape, dtype=np.bool_)
    img[rows[inside], cols[inside]] = True
    return img


def _edge_distance(start: float, step: float, size: int) -> float:
    """Distance along one axis until the coordinate leaves [0, size)."""
    if step > 0:
        return (size - 1e-6 - start) / step
    if step < 0:
        return -start / step
    return math.inf


def ray_cells(
    cells: npt.NDArray[np.int8],
    start_colrow: tuple[float, float],
    direction_colrow: tuple[float, float],
    max_length_cells: float = math.inf,
) -> tuple[IntArray, IntArray]:
    """(rows, cols) of the cells of a ray drawn 8-connected from the cell holding
    ``start_colrow`` along ``direction_colrow`` (grid coordinates), up to the map edge or
    ``max_length_cells``, stopping before the first cell of ``cells`` that blocks
    (value >= 65). A diagonal step that squeezes between two blocking cells also stops the ray,
    so it never slips through a diagonal wall. The start cell is included unless it blocks.
    """
    height, width = cells.shape
    dc, dr = direction_colrow
    norm = math.hypot(dc, dr)
    sc, sr = start_colrow
    c0 = min(max(math.floor(sc), 0), width - 1)
    r0 = min(max(math.floor(sr), 0), height - 1)
    if norm == 0:
        rr, cc = np.array([r0]), np.array([c0])
    else:
        dc, dr = dc / norm, dr / norm
        t = min(_edge_distance(sc, dc, width), _edge_distance(sr, dr, height), max_length_cells)
        t = max(t, 0.0)
        c1 = min(max(math.floor(sc + t * dc), 0), width - 1)
        r1 = min(max(math.floor(sr + t * dr), 0), height - 1)
        rr, cc = skimage.draw.line(r0, c0, r1, c1)  # type: ignore[no-untyped-call]
    blocked = cells[rr, cc] >= _BLOCKING
    if len(rr) > 1:
        diagonal = (rr[1:] != rr[:-1]) & (cc[1:] != cc[:-1])
        squeeze = (cells[rr[:-1], cc[1:]] >= _BLOCKING) & (cells[rr[1:], cc[:-1]] >= _BLOCKING)
        blocked[1:] |= diagonal & squeeze
    stop = int(np.argmax(blocked)) if bool(blocked.any()) else len(rr)
    return rr[:stop].astype(np.intp), cc[:stop].astype(np.intp)


def flood_fill_4(barrier: BoolArray, seed_col: int, seed_row: int) -> BoolArray:
    """Cells 4-connected to (``seed_col``, ``seed_row``) through cells that are not
    ``barrier`` (the seed must not be a barrier cell)."""
    img = np.ascontiguousarray(barrier, dtype=np.uint8).copy()
    return flood_fill_4_inplace(img, seed_col, seed_row)


def flood_fill_4_inplace(barrier: npt.NDArray[np.uint8], seed_col: int, seed_row: int) -> BoolArray:
    """:func:`flood_fill_4` on a contiguous uint8 array (1 barrier, 0 passable), which it
    overwrites (filled cells become 2): ``cv2.floodFill`` with connectivity 4."""
    cv2.floodFill(barrier, None, (int(seed_col), int(seed_row)), 2, 0, 0, 4)
    filled: BoolArray = barrier == 2
    return filled


def touches_inner_edge(mask: BoolArray, window: Window, height: int, width: int) -> bool:
    """True when ``mask`` (the window's cells) has a cell on a window edge that is not also
    the edge of the ``height`` x ``width`` map: a fill there may continue outside."""
    if window.row0 > 0 and mask[0, :].any():
        return True
    if window.row1 < height and mask[-1, :].any():
        return True
    if window.col0 > 0 and mask[:, 0].any():
        return True
    return bool(window.col1 < width and mask[:, -1].any())
