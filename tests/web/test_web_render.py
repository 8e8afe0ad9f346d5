"""Map pictures and keep-off outlines for the page: flips, grey levels, areas, frames."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image
from shapely.geometry import shape

from virtual_borders.errors import MapError
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.web.render import grid_png, known_view_box, label_point, mask_outline


def test_picture_puts_the_last_row_on_top_with_map_server_greys() -> None:
    cells = np.array([[100, 0], [0, -1], [50, 0]], dtype=np.int8)  # row 0 at the origin
    pixels = np.asarray(Image.open(io.BytesIO(grid_png(OccupancyGrid(cells, 0.05)))))
    assert pixels.shape == (3, 2) and pixels.dtype == np.uint8
    assert pixels.tolist() == [[127, 254], [254, 205], [0, 254]]


def test_view_box_frames_the_known_cells() -> None:
    cells = np.full((10, 20), -1, dtype=np.int8)
    cells[2:5, 5:10] = 0  # rows 2..4 -> image rows 5..7
    grid = OccupancyGrid(cells, 0.1)
    assert known_view_box(grid, margin_frac=0.0) == (5, 5, 5, 3)
    assert known_view_box(grid) == (4, 4, 7, 5)  # one cell of margin (5 % of 5, rounded up)
    assert known_view_box(OccupancyGrid(np.full((4, 6), -1, dtype=np.int8), 0.1)) == (0, 0, 6, 4)


def test_outline_of_a_ring_has_the_exact_area_and_a_hole() -> None:
    mask = np.zeros((20, 20), dtype=bool)
    mask[2:12, 3:15] = True
    mask[5:8, 6:10] = False  # 12 x 10 minus 4 x 3 = 108 cells
    grid = OccupancyGrid(np.zeros((20, 20), dtype=np.int8), 0.5)
    outline = mask_outline(grid, mask)
    assert outline is not None and outline["type"] == "Polygon"
    rings = outline["coordinates"]
    assert isinstance(rings, list) and len(rings) == 2  # outer ring and the hole
    assert shape(outline).area == pytest.approx(108 * 0.25)


def test_outline_of_nothing_is_none_and_a_wrong_shape_is_an_error() -> None:
    grid = OccupancyGrid(np.zeros((5, 5), dtype=np.int8), 0.1)
    assert mask_outline(grid, np.zeros((5, 5), dtype=bool)) is None
    with pytest.raises(MapError, match="mask shape"):
        mask_outline(grid, np.ones((4, 5), dtype=bool))


def test_two_blobs_give_a_multipolygon_labelled_in_the_larger() -> None:
    mask = np.zeros((10, 30), dtype=bool)
    mask[1:3, 1:3] = True
    mask[2:9, 10:28] = True
    grid = OccupancyGrid(np.zeros((10, 30), dtype=np.int8), 1.0)
    outline = mask_outline(grid, mask)
    assert outline is not None and outline["type"] == "MultiPolygon"
    x, y = label_point(outline, (0.0, 0.0))
    assert 10 < x < 28 and 2 < y < 9
    assert label_point(None, (1.23456, 2.0)) == [1.2346, 2.0]


@given(
    col=st.integers(0, 20),
    row=st.integers(0, 20),
    width=st.integers(1, 9),
    height=st.integers(1, 9),
    resolution=st.sampled_from([0.025, 0.05, 0.1, 1.0]),
    x0=st.floats(-50, 50),
    y0=st.floats(-50, 50),
    yaw=st.floats(-math.pi, math.pi),
)
def test_rectangle_outline_sits_on_its_cells_in_map_metres(
    *,
    col: int,
    row: int,
    width: int,
    height: int,
    resolution: float,
    x0: float,
    y0: float,
    yaw: float,
) -> None:
    grid = OccupancyGrid(np.zeros((30, 30), dtype=np.int8), resolution, Pose2D(x0, y0, yaw))
    mask = np.zeros((30, 30), dtype=bool)
    mask[row : row + height, col : col + width] = True
    outline = mask_outline(grid, mask)
    assert outline is not None
    poly = shape(outline)
    # Marching squares cuts each of the 4 convex corners by a triangle of 1/8 cell; the
    # coordinates are rounded to 0.1 mm, which moves the area by at most perimeter x 0.1 mm.
    cell_m2 = resolution**2
    assert poly.area == pytest.approx((width * height - 0.5) * cell_m2, abs=poly.length * 1e-4)
    centre = grid.grid_to_world([[col + width / 2, row + height / 2]])[0]
    assert poly.centroid.x == pytest.approx(centre[0], abs=1e-3)
    assert poly.centroid.y == pytest.approx(centre[1], abs=1e-3)
    corners = [(col, row), (col + width - 1, row), (col, row + height - 1)]
    for cx, cy in grid.cell_to_world(corners):
        assert poly.buffer(1e-6).contains(shapely.Point(cx, cy))
