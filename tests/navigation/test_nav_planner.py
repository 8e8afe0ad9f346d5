"""The planner on the depot map (before / after a border, escape, refusals) and on small grids."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from tests.navigation.nav_cases import GOAL, INSIDE_CARPET, START, carpet, depot, ring_grid
from virtual_borders.borders import BorderLayer
from virtual_borders.errors import ConfigError, PlanningError
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.navigation import (
    INSCRIBED_INFLATED_OBSTACLE,
    Costmap,
    CostmapConfig,
    PlannerConfig,
    PlanResult,
    build_costmap,
    plan_path,
)


def assert_connected(result: PlanResult) -> None:
    if len(result.path_cells) == 1:
        return
    steps = np.abs(np.diff(result.path_cells, axis=0))
    assert steps.max() <= 1 and (steps.sum(axis=1) >= 1).all()


def assert_passable(costmap: Costmap, result: PlanResult) -> None:
    c, r = result.path_cells[:, 0], result.path_cells[:, 1]
    assert (costmap.costs[r, c] < INSCRIBED_INFLATED_OBSTACLE).all()


def carpet_layer() -> BorderLayer:
    return BorderLayer(depot(), [carpet()])


def posterior_costmap(layer: BorderLayer) -> Costmap:
    return build_costmap(layer.posterior, keep_off=layer.keep_off_mask())


def test_start_and_goal_are_free_cells_of_the_depot() -> None:
    cm = build_costmap(depot())
    assert cm.cost_at(*START) == 0 and cm.cost_at(*GOAL) == 0


def test_depot_path_is_the_straight_line_and_never_crosses_a_lethal_cell() -> None:
    cm = build_costmap(depot())
    result = plan_path(cm, START, GOAL)
    assert result.found and not result.left_keep_off
    assert result.length_m == pytest.approx(10.0)
    assert result.cost == pytest.approx(10.0)  # every cell on the line has cost 0
    assert len(result.path_xy) == 201
    assert np.allclose(result.path_xy[0], [2.025, 7.525])
    assert np.allclose(result.path_xy[-1], [12.025, 7.525])
    assert_connected(result)
    assert_passable(cm, result)
    assert not cm.lethal_mask()[result.path_cells[:, 1], result.path_cells[:, 0]].any()


def test_carpet_border_makes_the_path_go_around_and_removing_it_gives_the_path_back() -> None:
    prior_cm = build_costmap(depot())
    before = plan_path(prior_cm, START, GOAL)
    layer = carpet_layer()
    keep_off = layer.keep_off_mask()
    assert keep_off[150, 140]  # the straight line crosses the carpet
    cm = posterior_costmap(layer)
    after = plan_path(cm, START, GOAL)
    assert after.found and not after.left_keep_off
    assert not keep_off[after.path_cells[:, 1], after.path_cells[:, 0]].any()
    assert_passable(cm, after)
    assert_connected(after)
    # around the 3 m tall carpet: at least 2 x hypot(5, 1.5 + 0.2) - 10 m longer; measured 11.74 m
    assert after.length_m > 2 * math.hypot(5.0, 1.7) and after.length_m == pytest.approx(
        11.74, abs=0.05
    )
    assert after.cost > before.cost
    layer.remove("carpet")
    assert layer.posterior == depot()
    again = plan_path(build_costmap(layer.posterior, keep_off=layer.keep_off_mask()), START, GOAL)
    assert np.array_equal(again.path_cells, before.path_cells)
    assert again.length_m == before.length_m and again.cost == before.cost


def test_start_inside_the_keep_off_area_leaves_it_and_reaches_the_goal() -> None:
    layer = carpet_layer()
    keep_off = layer.keep_off_mask()
    cm = posterior_costmap(layer)
    result = plan_path(cm, INSIDE_CARPET, GOAL)
    assert result.found and result.left_keep_off
    cols, rows = result.path_cells[:, 0], result.path_cells[:, 1]
    assert keep_off[rows[0], cols[0]]
    assert tuple(result.path_cells[-1]) == cm.cell_at(*GOAL)
    blocked = cm.costs[rows, cols] >= INSCRIBED_INFLATED_OBSTACLE
    first_free = int(np.argmin(blocked))
    assert blocked[:first_free].all() and not blocked[first_free:].any()  # leaves once, for good
    # the nearest way out is west: 20 cells to the carpet's edge plus 4 inscribed, then free
    assert first_free == 25 and (rows[:first_free] == rows[0]).all()
    assert not depot().obstacle_mask()[rows, cols].any()
    assert_connected(result)


def test_goal_in_keep_off_area_is_refused() -> None:
    cm = posterior_costmap(carpet_layer())
    with pytest.raises(PlanningError, match="keep-off"):
        plan_path(cm, START, INSIDE_CARPET)


def test_goal_in_keep_off_area_without_mask_is_refused_as_lethal() -> None:
    cm = build_costmap(carpet_layer().posterior)
    with pytest.raises(PlanningError, match="254"):
        plan_path(cm, START, INSIDE_CARPET)


def test_goal_near_a_wall_is_refused() -> None:
    cm = build_costmap(depot())
    wall = np.argwhere(cm.costs == INSCRIBED_INFLATED_OBSTACLE)[0]
    ((x, y),) = cm.cell_to_world([[wall[1], wall[0]]])
    with pytest.raises(PlanningError, match="robot radius"):
        plan_path(cm, START, (x, y))


@pytest.mark.parametrize(
    ("start", "goal", "match"),
    [
        ((-1.0, 7.5), GOAL, "start .* outside"),
        (START, (12.0, 99.0), "goal .* outside"),
        ((math.nan, 1.0), GOAL, "finite"),
        ((1.0, 2.0, 3.0), GOAL, "two finite numbers"),
    ],
)
def test_bad_points_are_refused(start: object, goal: object, match: str) -> None:
    with pytest.raises(PlanningError, match=match):
        plan_path(build_costmap(depot()), start, goal)  # type: ignore[arg-type]


@pytest.mark.parametrize("factor", [1, 4])
def test_unreachable_goal_gives_found_false_with_a_reason(factor: int) -> None:
    cm = build_costmap(ring_grid())
    result = plan_path(cm, (0.4, 0.4), (1.5, 1.5), PlannerConfig(coarse_factor=factor))
    assert not result.found
    assert "no path" in result.reason
    assert (
        result.path_xy.shape == (0, 2) and math.isinf(result.length_m) and math.isinf(result.cost)
    )


def test_goal_inside_the_ring_is_reachable_from_inside() -> None:
    cm = build_costmap(ring_grid())
    result = plan_path(cm, (1.35, 1.35), (1.5, 1.6))
    assert result.found and result.length_m == pytest.approx(0.15 * math.sqrt(2) + 0.1, abs=1e-9)


def test_start_equal_goal_is_a_one_point_path() -> None:
    result = plan_path(build_costmap(depot()), START, START)
    assert (
        result.found and result.length_m == 0.0 and result.cost == 0.0 and len(result.path_xy) == 1
    )


def test_start_next_to_a_wall_leaves_the_inscribed_zone_straight_away() -> None:
    cells = np.zeros((40, 40), np.int8)
    cells[:, 10] = 100
    cm = build_costmap(OccupancyGrid(cells, 0.05))
    # start 2 cells east of the wall (cost 253), goal far east
    result = plan_path(cm, (12 * 0.05 + 0.025, 1.0), (35 * 0.05, 1.0))
    assert result.found and result.left_keep_off
    assert tuple(result.path_cells[1]) == (13, 20)  # steps away from the wall, not through it
    assert (result.path_cells[:, 0] > 10).all()


def test_enclosed_start_in_keep_off_area_cannot_leave_through_walls() -> None:
    cells = np.zeros((40, 40), np.int8)
    cells[5:35, 5:35] = 100  # wall ring ...
    keep_off = np.zeros((40, 40), bool)
    keep_off[7:33, 7:33] = True  # ... whose whole inside is a keep-off area
    cm = build_costmap(OccupancyGrid(cells, 0.05), keep_off=keep_off)
    result = plan_path(cm, (1.0, 1.0), (0.1, 1.9))
    assert not result.found and result.left_keep_off and "enclosed" in result.reason
    # without the mask every lethal cell may be left through, and the nearest exit is taken
    free = plan_path(build_costmap(OccupancyGrid(cells, 0.05)), (1.0, 1.0), (0.1, 1.9))
    assert free.found and free.left_keep_off


def test_unknown_space_is_crossed_only_when_allowed() -> None:
    cells = np.zeros((30, 60), np.int8)
    cells[:, 28:32] = -1
    cm = build_costmap(OccupancyGrid(cells, 0.05), CostmapConfig(unknown_is="no_information"))
    start, goal = (0.5, 0.75), (2.5, 0.75)
    assert not plan_path(cm, start, goal).found
    allowed = plan_path(cm, start, goal, PlannerConfig(allow_unknown=True))
    assert allowed.found and allowed.length_m == pytest.approx(2.0)
    with pytest.raises(PlanningError, match="unknown"):
        plan_path(cm, start, (1.5, 0.75))


def test_cost_weight_keeps_the_path_away_from_walls() -> None:
    cells = np.zeros((60, 100), np.int8)
    cells[25:35, 40:60] = 100  # a block; going around it costs the same either side
    cells[:, 0] = cells[:, -1] = 100
    grid = OccupancyGrid(cells, 0.05)
    cm = build_costmap(grid)
    start, goal = (0.5, 1.5), (4.5, 1.5)
    near = plan_path(cm, start, goal, PlannerConfig(cost_weight=0.0))
    far = plan_path(cm, start, goal, PlannerConfig(cost_weight=20.0))
    assert near.found and far.found
    assert near.length_m < far.length_m
    assert near.cost == pytest.approx(near.length_m)


def test_coarse_to_fine_matches_the_exact_plan_on_the_depot() -> None:
    cm = posterior_costmap(carpet_layer())
    exact = plan_path(cm, START, GOAL, PlannerConfig(coarse_factor=1))
    coarse = plan_path(cm, START, GOAL, PlannerConfig(coarse_factor=4))
    assert "coarse-to-fine" in coarse.reason and "exact" in exact.reason
    assert coarse.cost >= exact.cost - 1e-9
    assert coarse.cost == pytest.approx(exact.cost, rel=0.01)
    assert_passable(cm, coarse)
    assert_connected(coarse)


def test_auto_factor_is_capped_by_the_robot_radius() -> None:
    cm = build_costmap(depot())
    result = plan_path(cm, START, GOAL, PlannerConfig(exact_max_cells=10_000, coarse_max_cells=100))
    assert "blocks of 5 x 5" in result.reason  # wanted 44
    assert result.length_m == pytest.approx(10.0)


def test_auto_factor_switches_to_coarse_to_fine_on_big_maps() -> None:
    cm = build_costmap(depot())
    result = plan_path(
        cm, START, GOAL, PlannerConfig(exact_max_cells=10_000, coarse_max_cells=10_000)
    )
    # wanted ceil(sqrt(185428 / 10000)) = 5, within the cap of the 4-cell radius + 1
    assert "blocks of 5 x 5" in result.reason
    assert result.length_m == pytest.approx(10.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"cost_weight": -1.0},
        {"cost_weight": math.inf},
        {"coarse_factor": -2},
        {"exact_max_cells": 0},
        {"corridor_margin_m": -0.5},
    ],
)
def test_bad_planner_config_is_refused(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        PlannerConfig(**kwargs)  # type: ignore[arg-type]


@settings(max_examples=30)
@given(
    cells=arrays(np.int8, (24, 30), elements=st.sampled_from([0, 0, 0, 0, 0, 100])),
    picks=st.tuples(st.integers(0, 10**6), st.integers(0, 10**6)),
    factor=st.sampled_from([1, 3]),
)
def test_path_exists_exactly_when_start_and_goal_are_connected(
    cells: npt.NDArray[np.int8], picks: tuple[int, int], factor: int
) -> None:
    cfg = CostmapConfig(robot_radius_m=0.05, inflation_radius_m=0.2)
    cm = build_costmap(OccupancyGrid(cells, 0.05), cfg)
    free = cm.costs < INSCRIBED_INFLATED_OBSTACLE
    free_cells = np.argwhere(free)[:, ::-1]  # (col, row)
    if len(free_cells) == 0:
        return
    start = tuple(int(v) for v in free_cells[picks[0] % len(free_cells)])
    goal = tuple(int(v) for v in free_cells[picks[1] % len(free_cells)])
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    (s_xy,), (g_xy,) = cm.cell_to_world([start]), cm.cell_to_world([goal])
    result = plan_path(cm, s_xy, g_xy, PlannerConfig(coarse_factor=factor))
    assert result.found == (labels[start[1], start[0]] == labels[goal[1], goal[0]])
    if result.found:
        assert_connected(result)
        assert_passable(cm, result)
        assert tuple(result.path_cells[0]) == start and tuple(result.path_cells[-1]) == goal
        straight = math.dist(start, goal) * 0.05
        assert result.length_m >= straight - 1e-9
        assert result.cost >= result.length_m - 1e-9


def test_connectivity_property_sees_both_outcomes() -> None:
    """Guards the property test above: its random maps give both connected and split pairs."""
    rng = np.random.default_rng(3)
    outcomes = set()
    cfg = CostmapConfig(robot_radius_m=0.05, inflation_radius_m=0.2)
    for _ in range(20):
        cells = np.where(rng.random((24, 30)) < 1 / 6, 100, 0).astype(np.int8)
        cm = build_costmap(OccupancyGrid(cells, 0.05), cfg)
        free_cells = np.argwhere(cm.costs < INSCRIBED_INFLATED_OBSTACLE)[:, ::-1]
        a, b = free_cells[rng.integers(len(free_cells), size=2)]
        (s_xy,), (g_xy,) = cm.cell_to_world([a]), cm.cell_to_world([b])
        outcomes.add(plan_path(cm, s_xy, g_xy).found)
    assert outcomes == {True, False}
