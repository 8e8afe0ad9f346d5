"""The world's scalar clearance look-up against the grid's own cell transform."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.sim.world import World


def _rotated_world() -> World:
    cells = np.zeros((40, 60), np.int8)
    cells[10, :] = 100
    cells[:, 30] = 100
    grid = OccupancyGrid(cells, 0.05, Pose2D(1.0, -2.0, 0.7))
    return World(replace(room(), prior=grid))


@pytest.mark.parametrize("world", [World(room()), _rotated_world()], ids=["room", "rotated"])
def test_clearance_at_is_the_clearance_of_the_grid_cell(world: World) -> None:
    grid = world.scenario.prior
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-4.0, 6.0, (3000, 2)):
        cell = grid.cell_at(float(x), float(y))
        expected = 0.0 if cell is None else max(float(world.clearance_m[cell[1], cell[0]]), 0.0)
        assert world.clearance_at(float(x), float(y)) == expected
