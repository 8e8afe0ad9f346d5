"""teaching.png zooms to the taught area on a large map (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.evaluation.demo import view_box

HOUSE = (-12.5, 12.5, -12.5, 12.5)  # a 25 m x 25 m map


def test_a_small_taught_area_on_a_large_map_is_shown_with_a_margin() -> None:
    pts = np.array([[3.5, -3.5], [5.0, -2.3], [np.nan, np.nan], [2.6, -4.0]])
    assert view_box(pts, HOUSE) == pytest.approx((1.6, 6.0, -5.0, -1.3))


def test_the_box_stays_inside_the_map() -> None:
    pts = np.array([[-12.4, 12.0], [-11.0, 11.0]])
    assert view_box(pts, HOUSE) == pytest.approx((-12.5, -10.0, 10.0, 12.5))


def test_nearly_the_whole_map_or_nothing_taught_shows_the_whole_map() -> None:
    lab = (0.0, 6.1, 0.0, 3.5)
    spread = np.array([[0.6, 0.4], [5.5, 3.1]])  # with the margin: all of both sides
    assert view_box(spread, lab) == lab
    assert view_box(np.empty((0, 2)), HOUSE) == HOUSE
    assert view_box(np.full((3, 2), np.nan), HOUSE) == HOUSE
