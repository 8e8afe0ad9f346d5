"""What differs between border kinds lives in one table, read through BorderKind."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.borders.model import KIND_TRAITS, Border, BorderKind, chain_length_m
from virtual_borders.errors import BorderError

SQUARE = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])


def test_every_kind_has_one_row() -> None:
    assert set(KIND_TRAITS) == set(BorderKind)


def test_polygon_and_separating_curve() -> None:
    poly, curve = BorderKind.POLYGON, BorderKind.SEPARATING
    assert (poly.closed, poly.min_points, poly.extends_to_obstacles) == (True, 3, False)
    assert (curve.closed, curve.min_points, curve.extends_to_obstacles) == (False, 2, True)
    assert (poly.geojson_type, curve.geojson_type) == ("Polygon", "LineString")
    assert BorderKind.from_geojson_type("LineString") is curve
    assert BorderKind.from_geojson_type("Point") is None


def test_length_by_kind_is_the_one_chain_length() -> None:
    # 3 + 4 open; the closing edge adds 5
    assert BorderKind.SEPARATING.length_m(SQUARE) == pytest.approx(7.0)
    assert BorderKind.POLYGON.length_m(SQUARE) == pytest.approx(12.0)
    border = Border("b", BorderKind.POLYGON, SQUARE, (2.0, 1.0), created_s=0.0)
    assert border.length_m == chain_length_m(SQUARE, closed=True)


def test_too_few_points_for_the_kind() -> None:
    with pytest.raises(BorderError, match="polygon border needs at least 3 points, got 2"):
        Border("b", BorderKind.POLYGON, SQUARE[:2], (2.0, 1.0), created_s=0.0)
    Border("c", BorderKind.SEPARATING, SQUARE[:2], (2.0, 1.0), created_s=0.0)
