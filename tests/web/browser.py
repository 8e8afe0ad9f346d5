"""What the browser tests share: Chromium, a uvicorn server in a thread, map <-> screen.

The server runs the real app over a :class:`WebStore` of the AWS small-house map on a free
port. Screenshots go to ``artifacts/web/``; with ``VBORDERS_UPDATE_DOCS=1`` the ones named
for the README are also copied to ``docs/``.
"""

from __future__ import annotations

import os
import shutil
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from tests.paths import REPO_ROOT, SHARED_MAPS
from virtual_borders.borders import Border, BorderKind, save_borders
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.io import load_map
from virtual_borders.web import LiveHub, WebConfig, WebStore, create_app

if TYPE_CHECKING:
    from playwright.sync_api import Page, ViewportSize

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
PHONE: ViewportSize = {"width": 390, "height": 844}
ARTIFACTS = REPO_ROOT / "artifacts" / "web"
HOUSE = SHARED_MAPS / "aws_small_house" / "map.yaml"
TIMEOUT_MS = 5000


def house_borders() -> list[Border]:
    """Two borders in the small house (map frame, metres)."""
    table = np.array([[-8.225, -2.775], [-5.475, -2.775], [-5.475, -5.275], [-8.225, -5.275]])
    top_room = np.array([[-1.875, 2.875], [4.275, 2.875]])
    return [
        Border("a1f3c2d9", BorderKind.POLYGON, table, keep_off=(-7.725, -4.775), created_s=1.7e9),
        Border(
            "7be04c15", BorderKind.SEPARATING, top_room, keep_off=(1.025, 4.475), created_s=1.7e9
        ),
    ]


def chromium_or_skip() -> None:
    if CHROMIUM.exists():
        return
    reason = f"{CHROMIUM} is missing (make test installs Debian's chromium)"
    if os.environ.get("CI") == "true":
        pytest.fail(reason)
    pytest.skip(reason)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


@dataclass(frozen=True)
class Served:
    """A running server: its URL, borders file, store and live feed."""

    url: str
    borders: Path
    store: WebStore
    hub: LiveHub | None


@contextmanager
def serve(
    tmp_path: Path,
    borders: list[Border],
    config: WebConfig | None = None,
    live: bool = False,
    prior: OccupancyGrid | None = None,
) -> Iterator[Served]:
    """A uvicorn server in a thread over a store holding ``borders`` (on the small house, or
    on ``prior``)."""
    import uvicorn

    prior = prior if prior is not None else load_map(HOUSE)
    path = tmp_path / "house.borders.geojson"
    if borders:
        save_borders(path, borders, prior=prior)
    store = WebStore.open(prior, path)
    hub = LiveHub() if live else None
    app = create_app(store, config or WebConfig(), map_name="small house", live=hub)
    port = _free_port()
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", lifespan="off")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 10.0
    while not server.started:
        assert time.monotonic() < deadline, "uvicorn did not start"
        time.sleep(0.02)
    try:
        yield Served(f"http://127.0.0.1:{port}/", path, store, hub)
    finally:
        server.should_exit = True
        server.force_exit = True  # the live stream stays open otherwise
        thread.join(timeout=5.0)
        store.close()


def screenshot(
    page: Page, name: str, docs_name: str | None = None, *, full_page: bool = True
) -> Path:
    """Save a screenshot (of the whole page, or of the viewport: a modal dialog's backdrop
    covers only the viewport); with ``VBORDERS_UPDATE_DOCS=1`` also as docs/NAME."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / name
    page.screenshot(path=str(path), full_page=full_page)
    if docs_name is not None and os.environ.get("VBORDERS_UPDATE_DOCS") == "1":
        # Only on request: a test run must not change tracked files.
        shutil.copyfile(path, REPO_ROOT / "docs" / docs_name)
    return path


def screen_xy(page: Page, x_m: float, y_m: float) -> tuple[float, float]:
    """Where the map point (x, y) metres is on the screen (CSS pixels of the viewport)."""
    xy = page.evaluate(
        """([x, y]) => {
            const [px, py] = toPixel(x, y);
            const svg = document.getElementById("map");
            const pt = svg.createSVGPoint();
            pt.x = px; pt.y = py;
            const c = pt.matrixTransform(svg.getScreenCTM());
            return [c.x, c.y];
        }""",
        [x_m, y_m],
    )
    return float(xy[0]), float(xy[1])


def tap_map(page: Page, x_m: float, y_m: float, *, touch: bool = False) -> None:
    """Click (or, with ``touch``, tap with a finger) the map at (x, y) metres."""
    sx, sy = screen_xy(page, x_m, y_m)
    if touch:
        page.touchscreen.tap(sx, sy)
    else:
        page.mouse.click(sx, sy)
