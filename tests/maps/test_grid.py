"""OccupancyGrid: validation, immutability, counts, and world <-> cell transforms."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.paths import SHARED_MAPS
from virtual_borders.errors import MapError
from virtual_borders.frames import Pose2D
from virtual_borders.maps import OCCUPIED_THRESHOLD, OccupancyGrid, load_map

YAWED = Pose2D(2.0, 3.0, 1.0)  # testmap's origin
C1, S1 = math.cos(1.0), math.sin(1.0)


def _grid(origin: Pose2D = YAWED, resolution: float = 0.1) -> OccupancyGrid:
    return OccupancyGrid(np.zeros((10, 10), dtype=np.int8), resolution, origin)


@pytest.mark.parametrize(
    "cells",
    [
        np.zeros(4, dtype=np.int8),
        np.zeros((0, 3), dtype=np.int8),
        np.zeros((2, 2, 2), dtype=np.int8),
        np.zeros((2, 2), dtype=np.float64),
        np.zeros((2, 2), dtype=bool),
        np.array([[0, 101]]),
        np.array([[-2, 0]]),
        np.array([[-128, 0]], dtype=np.int8),
        np.array([[255]], dtype=np.uint8),
    ],
)
def test_bad_cells(
    cells: npt.NDArray[np.int64] | npt.NDArray[np.int8] | npt.NDArray[np.uint8],
) -> None:
    with pytest.raises(MapError):
        OccupancyGrid(cells, 0.1)  # type: ignore[arg-type]  # wrong values and dtypes on purpose


@pytest.mark.parametrize("resolution", [0.0, -0.05, math.nan, math.inf, "fine"])
def test_bad_resolution(resolution: object) -> None:
    with pytest.raises(MapError):
        OccupancyGrid(np.zeros((2, 2), dtype=np.int8), resolution)  # type: ignore[arg-type]


def test_bad_origin() -> None:
    with pytest.raises(MapError):
        OccupancyGrid(np.zeros((2, 2), dtype=np.int8), 0.1, Pose2D(0.0, math.inf, 0.0))


def test_cells_are_private_and_read_only() -> None:
    source = np.zeros((2, 3), dtype=np.int8)
    grid = OccupancyGrid(source, 1)
    source[0, 0] = 100
    assert grid.cells[0, 0] == 0
    with pytest.raises(ValueError):
        grid.cells[0, 0] = 100
    # A read-only view of a writeable array is copied too.
    view = source.view()
    view.flags.writeable = False
    grid = OccupancyGrid(view, 1)
    source[1, 1] = 100
    assert grid.cells[1, 1] == 0
    assert isinstance(grid.resolution, float) and grid.resolution == 1.0


def test_lists_and_wider_ints_become_int8() -> None:
    grid = OccupancyGrid([[0, 100], [-1, 50]], 0.5)  # type: ignore[arg-type]
    assert grid.cells.dtype == np.int8 and grid.cells.tolist() == [[0, 100], [-1, 50]]
    assert (grid.width, grid.height) == (2, 2)
    assert grid.size_m == (1.0, 1.0)


def test_counts_threshold_at_65() -> None:
    assert OCCUPIED_THRESHOLD == 65
    grid = OccupancyGrid(np.array([[-1, 0, 64, 65, 100, -1]], dtype=np.int8), 0.1)
    counts = grid.counts()
    assert (counts.free, counts.occupied, counts.unknown) == (2, 2, 2)
    assert grid.obstacle_mask().tolist() == [[False, False, False, True, True, False]]
    assert grid.free_mask().tolist() == [[False, True, True, False, False, False]]
    assert grid.unknown_mask().tolist() == [[True, False, False, False, False, True]]


def test_equality_and_with_cells() -> None:
    a = _grid()
    b = a.with_cells(np.full((10, 10), 100, dtype=np.int8))
    assert a.same_geometry(b) and a != b
    assert b.with_cells(np.zeros((10, 10), dtype=np.int8)) == a
    assert a != _grid(resolution=0.2) and a != _grid(origin=Pose2D())
    with pytest.raises(MapError):
        a.with_cells(np.zeros((3, 3), dtype=np.int8))
    with pytest.raises(TypeError):
        hash(a)


def test_yawed_origin_cell_centres_known_answers() -> None:
    grid = _grid()
    centres = grid.cell_to_world([[0, 0], [9, 0], [0, 9], [3, 7]])
    # Hand-computed: origin + R(1 rad) @ ((col + 0.5) * 0.1, (row + 0.5) * 0.1).
    expected = [
        (2.0 + 0.05 * C1 - 0.05 * S1, 3.0 + 0.05 * S1 + 0.05 * C1),
        (2.0 + 0.95 * C1 - 0.05 * S1, 3.0 + 0.95 * S1 + 0.05 * C1),
        (2.0 + 0.05 * C1 - 0.95 * S1, 3.0 + 0.05 * S1 + 0.95 * C1),
        (2.0 + 0.35 * C1 - 0.75 * S1, 3.0 + 0.35 * S1 + 0.75 * C1),
    ]
    np.testing.assert_allclose(centres, expected, atol=1e-12)
    np.testing.assert_allclose(centres[0], (1.984942, 3.069089), atol=1e-6)
    # The grid's x axis (columns) points along yaw 1 rad: the far corner of column 10, row 0.
    np.testing.assert_allclose(grid.grid_to_world([[10, 0]]), [(2.0 + C1, 3.0 + S1)], atol=1e-12)


def test_yawed_origin_world_to_cell_known_answers() -> None:
    grid = _grid()
    assert grid.cell_at(2.0 + 0.35 * C1 - 0.75 * S1, 3.0 + 0.35 * S1 + 0.75 * C1) == (3, 7)
    # Just outside the first column (behind the origin along x) and past the last row.
    assert grid.cell_at(2.0 - 0.01 * C1 + 0.05 * -S1, 3.0 - 0.01 * S1 + 0.05 * C1) is None
    assert grid.cell_at(2.0 - 1.01 * S1, 3.0 + 1.01 * C1) is None
    # The origin itself is the corner of cell (0, 0); world (2, 3) + 0.5 m along +x world.
    np.testing.assert_allclose(grid.world_to_grid([[2.5, 3.0]]), [(5 * C1, -5 * S1)], atol=1e-12)
    assert grid.world_to_cell([[2.5, 3.0]]).tolist() == [[2, -5]]


def test_loaded_testmap_transforms() -> None:
    grid = load_map(SHARED_MAPS / "nav2" / "testmap.yaml")
    assert grid.origin == YAWED
    # Map row 1, columns 0-3 are the occupied block nearest the origin.
    ((x, y),) = grid.cell_to_world([[2, 1]])
    assert grid.cell_at(float(x), float(y)) == (2, 1)
    assert grid.cells[1, 2] == 100


@given(
    x=st.floats(-100, 100),
    y=st.floats(-100, 100),
    yaw=st.floats(-math.pi, math.pi),
    res=st.floats(0.01, 2.0),
    col=st.integers(0, 9),
    row=st.integers(0, 9),
)
def test_cell_centre_roundtrip(
    *, x: float, y: float, yaw: float, res: float, col: int, row: int
) -> None:
    grid = _grid(Pose2D(x, y, yaw), res)
    ((wx, wy),) = grid.cell_to_world([[col, row]])
    assert grid.cell_at(float(wx), float(wy)) == (col, row)
    np.testing.assert_allclose(grid.world_to_grid([[wx, wy]]), [(col + 0.5, row + 0.5)], atol=1e-6)


@given(st.floats(-math.pi, math.pi), st.floats(-5, 5), st.floats(-5, 5))
def test_transforms_are_rigid(yaw: float, gx: float, gy: float) -> None:
    """Distances in cells times the resolution equal distances in metres, for any yaw."""
    grid = _grid(Pose2D(1.0, -2.0, yaw), 0.25)
    pts = grid.grid_to_world([[0.0, 0.0], [gx, gy]])
    assert math.dist(pts[0], pts[1]) == pytest.approx(0.25 * math.hypot(gx, gy), abs=1e-9)
    np.testing.assert_allclose(grid.world_to_grid(pts), [[0.0, 0.0], [gx, gy]], atol=1e-9)
