"""Drawing one border into an occupancy grid and filling its keep-off side from L*.

Following the paper's "Map Creation": the chain is drawn 8-connected; a separating curve's
first and last segments are extended as rays until they meet an occupied cell of the current
map (value >= 65, which includes earlier borders) or the map's edge (a ray squeezing diagonally
between two occupied cells stops too); a ray's direction is that of the straight line fitted to
the chain's last ``end_fit_length_m`` (0.3 m), so one jittery pose cannot turn it; the keep-off
area is filled 4-connected from the cell of L* through free and unknown cells. The border's
cells and the keep-off area become occupied (100); every other cell keeps its value.

Work is bounded by the border where possible: a closed polygon is drawn and filled in its
bounding box plus one cell; only when the fill reaches that box's edge (L* outside the
polygon) is the whole map filled. A separating curve always fills the whole map. The full-size
results (posterior map, masks, free share) are computed on first access and cached.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt

from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig
from virtual_borders.borders.raster import (
    Window,
    chain_cells,
    flood_fill_4_inplace,
    ray_cells,
    touches_inner_edge,
)
from virtual_borders.errors import BorderError
from virtual_borders.maps.grid import OCCUPIED, OCCUPIED_THRESHOLD, OccupancyGrid

__all__ = ["BorderResult", "apply_border", "end_direction"]

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class BorderResult:
    """What one border did to the map it was applied to.

    Attributes:
        border: the border applied.
        grid: the map it was applied to (the prior, or the posterior of the borders before).
        window: the cells that were worked on; outside it nothing changed.
        line_window: the border's line cells (chain and rays) in ``window`` that were not
            obstacles before.
        keep_off_window: line + fill cells in ``window`` that were not obstacles before.
        extended_points: (M, 2) map-frame metres of the chain as drawn: for a separating curve
            the centres of the rays' last cells are added at both ends (where a ray exists).
        keep_off_area_m2: area of the keep-off cells (line + fill), square metres.
    """

    border: Border
    grid: OccupancyGrid
    window: Window
    line_window: BoolArray
    keep_off_window: BoolArray
    extended_points: npt.NDArray[np.float64]
    keep_off_area_m2: float

    def _full(self, part: BoolArray) -> BoolArray:
        mask = np.zeros(self.grid.cells.shape, dtype=np.bool_)
        mask[self.window.slices] = part
        mask.flags.writeable = False
        return mask

    @cached_property
    def line_mask(self) -> BoolArray:
        """Full-map mask of the border's line cells that were not obstacles before."""
        return self._full(self.line_window)

    @cached_property
    def keep_off_mask(self) -> BoolArray:
        """Full-map mask of the cells this border made occupied (line + fill)."""
        return self._full(self.keep_off_window)

    @cached_property
    def posterior(self) -> OccupancyGrid:
        """The map after this border: keep-off cells 100, all other cells as before."""
        cells = self.grid.cells.copy()
        cells[self.window.slices][self.keep_off_window] = OCCUPIED
        cells.flags.writeable = False
        return OccupancyGrid(cells, self.grid.resolution, self.grid.origin)

    @property
    def keep_off_cells(self) -> int:
        """Number of cells this border made occupied."""
        return int(np.count_nonzero(self.keep_off_window))

    @cached_property
    def free_share(self) -> float:
        """Share (0..1) of the map's free cells that became keep-off (unknown cells that were
        filled do not count); 0 for a map without free cells."""
        free_total = self.grid.counts().free
        if free_total == 0:
            return 0.0
        before = self.grid.cells[self.window.slices][self.keep_off_window]
        taken = int(np.count_nonzero((before >= 0) & (before < OCCUPIED_THRESHOLD)))
        return taken / free_total


def _chain_colrow(grid: OccupancyGrid, border: Border) -> npt.NDArray[np.float64]:
    colrow = grid.world_to_grid(border.points)
    inside = (
        (colrow[:, 0] >= 0)
        & (colrow[:, 0] < grid.width)
        & (colrow[:, 1] >= 0)
        & (colrow[:, 1] < grid.height)
    )
    if not bool(inside.all()):
        x, y = border.points[int(np.argmin(inside))]
        raise BorderError(f"border {border.id}: point ({x:.3f}, {y:.3f}) m lies outside the map")
    return colrow


def _occupied_reason(grid: OccupancyGrid, prior: OccupancyGrid | None, col: int, row: int) -> str:
    """Where an L* on the occupied cell (col, row) of ``grid`` lies, as far as ``prior`` (the
    map before any border) tells: on an obstacle of the map, or on an earlier border."""
    value = int(grid.cells[row, col])
    if prior is None or prior.cells.shape != grid.cells.shape:
        return (
            f"lies on an occupied cell (cell {col}, {row}, value {value}: an obstacle of the "
            "map, or the line or keep-off area of an earlier border)"
        )
    before = int(prior.cells[row, col])
    if before >= OCCUPIED_THRESHOLD:
        return (
            f"lies on an obstacle of the map (cell {col}, {row}, value {before}: a wall or "
            "furniture)"
        )
    return (
        f"lies on an earlier border (cell {col}, {row} is free in the map but taken by an "
        "earlier border's line or keep-off area)"
    )


def _keep_off_cell(
    grid: OccupancyGrid, border: Border, prior: OccupancyGrid | None = None
) -> tuple[int, int]:
    x, y = border.keep_off
    cell = grid.cell_at(x, y)
    if cell is None:
        w, h = grid.size_m
        raise BorderError(
            f"border {border.id}: L* ({x:.3f}, {y:.3f}) m lies outside the map "
            f"({w:.2f} x {h:.2f} m)"
        )
    col, row = cell
    if int(grid.cells[row, col]) >= OCCUPIED_THRESHOLD:
        raise BorderError(
            f"border {border.id}: L* ({x:.3f}, {y:.3f}) m "
            f"{_occupied_reason(grid, prior, col, row)}; point at a free cell on the side "
            "to keep off"
        )
    return cell


def end_direction(chain: npt.NDArray[np.float64], fit_length: float) -> npt.NDArray[np.float64]:
    """Unit direction in which the chain (N, 2) leaves its first point: the principal axis of
    the chain's first ``fit_length`` (same units as the chain; the point at exactly that arc
    length is interpolated), oriented away from the rest of the chain. Reverse the chain for
    the last point's direction."""
    steps = np.hypot(*np.diff(chain, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    reach = min(max(fit_length, 1e-12), float(arc[-1]))
    inner = int(np.searchsorted(arc, reach, side="left"))
    cut = np.interp(reach, arc, chain[:, 0]), np.interp(reach, arc, chain[:, 1])
    pts = np.vstack([chain[:inner], np.array([cut])])
    centred = pts - pts.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    outward = chain[0] - np.array(cut)
    if float(axis @ outward) < 0:
        axis = -axis
    return np.asarray(axis, dtype=np.float64)


def _rays(
    grid: OccupancyGrid, colrow: npt.NDArray[np.float64], config: BorderConfig
) -> list[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]]:
    """The cells of the rays from the chain's first and last segments, (rows, cols) each."""
    max_cells = config.max_extension_m / grid.resolution
    fit_cells = config.end_fit_length_m / grid.resolution
    out = []
    for chain in (colrow, colrow[::-1]):
        d = end_direction(chain, fit_cells)
        start = (float(chain[0, 0]), float(chain[0, 1]))
        out.append(ray_cells(grid.cells, start, (float(d[0]), float(d[1])), max_cells))
    return out


def _polygon_window(grid: OccupancyGrid, colrow: npt.NDArray[np.float64]) -> Window:
    lo = np.floor(colrow.min(axis=0)).astype(int) - 1
    hi = np.floor(colrow.max(axis=0)).astype(int) + 2
    return Window(
        max(int(lo[1]), 0),
        min(int(hi[1]), grid.height),
        max(int(lo[0]), 0),
        min(int(hi[0]), grid.width),
    )


def _line_cells(
    colrow: npt.NDArray[np.float64],
    closed: bool,
    rays: list[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]],
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """(rows, cols) of every cell of the border's line: the chain and its rays."""
    cols, rows = chain_cells(colrow, closed=closed)
    all_rows = np.concatenate([rows, *(rr for rr, _ in rays)])
    all_cols = np.concatenate([cols, *(cc for _, cc in rays)])
    return all_rows, all_cols


def _fill(
    grid: OccupancyGrid,
    window: Window,
    line_rows: npt.NDArray[np.intp],
    line_cols: npt.NDArray[np.intp],
    seed: tuple[int, int],
) -> BoolArray:
    """Cells of ``window`` 4-connected to ``seed`` (col, row) around obstacles and the line."""
    barrier = (grid.cells[window.slices] >= OCCUPIED_THRESHOLD).view(np.uint8)
    barrier[line_rows - window.row0, line_cols - window.col0] = 1
    return flood_fill_4_inplace(barrier, seed[0] - window.col0, seed[1] - window.row0)


def apply_border(
    grid: OccupancyGrid,
    border: Border,
    config: BorderConfig = DEFAULT_CONFIG,
    *,
    prior: OccupancyGrid | None = None,
) -> BorderResult:
    """Draw ``border`` into ``grid`` and fill its keep-off side from L* (see module doc).

    Raises :class:`BorderError` when a chain point or L* lies outside the map, when L* lies on
    an occupied cell (value >= 65, walls and earlier borders alike: given the ``prior`` the
    borders were taught on, the error says which of the two it is), or on the border's own
    line. ``config.max_extension_m`` limits the rays of a separating curve.
    """
    colrow = _chain_colrow(grid, border)
    seed_col, seed_row = _keep_off_cell(grid, border, prior)
    closed = border.kind.closed
    rays = _rays(grid, colrow, config) if border.kind.extends_to_obstacles else []
    rows, cols = _line_cells(colrow, closed, rays)
    if bool(np.any((rows == seed_row) & (cols == seed_col))):
        x, y = border.keep_off
        raise BorderError(
            f"border {border.id}: L* ({x:.3f}, {y:.3f}) m lies on the border itself; "
            "point at one side of it"
        )
    full = Window.full(grid.height, grid.width)
    window = _polygon_window(grid, colrow) if closed else full
    if not window.contains(seed_col, seed_row):
        window = full
    fill = _fill(grid, window, rows, cols, (seed_col, seed_row))
    if window != full and touches_inner_edge(fill, window, grid.height, grid.width):
        window = full
        fill = _fill(grid, window, rows, cols, (seed_col, seed_row))
    free_line = grid.cells[rows, cols] < OCCUPIED_THRESHOLD
    local_rows = rows[free_line] - window.row0
    local_cols = cols[free_line] - window.col0
    line = np.zeros(window.shape, dtype=np.bool_)
    line[local_rows, local_cols] = True
    fill[local_rows, local_cols] = True
    area = float(np.count_nonzero(fill)) * grid.resolution**2
    return BorderResult(border, grid, window, line, fill, _extended(grid, border, rays), area)


def _extended(
    grid: OccupancyGrid,
    border: Border,
    rays: list[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]],
) -> npt.NDArray[np.float64]:
    """The chain with the centres of its rays' last cells added at both ends."""
    if not rays:
        return border.points
    parts = []
    for index, (rr, cc) in enumerate(rays):
        end = grid.cell_to_world(np.array([[cc[-1], rr[-1]]])) if len(rr) else np.empty((0, 2))
        parts.append(end)
        if index == 0:
            parts.append(border.points)
    out = np.vstack(parts)
    out.flags.writeable = False
    return out
