"""A small walled room with two borders, saved as real files, for the web tests.

The room is 80 x 50 cells of 0.1 m (8 m x 5 m), walls on the outer ring, free inside:

* ``b1`` a closed square (1, 1)-(3, 3) m with L* inside at (2, 2): keeps off the square;
* ``b2`` a separating line x = 5.5 m from y = 1.5 to 3.5 m with L* at (7, 2.5): its ends are
  extended to the walls, so it keeps off the whole room right of x = 5.5 m.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import pytest

from tests.web.testclient import TestClient
from virtual_borders.borders import Border, BorderKind, save_borders
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.io import load_map, save_map
from virtual_borders.web import WebConfig, WebStore, create_app

ROOM_RESOLUTION_M = 0.1
#: The clients' base URL: a loopback name, as the server without a token demands.
LOCAL = "http://127.0.0.1:8080"


def room_grid() -> OccupancyGrid:
    """The 80 x 50 walled room (ROS row order; walls are the outer ring of cells)."""
    cells = np.zeros((50, 80), dtype=np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    return OccupancyGrid(cells, ROOM_RESOLUTION_M)


def room_borders() -> list[Border]:
    """``b1`` (closed square) then ``b2`` (separating line), in teaching order."""
    square = np.array([[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]])
    line = np.array([[5.5, 1.5], [5.5, 3.5]])
    return [
        Border("b1", BorderKind.POLYGON, square, keep_off=(2.0, 2.0), created_s=1.0e9),
        Border("b2", BorderKind.SEPARATING, line, keep_off=(7.0, 2.5), created_s=1.0e9 + 60),
    ]


@dataclass(frozen=True)
class World:
    """Files of one test: the prior map YAML and the borders file (two borders)."""

    map_yaml: Path
    borders: Path
    prior: OccupancyGrid


@pytest.fixture
def world(tmp_path: Path) -> World:
    """The room saved as ``room.yaml`` and its two borders as ``room.borders.geojson``."""
    map_yaml = tmp_path / "room.yaml"
    save_map(room_grid(), map_yaml)
    prior = load_map(map_yaml)
    borders = tmp_path / "room.borders.geojson"
    save_borders(borders, room_borders(), prior=prior)
    return World(map_yaml, borders, prior)


class ClientFactory(Protocol):
    """``make_client``: a test client of the app over the room's store."""

    def __call__(
        self,
        token: str | None = None,
        public_read: bool = False,
        max_body_bytes: int = 32768,
        **client_kwargs: object,
    ) -> TestClient: ...


@pytest.fixture
def make_client(world: World) -> ClientFactory:
    """``make_client(token=None, public_read=False, max_body_bytes=32768, **client_kwargs)``."""

    def make(
        token: str | None = None,
        public_read: bool = False,
        max_body_bytes: int = 32768,
        **client_kwargs: object,
    ) -> TestClient:
        store = WebStore.open(world.prior, world.borders)
        config = WebConfig(token=token, public_read=public_read, max_body_bytes=max_body_bytes)
        app = create_app(store, config, map_name="room")
        kwargs: dict[str, object] = {"base_url": LOCAL, **client_kwargs}
        return TestClient(app, raise_server_exceptions=False, **kwargs)  # type: ignore[arg-type]

    return make
