"""Speed of the web API on a real map: what the page's 1 s poll, a preview, an edit and the
live view cost.

Map: the AWS small house (500 x 500 cells of 5 cm) with the two borders of the browser test.
The live figures come from a real uvicorn server in a thread: a producer publishes at 15 Hz
(a camera's rate) for 3 s and a client reads the Server-Sent Events; ``live_events_per_s``
is what reached it, ``live_latency_ms`` the median from publication to receipt. Prints one
line per figure, then one JSON object as the last line.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from virtual_borders.borders import Border, BorderKind, save_borders
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.feedback import STATE_LED, TeachingState
from virtual_borders.maps.io import load_map
from virtual_borders.web import CameraView, LiveHub, LiveUpdate, WebConfig, WebStore, create_app
from virtual_borders.web.eyes import eyes_jpeg

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=".*httpx2.*")
    from starlette.testclient import TestClient

REPO = Path(__file__).resolve().parents[1]
HOUSE = REPO.parent / "shared" / "data" / "maps" / "aws_small_house" / "map.yaml"


def borders() -> list[Border]:
    table = np.array([[-8.225, -2.775], [-5.475, -2.775], [-5.475, -5.275], [-8.225, -5.275]])
    line = np.array([[-1.875, 2.875], [4.275, 2.875]])
    return [
        Border("a1f3c2d9", BorderKind.POLYGON, table, keep_off=(-7.725, -4.775), created_s=1.0),
        Border("7be04c15", BorderKind.SEPARATING, line, keep_off=(1.025, 4.475), created_s=2.0),
    ]


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(times)


def live_figures(store: WebStore) -> dict[str, float]:
    """Events per second and publication-to-receipt latency of ``GET /api/live``."""
    import socket
    import threading

    import httpx
    import uvicorn

    hub = LiveHub()
    app = create_app(store, WebConfig(), live=hub)
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    config = uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", lifespan="off")
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.01)
    published: dict[float, float] = {}
    stop = threading.Event()

    def produce() -> None:
        stamp = 0.0
        while not stop.is_set():
            stamp = round(stamp + 1 / 15, 3)  # the events carry 3 decimals
            published[stamp] = time.perf_counter()
            state = TeachingState.RECORD
            path = np.zeros((200, 2))
            hub.publish(LiveUpdate(stamp, state, STATE_LED[state], Pose2D(), path, None, path))
            time.sleep(1 / 15)

    latencies: list[float] = []
    producer = threading.Thread(target=produce, daemon=True)
    with httpx.stream("GET", f"http://127.0.0.1:{port}/api/live", timeout=10.0) as resp:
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
    server.should_exit = server.force_exit = True
    thread.join(timeout=5.0)
    return {
        "live_events_per_s": len(latencies) / elapsed,
        "live_latency_ms": statistics.median(latencies) if latencies else float("nan"),
    }


def main() -> None:
    prior = load_map(HOUSE)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "house.borders.geojson"
        save_borders(path, borders(), prior=prior)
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
        figures.update(live_figures(store))
        store.close()
    for name, value in figures.items():
        print(f"{name:28s} {value:10.2f}")
    print(json.dumps({"bench": "web", "map": "aws_small_house 500x500", **figures}))


if __name__ == "__main__":
    main()
