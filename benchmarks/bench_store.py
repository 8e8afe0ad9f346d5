"""The border store: cost of a change and of a read, and a kill loop of 100+ SIGKILLs.

Map: the bundled example room (160 x 120 cells of 5 cm). Figures:

* per change through the API (add, remove, undo) with and without the GeoJSON mirror, and
  the derived files written after it, median of N rounds;
* a cached ``snapshot()`` and a ``revision`` poll (what a watcher pays per poll);
* the kill loop: ``KILLS`` (default 100) SIGKILLs at random points of the CLI's teach, remove
  and undo handlers running in a child process; after each kill the store, its history, the
  GeoJSON and the keep-out mask on disk are checked (``tests/store/checks.py``); any violation
  stops the benchmark with the assertion.

Absolute times depend on the machine and its load (this one is shared); compare the ratios
within one run. Prints one line per figure, then one JSON object as the last line.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.store.conftest import square  # noqa: E402
from tests.store.test_concurrency import kill_loop  # noqa: E402

from virtual_borders.data.examples import example_map_path  # noqa: E402
from virtual_borders.maps.io import load_map  # noqa: E402
from virtual_borders.store import Author, BorderStore, open_geojson, write_derived  # noqa: E402

ROUNDS = 15


def _median_ms(run: Callable[[], object], rounds: int = ROUNDS) -> float:
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def _change_costs(tmp: Path, mirror: bool) -> dict[str, float]:
    prior = load_map(example_map_path())
    path = tmp / ("m.geojson" if mirror else "s.vbstore")
    store = open_geojson(path, prior) if mirror else BorderStore.open(path, prior)
    counter = [0]

    def add() -> None:
        counter[0] += 1
        x = 0.4 + 0.7 * (counter[0] % 7)
        border = square(f"b{counter[0]}", x, 2.0 + 0.7 * (counter[0] // 7 % 5))
        store.add(border, expected_revision=store.revision, author=Author.CLI)
        store.undo(expected_revision=store.revision, author=Author.CLI)  # keep the layer small

    out = tmp / ("out-m" if mirror else "out-s")
    figures = {
        "add_and_undo_ms": _median_ms(add),
        "derived_ms": _median_ms(
            lambda: (
                store.add(
                    square(f"d{time.perf_counter_ns()}", 1.0, 2.0),
                    expected_revision=store.revision,
                    author=Author.CLI,
                ),
                write_derived(store.snapshot(), out),
                store.undo(expected_revision=store.revision, author=Author.CLI),
            )
        ),
        "snapshot_cached_ms": _median_ms(store.snapshot, 200),
        "revision_poll_ms": _median_ms(lambda: store.revision, 200),
    }
    store.close()
    return figures


def main() -> None:
    kills = int(os.environ.get("KILLS", "100"))
    results: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        for mirror in (False, True):
            label = "with_mirror" if mirror else "store_only"
            figures = _change_costs(tmp, mirror)
            for key, value in figures.items():
                print(f"{label:12s} {key:20s} {value:8.2f} ms")
            results[label] = figures
    with tempfile.TemporaryDirectory() as tmp_name:
        start = time.perf_counter()
        counts = kill_loop(Path(tmp_name), load_map(example_map_path()), kills, seed=11)
        wall_s = time.perf_counter() - start
    print(f"kill loop: {kills} SIGKILLs, store reached revision {counts['revisions']:.0f}, "
          f"every check passed, {wall_s:.0f} s")  # fmt: skip
    results["kill_loop"] = {**counts, "violations": 0, "wall_s": wall_s}
    print(json.dumps(results))


if __name__ == "__main__":
    main()
