"""The global planner: the cheapest 8-connected path on a :class:`Costmap`.

Each cell gets a weight per metre travelled, ``w = 1 + cost_weight * c / 252`` for a cost
``c`` in 0..252 (so a free cell costs 1 per metre and the most expensive passable one
``1 + cost_weight``); cells of cost 253 (inscribed), 254 (lethal: obstacles and keep-off
areas) and 255 (unknown, unless ``allow_unknown``) are impassable. The path minimises
``sum(step_length_m * (w_a + w_b) / 2)`` over its steps between cell centres, the cost of
:class:`skimage.graph.MCP_Geometric`, which does the search (see
:mod:`virtual_borders.navigation.search` for the coarse-to-fine variant used on big maps).

A start in an impassable cell (the robot drove into a keep-off area while teaching it, or is
too close to a wall) first leaves by the shortest way through its connected impassable region
to the nearest passable cell, then plans from there; the result says ``left_keep_off``. A
goal in an impassable cell is refused with a :class:`~virtual_borders.errors.PlanningError`;
an unreachable goal gives ``found=False`` and a reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from virtual_borders.errors import ConfigError, PlanningError
from virtual_borders.navigation.costmap import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    MAX_NON_OBSTACLE,
    NO_INFORMATION,
    Costmap,
)

if TYPE_CHECKING:  # the search (SciPy, scikit-image) is imported when a plan is made
    from virtual_borders.navigation import search

__all__ = ["PlanResult", "PlannerConfig", "plan_path"]


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of :func:`plan_path`.

    Attributes:
        cost_weight: dimensionless; how much a cell's cost adds to its length: a cell of cost
            252 costs ``1 + cost_weight`` times a free one per metre. 0 gives the shortest path
            that keeps out of the inscribed zone; larger values keep further from walls.
        allow_unknown: let the path cross unknown (255) cells, weighted like cost 252.
        coarse_factor: cells per side of a block of the coarse search; 1 searches the whole
            grid exactly; 0 chooses: 1 up to ``exact_max_cells`` cells, else the smallest
            factor giving at most ``coarse_max_cells`` blocks, but no more than the robot
            radius in cells plus one (so that inflated walls stay closed on the coarse grid).
        exact_max_cells: largest grid (cells) searched exactly when ``coarse_factor`` is 0.
        coarse_max_cells: target number of blocks of the coarse grid when ``coarse_factor``
            is 0.
        corridor_margin_m: metres on each side of the coarse path that the fine search may
            use (at least two blocks).
    """

    cost_weight: float = 3.0
    allow_unknown: bool = False
    coarse_factor: int = 0
    exact_max_cells: int = 300_000
    coarse_max_cells: int = 100_000
    corridor_margin_m: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.cost_weight) and self.cost_weight >= 0):
            raise ConfigError(f"cost_weight must be a finite number >= 0, got {self.cost_weight!r}")
        if not (isinstance(self.coarse_factor, int) and self.coarse_factor >= 0):
            raise ConfigError(f"coarse_factor must be an integer >= 0, got {self.coarse_factor!r}")
        if self.exact_max_cells < 1 or self.coarse_max_cells < 1:
            raise ConfigError("exact_max_cells and coarse_max_cells must be >= 1")
        if not (math.isfinite(self.corridor_margin_m) and self.corridor_margin_m >= 0):
            raise ConfigError(f"corridor_margin_m must be >= 0 m, got {self.corridor_margin_m!r}")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """The outcome of :func:`plan_path`.

    Attributes:
        found: True when a path reaches the goal.
        path_xy: (N, 2) map-frame metres, the centres of the path's cells from start to goal
            (empty when not found).
        length_m: path length in metres, centre to centre (``inf`` when not found).
        cost: the path's cost in weighted metres (see the module doc; cells that the start
            had to leave count at the top weight ``1 + cost_weight``); ``inf`` when not found.
        left_keep_off: True when the start lay in a lethal, inscribed or unknown cell and the
            path first leaves it.
        reason: what happened, in words (the search used, or why there is no path).
        path_cells: (N, 2) int (col, row) cells of the path.
    """

    found: bool
    path_xy: npt.NDArray[np.float64]
    length_m: float
    cost: float
    left_keep_off: bool
    reason: str
    path_cells: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), np.int64))


def _cell_of(costmap: Costmap, xy: npt.ArrayLike, name: str) -> tuple[int, int]:
    """(row, col) of a point given as (x, y) metres; PlanningError when bad or outside."""
    pt = np.asarray(xy, dtype=np.float64).reshape(-1)
    if pt.shape != (2,) or not np.all(np.isfinite(pt)):
        raise PlanningError(f"{name} must be two finite numbers (x, y) in metres, got {xy!r}")
    cell = costmap.cell_at(float(pt[0]), float(pt[1]))
    if cell is None:
        raise PlanningError(f"{name} ({pt[0]:.3f}, {pt[1]:.3f}) m lies outside the map")
    return cell[1], cell[0]


def _check_goal(costmap: Costmap, goal: tuple[int, int], allow_unknown: bool, xy: str) -> None:
    """Refuse a goal the robot's centre may not reach."""
    cost = int(costmap.costs[goal])
    if costmap.in_keep_off(goal[1], goal[0]):
        raise PlanningError(f"goal {xy} lies in a keep-off area")
    if cost == LETHAL_OBSTACLE:
        raise PlanningError(f"goal {xy} lies in an obstacle or keep-off area (cost 254)")
    if cost == INSCRIBED_INFLATED_OBSTACLE:
        raise PlanningError(f"goal {xy} lies within the robot radius of an obstacle (cost 253)")
    if cost == NO_INFORMATION and not allow_unknown:
        raise PlanningError(f"goal {xy} lies in unknown space (cost 255, allow_unknown is off)")


def _weight_table(config: PlannerConfig, blocked_value: float) -> npt.NDArray[np.float64]:
    """Weight per cell length for each cost 0..255; ``blocked_value`` for 253..255."""
    table = 1.0 + config.cost_weight * np.arange(256, dtype=np.float64) / MAX_NON_OBSTACLE
    table[INSCRIBED_INFLATED_OBSTACLE:] = blocked_value
    if config.allow_unknown:
        table[NO_INFORMATION] = 1.0 + config.cost_weight
    return table


def _coarse_factor(costmap: Costmap, config: PlannerConfig) -> int:
    """Block size of the coarse search for this map; 1 = exact search."""
    if config.coarse_factor > 0:
        return config.coarse_factor
    cells = costmap.costs.size
    if cells <= config.exact_max_cells:
        return 1
    wanted = math.ceil(math.sqrt(cells / config.coarse_max_cells))
    # A wall's blocked band (the wall plus the inscribed zone on both sides) is at least
    # 2 * r + 1 cells wide; it fills a whole row of blocks only while the factor is at most
    # r + 1, so larger blocks would let the coarse path slip through walls (and the corridor
    # search would then fall back to the slow exact search). One level only: coarsening the
    # coarse grid again would open its one-block-thick walls.
    inscribed_cells = math.floor(costmap.config.robot_radius_m / costmap.resolution)
    return max(2, min(wanted, inscribed_cells + 1))


def _not_found(reason: str, left: bool) -> PlanResult:
    return PlanResult(False, np.zeros((0, 2)), math.inf, math.inf, left, reason)


def _search(
    costmap: Costmap, start: search.Cell, goal: search.Cell, config: PlannerConfig
) -> tuple[search.Path | None, str]:
    """The main search from a passable start; the path (row, col) and the method's name."""
    from virtual_borders.navigation import search

    table = _weight_table(config, math.inf)
    factor = _coarse_factor(costmap, config)
    if factor == 1:
        return search.exact_search(table[costmap.costs], start, goal), "exact minimum-cost search"
    margin = max(2, math.ceil(config.corridor_margin_m / (costmap.resolution * factor)))
    path = search.coarse_to_fine_search(
        costmap.costs, table, start, goal, factor=factor, margin=margin
    )
    return path, f"coarse-to-fine search, blocks of {factor} x {factor}"


def plan_path(
    costmap: Costmap,
    start_xy: npt.ArrayLike,
    goal_xy: npt.ArrayLike,
    config: PlannerConfig = PlannerConfig(),
) -> PlanResult:
    """Cheapest path from ``start_xy`` to ``goal_xy`` (map-frame metres) on ``costmap``.

    Raises :class:`PlanningError` for a point that is not finite or lies outside the map and
    for a goal in a keep-off area, an obstacle, the inscribed zone or (unless allowed) unknown
    space. A goal that cannot be reached gives ``found=False`` with a reason.
    """
    from virtual_borders.navigation import search

    start = _cell_of(costmap, start_xy, "start")
    goal = _cell_of(costmap, goal_xy, "goal")
    _check_goal(costmap, goal, config.allow_unknown, _fmt(goal_xy))
    escape: search.Path = np.array([start], dtype=np.int64)
    left = not np.isfinite(_weight_table(config, math.inf)[costmap.costs[start]])
    if left:
        blocked = costmap.blocked_mask(config.allow_unknown)
        hard = None
        if costmap.keep_off is not None:
            hard = costmap.lethal_mask() & ~costmap.keep_off
        found_escape = search.escape_search(blocked, hard, start)
        if found_escape is None:
            return _not_found(
                "the start is enclosed: no passable cell can be reached from it", left
            )
        escape = found_escape
    main, method = _search(costmap, (int(escape[-1][0]), int(escape[-1][1])), goal, config)
    if main is None:
        return _not_found(
            "no path: the goal cannot be reached from the start (obstacles or keep-off areas "
            "separate them)",
            left,
        )
    cells_rc = np.concatenate([escape[:-1], main])
    point_w = _weight_table(config, 1.0 + config.cost_weight)[
        costmap.costs[cells_rc[:, 0], cells_rc[:, 1]]
    ]
    colrow = cells_rc[:, ::-1].copy()
    res = costmap.resolution
    reason = method + (" after leaving the start's keep-off or lethal area" if left else "")
    return PlanResult(
        True,
        costmap.cell_to_world(colrow),
        search.path_length(cells_rc) * res,
        search.path_cost(cells_rc, point_w) * res,
        left,
        reason,
        colrow,
    )


def _fmt(xy: npt.ArrayLike) -> str:
    pt = np.asarray(xy, dtype=np.float64).reshape(-1)
    return f"({pt[0]:.3f}, {pt[1]:.3f}) m"
