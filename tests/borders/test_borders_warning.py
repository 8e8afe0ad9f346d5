"""The large-area warning: known shares of a walled room, the limit, bad configs."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.borders import Border, BorderKind, apply_border
from virtual_borders.borders.warning import AreaWarningConfig, area_warning
from virtual_borders.errors import ConfigError
from virtual_borders.maps.grid import OccupancyGrid


def _room() -> OccupancyGrid:
    """80 x 50 cells of 0.1 m, walls on the outer ring: 78 x 48 = 3744 free cells."""
    cells = np.zeros((50, 80), dtype=np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    return OccupancyGrid(cells, 0.1)


def test_a_line_cutting_off_a_third_of_the_room_warns() -> None:
    # x = 5.55 m is inside column 55; the keep-off side holds columns 55..78 (24 of 78
    # free columns, the line included), every one of the 48 free rows.
    line = Border("l", BorderKind.SEPARATING, np.array([[5.55, 1.5], [5.55, 3.5]]), (7.0, 2.5))
    warning = area_warning(apply_border(_room(), line))
    assert warning is not None
    assert warning.free_share == pytest.approx(24 * 48 / 3744)
    assert warning.max_free_share == 0.25
    assert warning.area_m2 == pytest.approx(24 * 48 * 0.01)
    assert "31%" in warning.message and "25%" in warning.message


def test_a_small_square_does_not_warn_and_the_limit_is_a_config_field() -> None:
    square = np.array([[1.05, 1.05], [3.05, 1.05], [3.05, 3.05], [1.05, 3.05]])
    result = apply_border(_room(), Border("s", BorderKind.POLYGON, square, (2.0, 2.0)))
    # cells 10..30 in both directions: 21 x 21 = 441 cells, 11.8 % of the free space
    assert result.free_share == pytest.approx(441 / 3744)
    assert area_warning(result) is None
    assert area_warning(result, AreaWarningConfig(max_free_share=0.1)) is not None
    assert area_warning(result, AreaWarningConfig(max_free_share=441 / 3744)) is None


@pytest.mark.parametrize("share", [-0.1, 1.5, float("nan"), float("inf")])
def test_bad_limits_are_refused(share: float) -> None:
    with pytest.raises(ConfigError, match="max_free_share"):
        AreaWarningConfig(max_free_share=share)
