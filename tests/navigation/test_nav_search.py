"""The grid searches behind the planner: block weights, corridor Dijkstra, escape, lengths."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from virtual_borders.navigation.search import (
    coarse_to_fine_search,
    coarsen,
    corridor_search,
    escape_search,
    exact_search,
    path_cost,
    path_length,
)

#: cost c -> weight 1 + c / 100 for c < 253, impassable above
TABLE = np.where(np.arange(256) < 253, 1.0 + np.arange(256) / 100.0, np.inf)


@settings(max_examples=30)
@given(
    costs=arrays(
        np.uint8,
        st.tuples(st.integers(1, 17), st.integers(1, 17)),
        elements=st.sampled_from([0, 10, 200, 253, 254]),
    ),
    factor=st.integers(2, 5),
)
def test_coarsen_is_the_mean_of_passable_cells_per_block(
    costs: npt.NDArray[np.uint8], factor: int
) -> None:
    got = coarsen(costs, TABLE, factor)
    h, w = costs.shape
    assert got.shape == (-(-h // factor), -(-w // factor))
    for i in range(got.shape[0]):
        for j in range(got.shape[1]):
            block = TABLE[costs[i * factor : (i + 1) * factor, j * factor : (j + 1) * factor]]
            finite = block[np.isfinite(block)]
            if finite.size:
                assert got[i, j] == pytest.approx(finite.mean(), rel=1e-5)
            else:
                assert math.isinf(got[i, j])


def test_corridor_search_equals_exact_search_on_the_whole_grid() -> None:
    rng = np.random.default_rng(1)
    costs = rng.choice(np.array([0, 50, 150, 254], np.uint8), size=(30, 40), p=[0.5, 0.2, 0.1, 0.2])
    costs[0, 0] = costs[29, 39] = 0
    weights = TABLE[costs]
    exact = exact_search(weights, (0, 0), (29, 39))
    every = np.flatnonzero(np.isfinite(weights.ravel()))
    dijkstra_path = corridor_search(costs, TABLE, every, (0, 0), (29, 39))
    assert exact is not None and dijkstra_path is not None
    point_w = weights[exact[:, 0], exact[:, 1]]
    point_w2 = weights[dijkstra_path[:, 0], dijkstra_path[:, 1]]
    assert path_cost(dijkstra_path, point_w2) == pytest.approx(path_cost(exact, point_w))
    assert path_cost(exact, point_w) > path_length(exact)  # it did pay for costly cells


def test_coarse_to_fine_goes_through_the_one_door() -> None:
    costs = np.zeros((60, 90), np.uint8)
    costs[:, 44:47] = 254
    costs[50:56, 44:47] = 0  # the door, near the bottom
    path = coarse_to_fine_search(costs, TABLE, (5, 5), (5, 85), factor=3, margin=2)
    assert path is not None
    crossing = path[(path[:, 1] >= 44) & (path[:, 1] <= 46)]
    assert (crossing[:, 0] >= 50).all() and (crossing[:, 0] < 56).all()
    exact = exact_search(TABLE[costs], (5, 5), (5, 85))
    assert exact is not None
    assert path_length(path) == pytest.approx(path_length(exact))


def test_escape_grows_its_window_for_a_deep_start() -> None:
    blocked = np.zeros((300, 300), bool)
    blocked[50:250, 50:250] = True  # start at the centre: 100 cells from every side
    way = escape_search(blocked, None, (150, 150))
    assert way is not None
    # the first window (32 cells each side) holds no exit: the way is found in a larger one
    assert len(way) == 101 and tuple(way[-1]) == (150, 250)  # 100 steps east to the nearest
    assert not blocked[tuple(way[-1])] and blocked[way[:-1, 0], way[:-1, 1]].all()


def test_escape_never_enters_hard_cells() -> None:
    blocked = np.zeros((40, 40), bool)
    blocked[10:30, 10:30] = True
    hard = np.zeros((40, 40), bool)
    hard[10:30, 10:12] = True  # the west side is a real wall
    way = escape_search(blocked, hard, (20, 14))
    assert way is not None and not hard[way[:, 0], way[:, 1]].any()
    assert tuple(way[-1]) == (30, 14)  # 10 steps south, not 5 west through the wall
    through = escape_search(blocked, None, (20, 14))
    assert through is not None and tuple(through[-1]) == (20, 9)


def test_path_length_and_cost_known_values() -> None:
    path = np.array([[0, 0], [0, 1], [1, 2], [2, 2]])
    assert path_length(path) == pytest.approx(2 + math.sqrt(2))
    weights = np.array([1.0, 3.0, 1.0, 1.0])
    assert path_cost(path, weights) == pytest.approx(2.0 + 2.0 * math.sqrt(2) + 1.0)
    assert path_length(path[:1]) == 0.0 and path_cost(path[:1], weights[:1]) == 0.0
