"""Drawing one border and filling its keep-off side: exact cells, errors and properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.ndimage as ndi
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.borders.borders_cases import boxed_room, corridor, diagonal_wall_room
from virtual_borders.borders import Border, BorderConfig, BorderKind, apply_border
from virtual_borders.borders.apply import end_direction
from virtual_borders.borders.raster import draw_chain, flood_fill_4, ray_cells
from virtual_borders.errors import BorderError
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid


def _border(points: object, keep_off: tuple[float, float], kind: BorderKind) -> Border:
    return Border("t", kind, np.asarray(points, dtype=np.float64), keep_off, 0.0)


RECT = [[3.5, 2.5], [10.5, 2.5], [10.5, 8.5], [3.5, 8.5]]


def test_polygon_known_cells() -> None:
    grid = boxed_room()
    result = apply_border(grid, _border(RECT, (6.0, 5.0), BorderKind.POLYGON))
    expected = np.zeros(grid.cells.shape, dtype=bool)
    expected[2:9, 3:11] = True
    np.testing.assert_array_equal(result.keep_off_mask, expected)
    ring = expected.copy()
    ring[3:8, 4:10] = False
    np.testing.assert_array_equal(result.line_mask, ring)
    post = result.posterior.cells
    np.testing.assert_array_equal(post[expected], 100)
    np.testing.assert_array_equal(post[~expected], grid.cells[~expected])
    assert result.keep_off_area_m2 == pytest.approx(56.0)
    assert result.free_share == pytest.approx(56 / (10 * 14))
    # the work stayed in the polygon's bounding box plus one cell
    assert result.window.shape == (9, 10)


def test_polygon_with_keep_off_outside_fills_the_rest_of_the_room() -> None:
    grid = boxed_room()
    result = apply_border(grid, _border(RECT, (1.5, 1.5), BorderKind.POLYGON))
    expected = grid.free_mask().copy()
    expected[3:8, 4:10] = False  # the inside stays free
    np.testing.assert_array_equal(result.keep_off_mask, expected)
    np.testing.assert_array_equal(result.posterior.cells[3:8, 4:10], 0)


def test_separating_curve_known_cells_rays_reach_the_walls() -> None:
    grid = boxed_room()
    result = apply_border(
        grid, _border([[8.5, 3.5], [8.5, 6.5]], (3.0, 5.0), BorderKind.SEPARATING)
    )
    expected = np.zeros(grid.cells.shape, dtype=bool)
    expected[1:11, 1:9] = True
    np.testing.assert_array_equal(result.keep_off_mask, expected)
    line = np.zeros_like(expected)
    line[1:11, 8] = True
    np.testing.assert_array_equal(result.line_mask, line)
    np.testing.assert_allclose(result.extended_points[[0, -1]], [[8.5, 1.5], [8.5, 10.5]])


def test_separating_curve_fills_through_unknown_and_stops_at_map_edge() -> None:
    grid = corridor()  # 40 x 6 cells at 0.1 m, ends unknown
    result = apply_border(
        grid, _border([[2.05, 0.25], [2.05, 0.35]], (0.5, 0.3), BorderKind.SEPARATING)
    )
    expected = np.zeros(grid.cells.shape, dtype=bool)
    expected[1:5, 0:21] = True  # cols 0 (unknown) .. 20 (the line)
    np.testing.assert_array_equal(result.keep_off_mask, expected)
    # unknown cells that were filled do not count as free space taken
    assert result.free_share == pytest.approx(20 * 4 / (38 * 4))


def test_max_extension_limits_the_rays() -> None:
    grid = boxed_room(height=30, width=10)
    border = _border([[5.5, 14.5], [5.5, 15.5]], (2.0, 15.0), BorderKind.SEPARATING)
    result = apply_border(grid, border, BorderConfig(max_extension_m=3.0))
    rows = np.nonzero(result.line_mask[:, 5])[0]
    assert (rows.min(), rows.max()) == (11, 18)


def test_no_fill_leaks_through_a_diagonal_border() -> None:
    grid = boxed_room(12, 12)
    border = _border([[3.5, 3.5], [8.5, 8.5]], (8.5, 3.5), BorderKind.SEPARATING)
    result = apply_border(grid, border)
    rr, cc = np.nonzero(result.keep_off_mask)
    assert np.all(rr <= cc)  # only the r < c side and the line r == c
    assert np.count_nonzero(result.line_mask) == 10
    assert result.keep_off_cells == 45 + 10
    # the same line with an 8-connected fill would leak: the test can tell the difference
    _, parts = ndi.label(~(result.line_mask | grid.obstacle_mask()), structure=np.ones((3, 3)))
    assert parts == 1


def test_ray_never_slips_through_a_diagonal_wall() -> None:
    grid = diagonal_wall_room()
    rr, cc = ray_cells(grid.cells, (5.5, 2.5), (-1.0, 1.0))
    assert list(zip(cc.tolist(), rr.tolist(), strict=True)) == [(5, 2), (4, 3)]


def test_ray_from_an_obstacle_cell_is_empty() -> None:
    grid = boxed_room()
    rr, _ = ray_cells(grid.cells, (0.5, 5.5), (-1.0, 0.0))
    assert rr.size == 0


def test_end_direction_fits_the_end_not_the_last_jittery_segment() -> None:
    chain = np.array([[0.0, 0.0], [0.05, 0.03], [0.1, 0.0], [0.2, 0.0], [1.0, 0.0]])
    d = end_direction(chain, 0.3)
    assert d[0] < 0 and abs(math.degrees(math.atan2(d[1], -d[0]))) < 5


def test_diagonal_line_is_8_connected() -> None:
    line = draw_chain((30, 30), [[1.2, 3.7], [27.9, 18.1], [4.4, 26.6]], closed=True)
    _, parts = ndi.label(line, structure=np.ones((3, 3)))
    assert parts == 1
    assert flood_fill_4(line, 10, 15).sum() > 0


@pytest.mark.parametrize(
    ("keep_off", "match"),
    [
        ((-1.0, 5.0), "outside the map"),
        ((0.5, 5.0), "on an occupied cell"),
        ((8.5, 5.0), "on the border itself"),
    ],
)
def test_bad_keep_off_is_an_error_that_says_why(keep_off: tuple[float, float], match: str) -> None:
    border = _border([[8.5, 3.5], [8.5, 6.5]], keep_off, BorderKind.SEPARATING)
    with pytest.raises(BorderError, match=match):
        apply_border(boxed_room(), border)


def test_chain_outside_the_map_is_an_error() -> None:
    border = _border([[8.5, 3.5], [8.5, 16.5]], (2.0, 2.0), BorderKind.SEPARATING)
    with pytest.raises(BorderError, match=r"point \(8.500, 16.500\) m lies outside"):
        apply_border(boxed_room(), border)


def test_rotated_origin_gives_the_same_cells() -> None:
    plain = boxed_room()
    turned = OccupancyGrid(plain.cells, 0.5, Pose2D(2.0, -1.0, math.pi / 2))
    pts = turned.grid_to_world(RECT)
    keep = turned.grid_to_world([[6.0, 5.0]])[0]
    border = Border("r", BorderKind.POLYGON, pts, (float(keep[0]), float(keep[1])), 0.0)
    result = apply_border(turned, border)
    expected = apply_border(plain, _border(RECT, (6.0, 5.0), BorderKind.POLYGON))
    np.testing.assert_array_equal(result.keep_off_mask, expected.keep_off_mask)
    assert result.keep_off_area_m2 == pytest.approx(56 * 0.25)


@st.composite
def star_polygons(draw: st.DrawFn) -> list[tuple[float, float]]:
    """Random simple (star-shaped about (5, 5)) polygons with radii 0.5 .. 3 m."""
    n = draw(st.integers(3, 12))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n, unique=True)))
    gaps = np.diff([*angles, angles[0] + 2 * math.pi])
    if gaps.max() >= math.pi * 0.95 or gaps.min() < 0.05:
        angles = list(np.linspace(0, 2 * math.pi, n, endpoint=False))
    radii = draw(st.lists(st.floats(0.5, 3.0), min_size=n, max_size=n))
    return [(5 + r * math.cos(a), 5 + r * math.sin(a)) for a, r in zip(angles, radii, strict=True)]


@settings(max_examples=60)
@given(star_polygons(), st.sampled_from([0.05, 0.1]))
def test_polygon_area_within_one_cell_of_its_perimeter(
    points: list[tuple[float, float]], res: float
) -> None:
    size = round(10 / res)
    grid = OccupancyGrid(np.zeros((size, size), dtype=np.int8), res)
    result = apply_border(grid, _border(points, (5.0, 5.0), BorderKind.POLYGON))
    poly = shapely.Polygon(points)
    assert abs(result.keep_off_area_m2 - poly.area) <= poly.length * res
    rr, cc = np.nonzero(result.keep_off_mask)
    centres = shapely.points(grid.cell_to_world(np.column_stack([cc, rr])))
    assert bool(np.all(shapely.dwithin(poly, centres, res)))


@settings(max_examples=40)
@given(st.integers(3, 36), st.floats(-0.04, 0.04), st.booleans())
def test_separating_curve_across_a_corridor_fills_only_the_keep_off_side(
    col: int, tilt_m: float, left: bool
) -> None:
    grid = corridor()
    x = col * 0.1 + 0.05
    border = _border([[x - tilt_m, 0.2], [x + tilt_m, 0.4]], (0.0, 0.0), BorderKind.SEPARATING)
    keep = (0.05, 0.3) if left else (3.95, 0.3)
    border = Border("c", border.kind, border.points, keep, 0.0)
    result = apply_border(grid, border)
    cols = np.nonzero(result.keep_off_mask.any(axis=0))[0]
    if left:
        assert cols.min() == 0 and cols.max() <= col + 1
    else:
        assert cols.max() == 39 and cols.min() >= col - 1
    # every corridor cell on the keep-off side is taken, the far side is untouched
    far = slice(col + 2, 40) if left else slice(0, col - 1)
    np.testing.assert_array_equal(result.posterior.cells[:, far], grid.cells[:, far])
