"""Shared pieces of the store tests: the example map and small borders that fit it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from virtual_borders.borders import Border, BorderKind
from virtual_borders.data.examples import example_map_path
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.io import load_map


def square(border_id: str, x: float, y: float, size_m: float = 0.4) -> Border:
    """A closed square border with corner (x, y) whose inside is kept off."""
    pts = np.array([[x, y], [x + size_m, y], [x + size_m, y + size_m], [x, y + size_m]])
    centre = (x + size_m / 2, y + size_m / 2)
    return Border(border_id, BorderKind.POLYGON, pts, centre, 1.0e9)


@pytest.fixture(scope="session")
def prior() -> OccupancyGrid:
    return load_map(example_map_path())


@pytest.fixture
def store_path(tmp_path: Path) -> Path:
    return tmp_path / "b.vbstore"
