"""An L* on an occupied cell: the error says whether it is the map's obstacle or an earlier
border (issue 16), and never names a wall for an earlier border's line."""

from __future__ import annotations

import numpy as np
import pytest

from tests.borders.borders_cases import boxed_room
from virtual_borders.borders import Border, BorderKind, BorderLayer, apply_border
from virtual_borders.errors import BorderError

RECT = [[3.5, 2.5], [10.5, 2.5], [10.5, 8.5], [3.5, 8.5]]
# a separating curve across the room at x = 12.5 (keep off the right side)
CUT = [[12.5, 2.5], [12.5, 8.5]]


def _border(border_id: str, points: list[list[float]], keep_off: tuple[float, float]) -> Border:
    kind = BorderKind.POLYGON if len(points) > 2 else BorderKind.SEPARATING
    return Border(border_id, kind, np.asarray(points, dtype=np.float64), keep_off, 0.0)


def test_keep_off_on_an_earlier_borders_line_says_so() -> None:
    layer = BorderLayer(boxed_room(), [_border("carpet", RECT, (6.0, 5.0))])
    # L* on the carpet's edge (row 2 is its line), taught as part of a new curve
    with pytest.raises(BorderError, match=r"lies on an earlier border .*line or keep-off area"):
        layer.add(_border("cut", CUT, (3.6, 2.4)))
    with pytest.raises(BorderError) as info:
        layer.add(_border("cut", CUT, (3.6, 2.4)))
    assert "wall" not in str(info.value)


def test_keep_off_on_a_wall_says_obstacle_of_the_map() -> None:
    layer = BorderLayer(boxed_room(), [])
    with pytest.raises(BorderError, match=r"obstacle of the map \(cell 15, 5, value 100: a wall"):
        layer.add(_border("cut", CUT, (15.5, 5.5)))


def test_without_the_prior_the_error_names_both_possibilities() -> None:
    grid = BorderLayer(boxed_room(), [_border("carpet", RECT, (6.0, 5.0))]).posterior
    with pytest.raises(BorderError, match="an obstacle of the map, or the line or keep-off"):
        apply_border(grid, _border("cut", CUT, (6.0, 5.0)))
