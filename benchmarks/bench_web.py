"""Speed of the web API on a real map: what the page's 1 s poll, a preview, an edit and the
live view cost.

Map: the AWS small house (500 x 500 cells of 5 cm) with the two borders of the browser test.
The live figures come from a real uvicorn server in a thread: a producer publishes at 15 Hz
(a camera's rate) for 3 s and a client reads the Server-Sent Events; ``live_events_per_s``
is what reached it, ``live_latency_ms`` the median (``live_latency_max_ms`` the worst) from
publication to receipt. ``page_state_latency_ms`` (median, and ``_max_ms``) is the live view
in Chromium: from publishing a state change to the page's DOM showing it, 20 changes (the
issue asks for 0.5 s; the tests check that the page shows it, this measures how fast). Prints
one line per figure, then one JSON object as the last line.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from virtual_borders.borders import save_borders
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.feedback import STATE_LED, TeachingState
from virtual_borders.maps.io import load_map
from virtual_borders.web import CameraView, LiveHub, LiveUpdate, WebStore, create_app
from virtual_borders.web.eyes import eyes_jpeg

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=".*httpx2.*")
    from starlette.testclient import TestClient

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.web.browser import (  # noqa: E402
    CHROMIUM,
    CHROMIUM_ARGS,
    HOUSE,
    PHONE,
    house_borders,
    serve,
)


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(times)


def _update(stamp_s: float, state: TeachingState) -> LiveUpdate:
    path = np.zeros((200, 2))
    return LiveUpdate(stamp_s, state, STATE_LED[state], Pose2D(), path, None, path)


def live_figures(tmp: Path) -> dict[str, float]:
    """Events per second and publication-to-receipt latency of ``GET /api/live``."""
    import threading

    import httpx

    published: dict[float, float] = {}
    stop = threading.Event()

    def produce(hub: LiveHub) -> None:
        stamp = 0.0
        while not stop.is_set():
            stamp = round(stamp + 1 / 15, 3)  # the events carry 3 decimals
            published[stamp] = time.perf_counter()
            hub.publish(_update(stamp, TeachingState.RECORD))
            time.sleep(1 / 15)

    latencies: list[float] = []
    with (
        serve(tmp, house_borders(), live=True) as srv,
        httpx.stream("GET", srv.url + "api/live", timeout=10.0) as resp,
    ):
        assert srv.hub is not None
        producer = threading.Thread(target=produce, args=(srv.hub,), daemon=True)
        producer.start()
        start = time.perf_counter()
        for line in resp.iter_lines():
            if line.startswith("data: "):
                sent = published.get(json.loads(line[6:])["stamp_s"])
                if sent is not None:
                    latencies.append((time.perf_counter() - sent) * 1000.0)
            if time.perf_counter() - start > 3.0:
                break
        elapsed = time.perf_counter() - start
        stop.set()
        producer.join()
    return {
        "live_events_per_s": len(latencies) / elapsed,
        "live_latency_ms": statistics.median(latencies) if latencies else float("nan"),
        "live_latency_max_ms": max(latencies) if latencies else float("nan"),
    }


#: The page's state line, watched in the page: the wall time at which each new state shows.
_WATCH_STATE = """() => {
  window.__shown = [];
  new MutationObserver(() => window.__shown.push(Date.now())).observe(
    document.getElementById("live-state"), {attributes: true, attributeFilter: ["data-state"]});
}"""


def page_figures(tmp: Path, changes: int = 20) -> dict[str, float]:
    """Publication-to-page latency of a state change in Chromium at phone width: from
    ``hub.publish`` to the live view's state attribute changing in the page's DOM (both on
    the wall clock of this machine); needs Debian's chromium (``make test`` installs it)."""
    if not CHROMIUM.exists():
        print(f"{CHROMIUM} is missing: no page figures")
        return {}
    from playwright.sync_api import sync_playwright

    states = (TeachingState.RECORD, TeachingState.KEEP_OFF)
    latencies: list[float] = []
    with serve(tmp, house_borders(), live=True) as srv, sync_playwright() as p:
        hub = srv.hub
        assert hub is not None
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        page = browser.new_page(viewport=PHONE)
        page.goto(srv.url)
        hub.publish(_update(0.0, TeachingState.START))
        # locator waits, not wait_for_function: the page's CSP forbids evaluating strings
        page.locator("#live-state[data-state='start']").wait_for()
        page.evaluate(_WATCH_STATE)
        for i in range(changes):
            sent = time.time()
            hub.publish(_update(i + 1.0, states[i % 2]))
            page.locator(f"#live-state[data-state='{states[i % 2].value}']").wait_for()
            shown_ms = page.evaluate(f"() => window.__shown[{i}]")
            latencies.append(shown_ms - sent * 1000.0)
            time.sleep(0.2)  # changes apart, as a person's are
        browser.close()
    return {
        "page_state_latency_ms": statistics.median(latencies),
        "page_state_latency_max_ms": max(latencies),
    }


def main() -> None:
    prior = load_map(HOUSE)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "house.borders.geojson"
        save_borders(path, house_borders(), prior=prior)
        store = WebStore.open(prior, path)

        def cold_snapshot() -> object:  # a fresh store reads and applies everything
            fresh = WebStore.open(prior, path)
            fresh.snapshot()
            fresh.close()
            return None

        figures: dict[str, float] = {"cold_snapshot_ms": median_ms(cold_snapshot, 5)}
        client = TestClient(create_app(store), base_url="http://127.0.0.1:8080")
        etag = client.get("/api/borders").headers["etag"]
        figures["get_borders_304_ms"] = median_ms(
            lambda: client.get("/api/borders", headers={"If-None-Match": etag}), 50
        )
        figures["get_borders_200_cached_ms"] = median_ms(lambda: client.get("/api/borders"), 20)
        figures["borders_json_bytes"] = float(len(client.get("/api/borders").content))
        figures["posterior_png_ms"] = median_ms(lambda: client.get("/api/posterior.png"), 10)

        drawn = {
            "kind": "polygon",
            "points": [[-3.0, -3.0], [-2.0, -3.0], [-2.0, -2.0], [-3.0, -2.0]],
            "keep_off": [-2.5, -2.5],
        }
        line = {"kind": "separating", "points": [[-1.875, 0.0], [4.275, 0.0]], "keep_off": [1, 1]}
        figures["preview_polygon_ms"] = median_ms(
            lambda: client.post("/api/preview", json=drawn), 20
        )
        figures["preview_line_ms"] = median_ms(lambda: client.post("/api/preview", json=line), 20)

        def delete_then_undo() -> object:
            tag = client.get("/api/borders").headers["etag"]
            done = client.delete("/api/borders/a1f3c2d9", headers={"If-Match": tag})
            return client.post("/api/borders/undo", headers={"If-Match": done.headers["etag"]})

        figures["delete_and_undo_ms"] = median_ms(delete_then_undo, 5)

        def create_then_undo() -> object:
            tag = client.get("/api/borders").headers["etag"]
            done = client.post("/api/borders", json=drawn, headers={"If-Match": tag})
            return client.post("/api/borders/undo", headers={"If-Match": done.headers["etag"]})

        figures["create_and_undo_ms"] = median_ms(create_then_undo, 5)
        frame = np.full((480, 640, 3), 128, dtype=np.uint8)
        view = CameraView(0.0, frame, kinect_camera_info(), CameraMount(), Pose2D(1.0, 1.0, 1.57))
        layer = store.snapshot().layer
        figures["eyes_jpeg_ms"] = median_ms(lambda: eyes_jpeg(view, layer), 10)
        for name in ("live", "page"):
            (Path(tmp) / name).mkdir()
        figures.update(live_figures(Path(tmp) / "live"))
        figures.update(page_figures(Path(tmp) / "page"))
        store.close()
    for name, value in figures.items():
        print(f"{name:28s} {value:10.2f}")
    print(json.dumps({"bench": "web", "map": "aws_small_house 500x500", **figures}))


if __name__ == "__main__":
    main()
