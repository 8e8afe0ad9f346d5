"""Small worlds the simulator tests build themselves."""

from __future__ import annotations

import numpy as np

from virtual_borders.borders.model import BorderKind
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.sim.scenario import GroundTruthBorder, Scenario

RES = 0.025


def room(width_m: float = 4.0, height_m: float = 3.0, appearance: str = "tiles") -> Scenario:
    """A room with interior [0, width_m] x [0, height_m] and 2-cell walls around it."""
    cols, rows = round(width_m / RES) + 4, round(height_m / RES) + 4
    cells = np.full((rows, cols), 100, dtype=np.int8)
    cells[2:-2, 2:-2] = 0
    grid = OccupancyGrid(cells, RES, Pose2D(-2 * RES, -2 * RES, 0.0))
    square = GroundTruthBorder(
        "square",
        BorderKind.POLYGON,
        np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]),
        (1.5, 1.5),
    )
    starts = tuple(Pose2D(0.5 + 0.5 * i, 0.5, 0.0) for i in range(5))
    return Scenario(
        "room",
        "test room",
        grid,
        floor_appearance=appearance,
        ground_truth=(square,),
        start_poses=starts,
    )
