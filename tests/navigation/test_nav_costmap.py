"""The Nav2-style costmap: known inflation values, unknown policies, geometry, bad input."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from tests.navigation.nav_cases import depot
from virtual_borders.errors import ConfigError, MapError
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.navigation import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
    Costmap,
    CostmapConfig,
    build_costmap,
    inflation_cost,
)


def one_obstacle(size: int = 41, resolution: float = 0.05) -> OccupancyGrid:
    cells = np.zeros((size, size), dtype=np.int8)
    cells[size // 2, size // 2] = 100
    return OccupancyGrid(cells, resolution)


def test_costs_along_a_row_match_nav2_compute_cost() -> None:
    # (unsigned char)(252 * exp(-10 * (d * 0.05 - 0.2))) by hand, for d <= ceil(0.55 / 0.05)
    # = 11 cells (Nav2's cellDistance); d = 12 would give 4 but lies past the radius.
    costs = build_costmap(one_obstacle()).costs
    row = costs[20, 20:35].tolist()
    assert row == [254, 253, 253, 253, 253, 152, 92, 56, 34, 20, 12, 7, 0, 0, 0]
    # diagonal: d = sqrt(2) k
    assert (
        costs[21, 21] == 253
        and costs[24, 24] == 252 * math.exp(-10 * (4 * math.sqrt(2) * 0.05 - 0.2)) // 1
    )


def test_costmap_is_symmetric_around_one_obstacle() -> None:
    costs = build_costmap(one_obstacle()).costs
    assert np.array_equal(costs, costs[::-1, :])
    assert np.array_equal(costs, costs[:, ::-1])
    assert np.array_equal(costs, costs.T)


def test_inflation_cost_function_known_values() -> None:
    cfg = CostmapConfig()
    assert inflation_cost(0, 0.05, cfg) == LETHAL_OBSTACLE
    assert inflation_cost(4, 0.05, cfg) == INSCRIBED_INFLATED_OBSTACLE
    assert inflation_cost(5, 0.05, cfg) == 152
    assert inflation_cost(5, 0.05, CostmapConfig(cost_scaling_factor=3.0)) == int(
        252 * math.exp(-0.15)
    )


def brute_force(
    cells: npt.NDArray[np.int8], resolution: float, cfg: CostmapConfig
) -> npt.NDArray[np.uint8]:
    """Nav2's rule cell by cell: the nearest obstacle by Euclidean distance in cells."""
    obstacles = np.argwhere(cells >= cfg.lethal_threshold)
    out = np.zeros(cells.shape, dtype=np.uint8)
    radius = math.ceil(cfg.inflation_radius_m / resolution)
    for r in range(cells.shape[0]):
        for c in range(cells.shape[1]):
            if len(obstacles) == 0:
                continue
            d = float(np.sqrt(((obstacles - (r, c)) ** 2).sum(axis=1).min()))
            if d <= radius or d * resolution <= cfg.robot_radius_m:
                out[r, c] = inflation_cost(d, resolution, cfg)
    return out


@settings(max_examples=25)
@given(
    cells=arrays(np.int8, (12, 15), elements=st.sampled_from([0, 0, 0, 0, 0, 0, 0, 100])),
    resolution=st.sampled_from([0.05, 0.1]),
    scaling=st.floats(0.5, 20.0),
)
def test_distance_transform_matches_brute_force(
    cells: npt.NDArray[np.int8], resolution: float, scaling: float
) -> None:
    cfg = CostmapConfig(robot_radius_m=0.15, inflation_radius_m=0.5, cost_scaling_factor=scaling)
    got = build_costmap(OccupancyGrid(cells, resolution), cfg).costs
    assert np.array_equal(got, brute_force(cells, resolution, cfg))


def unknown_grid() -> OccupancyGrid:
    cells = np.zeros((20, 20), dtype=np.int8)
    cells[:, 15:] = -1
    cells[10, 2] = 100
    return OccupancyGrid(cells, 0.05)


def test_unknown_as_lethal_inflates_them() -> None:
    costs = build_costmap(unknown_grid(), CostmapConfig(unknown_is="lethal")).costs
    assert (costs[:, 15:] == LETHAL_OBSTACLE).all()
    assert (costs[:, 11:15] == INSCRIBED_INFLATED_OBSTACLE).all()


def test_unknown_as_free_is_zero() -> None:
    costs = build_costmap(unknown_grid(), CostmapConfig(unknown_is="free")).costs
    assert (costs[:, 15:] == 0).all()
    assert costs[10, 2] == LETHAL_OBSTACLE


def test_unknown_as_no_information_keeps_255_but_not_inside_inscribed_zone() -> None:
    cells = unknown_grid().cells.copy()
    cells[5, 14] = 100  # an obstacle next to the unknown band
    costs = build_costmap(
        OccupancyGrid(cells, 0.05), CostmapConfig(unknown_is="no_information")
    ).costs
    assert costs[0, 19] == NO_INFORMATION
    assert costs[5, 15] == INSCRIBED_INFLATED_OBSTACLE  # inscribed wins over 255 (Nav2 rule)
    assert costs[5, 19] == NO_INFORMATION  # an inflated cost below 253 does not
    assert costs[19, 14] == 0  # no inflation around unknown cells


def test_all_free_map_has_zero_cost() -> None:
    costs = build_costmap(OccupancyGrid(np.zeros((5, 7), dtype=np.int8), 0.1)).costs
    assert costs.shape == (5, 7) and not costs.any()


def test_lethal_threshold_decides_scaled_cells() -> None:
    cells = np.array([[0, 64, 65, 100]], dtype=np.int8)
    cfg = CostmapConfig(robot_radius_m=0.0, inflation_radius_m=0.0)
    assert build_costmap(OccupancyGrid(cells, 1.0), cfg).costs.tolist() == [[0, 0, 254, 254]]


def test_depot_costmap_lethal_cells_are_the_occupied_cells() -> None:
    grid = depot()
    cm = build_costmap(grid)
    assert cm.costs.shape == (307, 604)
    assert cm.costs.dtype == np.uint8
    assert np.array_equal(cm.lethal_mask(), grid.obstacle_mask())
    assert int(cm.lethal_mask().sum()) == 5947
    assert not cm.costs.flags.writeable


def test_geometry_helpers_honour_a_rotated_origin() -> None:
    cm = Costmap(np.zeros((10, 20), np.uint8), 0.5, Pose2D(1.0, 2.0, math.pi / 2))
    # cell (col 0, row 0) centre lies at origin + R(90 deg) (0.25, 0.25)
    assert np.allclose(cm.cell_to_world([[0, 0]]), [[0.75, 2.25]])
    assert cm.cell_at(0.75, 2.25) == (0, 0)
    assert cm.cell_at(1.0 - 4.75, 2.0 + 9.75) == (19, 9)
    assert cm.cell_at(1.5, 2.25) is None
    with pytest.raises(MapError, match="outside"):
        cm.cost_at(100.0, 0.0)


def test_to_occupancy_values_follows_nav2_translation() -> None:
    cm = Costmap(np.array([[0, 1, 252, 253, 254, 255]], np.uint8), 0.1)
    assert cm.to_occupancy_values().tolist() == [[0, 1, 98, 99, 100, -1]]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"robot_radius_m": -0.1},
        {"inflation_radius_m": math.nan},
        {"cost_scaling_factor": math.inf},
        {"unknown_is": "maybe"},
        {"lethal_threshold": 0},
        {"lethal_threshold": 101},
    ],
)
def test_bad_config_is_refused(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        CostmapConfig(**kwargs)  # type: ignore[arg-type]


def test_bad_costmap_values_are_refused() -> None:
    with pytest.raises(MapError, match="uint8"):
        Costmap(np.zeros((3, 3), np.int16), 0.1)
    with pytest.raises(MapError, match="resolution"):
        Costmap(np.zeros((3, 3), np.uint8), 0.0)
    with pytest.raises(MapError, match="keep_off"):
        Costmap(np.zeros((3, 3), np.uint8), 0.1, keep_off=np.zeros((2, 3), bool))
