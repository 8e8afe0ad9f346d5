"""A Nav2-style global costmap: a static layer plus an inflation layer, from an OccupancyGrid.

Costs use Nav2's ``nav2_costmap_2d`` scale (``cost_values.hpp``): 0 free, 1..252 inflated
(decaying away from obstacles), 253 ``INSCRIBED_INFLATED_OBSTACLE`` (the robot's centre there
means a collision), 254 ``LETHAL_OBSTACLE`` and 255 ``NO_INFORMATION``. The array has the
grid's shape and ROS row order (row 0 at the origin), so ``costs[row, col]`` is the cost of
``grid.cells[row, col]``.

The inflation rule is Nav2's ``InflationLayer::computeCost`` (ros-navigation/navigation2,
``nav2_costmap_2d/include/nav2_costmap_2d/inflation_layer.hpp``), for a distance ``d`` in
cells from the nearest obstacle cell (centre to centre) and the resolution ``res`` in metres::

    d == 0                      -> 254 (LETHAL_OBSTACLE)
    d * res <= inscribed_radius -> 253 (INSCRIBED_INFLATED_OBSTACLE)
    otherwise                   -> (unsigned char)((253 - 1) * exp(-cost_scaling_factor
                                                         * (d * res - inscribed_radius)))

applied only where ``d <= ceil(inflation_radius / res)`` (``Costmap2D::cellDistance`` and
``InflationLayer::enqueue``); cells farther away keep the static layer's cost. Note the cast
truncates and there is no ``+ 1``: the decay reaches 0 at about 0.55 m past the inscribed
radius with the default scaling factor. Nav2 finds ``d`` with a wavefront from every obstacle
cell; here it is an exact Euclidean distance transform (``cv2.distanceTransform`` with
``DIST_MASK_PRECISE``) looked up in a table of ``computeCost(sqrt(k))`` for every squared
integer distance ``k``, as Nav2 caches ``computeCost(hypot(dx, dy))``. No Python loop runs over
the cells.

The static layer follows Nav2's ``StaticLayer::interpretValue`` with ``trinary_costmap: true``:
cells at or above ``lethal_threshold`` are lethal, other known cells free; unknown cells (-1)
are handled as :attr:`CostmapConfig.unknown_is` says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.errors import ConfigError, MapError
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid

__all__ = [
    "FREE_SPACE",
    "INSCRIBED_INFLATED_OBSTACLE",
    "LETHAL_OBSTACLE",
    "MAX_NON_OBSTACLE",
    "NO_INFORMATION",
    "Costmap",
    "CostmapConfig",
    "UnknownPolicy",
    "build_costmap",
    "inflation_cost",
]

FREE_SPACE = 0
MAX_NON_OBSTACLE = 252
INSCRIBED_INFLATED_OBSTACLE = 253
LETHAL_OBSTACLE = 254
NO_INFORMATION = 255

#: How unknown (-1) cells enter the costmap.
#: ``"lethal"``: they are obstacles (254) and are inflated like walls: the safe choice for a
#: global plan on a map whose unknown cells lie outside the walls (Nav2 with
#: ``track_unknown_space: false`` and ``allow_unknown: false`` behaves much the same).
#: ``"free"``: they are free space (0), as with ``track_unknown_space: false``.
#: ``"no_information"``: they stay 255 (Nav2 ``track_unknown_space: true``), are not inflated
#: around (``inflate_around_unknown: false``) and take an inflated cost only when it is at
#: least 253 (``inflate_unknown: false``); the planner passes them only with
#: ``PlannerConfig.allow_unknown``.
UnknownPolicy = Literal["lethal", "free", "no_information"]


@dataclass(frozen=True)
class CostmapConfig:
    """Parameters of the static and inflation layers.

    Attributes:
        robot_radius_m: inscribed radius of the robot in metres (Nav2 ``robot_radius``; Nav2's
            example parameters use 0.22 m for a TurtleBot). Cells whose centre is within it of
            an obstacle cell's centre get 253.
        inflation_radius_m: metres from an obstacle within which costs are inflated (Nav2
            ``inflation_radius``, default 0.55 m).
        cost_scaling_factor: exponential decay rate of the inflated cost, in 1/metre (Nav2
            ``cost_scaling_factor``; 10.0 is the inflation layer's built-in default, Nav2's
            example parameter file uses 3.0 for a wider, softer margin).
        unknown_is: how unknown cells are treated, see :data:`UnknownPolicy`.
        lethal_threshold: occupancy value (0..100) at or above which a cell is an obstacle
            (Nav2 ``lethal_cost_threshold``; 65 matches map_server's ``occupied_thresh`` 0.65).
    """

    robot_radius_m: float = 0.2
    inflation_radius_m: float = 0.55
    cost_scaling_factor: float = 10.0
    unknown_is: UnknownPolicy = "lethal"
    lethal_threshold: int = 65

    def __post_init__(self) -> None:
        for name in ("robot_radius_m", "inflation_radius_m", "cost_scaling_factor"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.unknown_is not in get_args(UnknownPolicy):
            choices = ", ".join(get_args(UnknownPolicy))
            raise ConfigError(f"unknown_is must be one of {choices}, got {self.unknown_is!r}")
        if not (isinstance(self.lethal_threshold, int) and 1 <= self.lethal_threshold <= 100):
            raise ConfigError(
                f"lethal_threshold must be an integer in 1..100, got {self.lethal_threshold!r}"
            )


def inflation_cost(distance_cells: float, resolution_m: float, config: CostmapConfig) -> int:
    """Nav2's ``InflationLayer::computeCost`` for a distance in cells (see the module doc)."""
    if distance_cells == 0:
        return LETHAL_OBSTACLE
    distance_m = distance_cells * resolution_m
    if distance_m <= config.robot_radius_m:
        return INSCRIBED_INFLATED_OBSTACLE
    factor = math.exp(-config.cost_scaling_factor * (distance_m - config.robot_radius_m))
    return int((INSCRIBED_INFLATED_OBSTACLE - 1) * factor)


def _cell_inflation_radius(resolution_m: float, config: CostmapConfig) -> int:
    """Nav2's ``Costmap2D::cellDistance(inflation_radius)``: ``ceil(radius / resolution)``."""
    return max(0, math.ceil(config.inflation_radius_m / resolution_m))


def _cost_table(resolution_m: float, config: CostmapConfig) -> npt.NDArray[np.uint8]:
    """Inflated cost for every squared integer distance ``k`` in cells, 0 past the radius."""
    radius = max(
        _cell_inflation_radius(resolution_m, config),
        math.ceil(config.robot_radius_m / resolution_m),
    )
    size = (radius + 1) ** 2 + 1
    table = np.zeros(size, dtype=np.uint8)
    cell_radius = _cell_inflation_radius(resolution_m, config)
    for k in range(size):
        d = math.sqrt(k)
        if d <= cell_radius or d * resolution_m <= config.robot_radius_m:
            table[k] = inflation_cost(d, resolution_m, config)
    return table


@dataclass(frozen=True, eq=False)
class Costmap:
    """A 2-D costmap on the geometry of the grid it was built from.

    Attributes:
        costs: uint8 (height, width) in Nav2's 0..255 scale, ROS row order (row 0 at origin).
        resolution: cell edge length in metres.
        origin: pose of cell (0, 0)'s outer corner in the ``map`` frame (metres, radians).
        config: the parameters it was built with.
        keep_off: optional bool (height, width) mask of virtual keep-off cells (True = keep
            off), used to tell a goal in a keep-off area from one in an obstacle, and to keep
            a start that must leave a keep-off area from escaping through real obstacles.
    """

    costs: npt.NDArray[np.uint8]
    resolution: float
    origin: Pose2D = field(default_factory=Pose2D)
    config: CostmapConfig = field(default_factory=CostmapConfig)
    keep_off: npt.NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        costs = np.asarray(self.costs)
        if costs.ndim != 2 or costs.size == 0 or costs.dtype != np.uint8:
            raise MapError(
                f"costs must be a non-empty 2-D uint8 array, got {costs.dtype} {costs.shape}"
            )
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise MapError(f"resolution must be a positive number of metres, got {self.resolution}")
        object.__setattr__(self, "costs", _frozen(costs))
        if self.keep_off is not None:
            mask = np.asarray(self.keep_off)
            if mask.shape != costs.shape:
                raise MapError(f"keep_off mask has shape {mask.shape}, costmap has {costs.shape}")
            object.__setattr__(self, "keep_off", _frozen(mask.astype(np.bool_, copy=False)))

    @property
    def width(self) -> int:
        """Number of columns."""
        return int(self.costs.shape[1])

    @property
    def height(self) -> int:
        """Number of rows."""
        return int(self.costs.shape[0])

    def world_to_cell(self, xy: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Integer (col, row) of the cells holding map-frame points (N, 2) m (may be outside)."""
        local = self.origin.inverse_transform_points(xy) / self.resolution
        return np.floor(local).astype(np.int64)

    def cell_to_world(self, colrow: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Map-frame centres (N, 2) metres of integer cells (col, row)."""
        pts = (np.asarray(colrow, dtype=np.float64).reshape(-1, 2) + 0.5) * self.resolution
        return self.origin.transform_points(pts)

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """(col, row) of the cell holding map-frame point (x, y) metres, or None outside."""
        ((col, row),) = self.world_to_cell([[x, y]])
        if 0 <= col < self.width and 0 <= row < self.height:
            return int(col), int(row)
        return None

    def cost_at(self, x: float, y: float) -> int:
        """Cost of the cell holding map-frame point (x, y) metres; MapError outside the map."""
        cell = self.cell_at(x, y)
        if cell is None:
            raise MapError(f"point ({x:.3f}, {y:.3f}) m lies outside the costmap")
        return int(self.costs[cell[1], cell[0]])

    def lethal_mask(self) -> npt.NDArray[np.bool_]:
        """Cells of cost 254 (obstacles, keep-off areas)."""
        mask: npt.NDArray[np.bool_] = self.costs == LETHAL_OBSTACLE
        return mask

    def blocked_mask(self, allow_unknown: bool = False) -> npt.NDArray[np.bool_]:
        """Cells the robot's centre must not enter: 253, 254, and 255 unless allowed."""
        mask: npt.NDArray[np.bool_] = self.costs >= INSCRIBED_INFLATED_OBSTACLE
        if allow_unknown:
            mask &= self.costs != NO_INFORMATION
        return mask

    def in_keep_off(self, col: int, row: int) -> bool:
        """True when a keep-off mask is known and marks cell (col, row)."""
        return self.keep_off is not None and bool(self.keep_off[row, col])

    def to_occupancy_values(self) -> npt.NDArray[np.int8]:
        """Costs as ``nav_msgs/OccupancyGrid`` values, as Nav2's costmap publisher does:
        0 -> 0, 253 -> 99, 254 -> 100, 255 -> -1, 1..252 -> 1 + 97 * (c - 1) / 251."""
        table = np.empty(256, dtype=np.int8)
        table[0] = 0
        table[1:253] = 1 + (97 * (np.arange(1, 253) - 1)) // 251
        table[253], table[254], table[255] = 99, 100, -1
        return table[self.costs]


def _frozen(arr: npt.NDArray[np.generic[object]]) -> npt.NDArray[np.generic[object]]:
    """A read-only C-contiguous copy (or the array itself when it already is one)."""
    if arr.flags.writeable or not arr.flags.c_contiguous:
        arr = np.ascontiguousarray(arr).copy()
        arr.flags.writeable = False
    return arr


def _inflate(
    sources: npt.NDArray[np.bool_], resolution_m: float, config: CostmapConfig
) -> npt.NDArray[np.uint8]:
    """Inflation-layer costs around the ``sources`` cells (see the module doc)."""
    if not sources.any():
        return np.zeros(sources.shape, dtype=np.uint8)
    table = _cost_table(resolution_m, config)
    limit = math.sqrt(table.size - 1)
    dist = cv2.distanceTransform((~sources).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    np.minimum(dist, np.float32(limit), out=dist)
    np.multiply(dist, dist, out=dist)  # squared distance, an integer up to float rounding
    np.rint(dist, out=dist)
    if table.size > 256:
        costs: npt.NDArray[np.uint8] = table[dist.astype(np.int32)]
        return costs
    # the usual case (radius below 15 cells): an 8-bit table look-up
    lut = np.zeros(256, dtype=np.uint8)
    lut[: table.size] = table
    return np.asarray(cv2.LUT(dist.astype(np.uint8), lut), dtype=np.uint8)


def build_costmap(
    grid: OccupancyGrid,
    config: CostmapConfig = CostmapConfig(),
    keep_off: npt.NDArray[np.bool_] | None = None,
) -> Costmap:
    """The inflated costmap of ``grid`` (see the module doc for the rule).

    ``keep_off`` (optional, the grid's shape) marks the virtual keep-off cells of a posterior
    map (``BorderLayer.keep_off_mask()``); it does not change the costs, only what the planner
    can say and where a start may escape.
    """
    cells = grid.cells
    obstacle = cells >= config.lethal_threshold
    unknown = cells < 0
    sources = obstacle | unknown if config.unknown_is == "lethal" else obstacle
    costs = _inflate(sources, grid.resolution, config)
    if config.unknown_is == "no_information":
        keep = unknown & (costs < INSCRIBED_INFLATED_OBSTACLE)
        costs[keep] = NO_INFORMATION
    return Costmap(costs, grid.resolution, grid.origin, config, keep_off)
