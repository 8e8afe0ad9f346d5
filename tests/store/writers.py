"""Writer processes for the store's concurrency and kill tests (run as ``python -m``).

``python -m tests.store.writers ROLE BORDERS MAP OUT SECONDS LOG SEED`` runs one writer for
SECONDS and writes LOG (JSON): ``ok`` (changes acknowledged: revision, kind, ids, author) and
``refused`` (the error class and message of every refused change). Roles: ``cli-teach`` and
``cli-remove`` run the real ``vborders`` commands as subprocesses; ``robot`` and ``web`` call
the store API like the node and the web page. ``loop`` runs the CLI's handlers in-process
(teach, remove, undo) forever after printing ``ready``: the kill tests SIGKILL it.
"""

from __future__ import annotations

import itertools
import json
import os
import random
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypedDict

import numpy as np

#: Slots for small squares: x, y of the lower-left corner, metres, in the example map.
SLOTS = [(0.4 + 0.7 * i, 2.0 + 0.7 * j) for i in range(7) for j in range(5)]
SIZE_M = 0.4
#: A CLI writer goes on this long past its time until one change of its was acknowledged, s.
EXTRA_S = 90.0
_CLI = "import sys; from virtual_borders.cli import main; sys.exit(main(sys.argv[1:]))"


class Acked(TypedDict):
    """A change a writer had acknowledged: its revision, kind, border ids and author."""

    revision: int
    kind: str
    ids: list[str]
    author: str


class Refused(TypedDict, total=False):
    """A refused change: the store error's class and message (API), or the CLI's exit status
    and stderr (``error`` is then ``"cli"``)."""

    error: str
    message: str
    status: int
    stderr: str


class WriterLog(TypedDict):
    """The LOG file of one writer."""

    ok: list[Acked]
    refused: list[Refused]


def square_path_csv(path: Path, x: float, y: float) -> tuple[float, float]:
    """A closed square path (t,x,y,yaw) at (x, y); returns L* (its centre)."""
    corners = [(x, y), (x + SIZE_M, y), (x + SIZE_M, y + SIZE_M), (x, y + SIZE_M), (x, y)]
    rows = ["t,x,y,yaw"]
    t = 0.0
    for (x0, y0), (x1, y1) in itertools.pairwise(corners):
        for s in np.linspace(0.0, 1.0, 8, endpoint=False):
            rows.append(f"{t:.2f},{x0 + s * (x1 - x0):.4f},{y0 + s * (y1 - y0):.4f},0")
            t += 0.1
    rows.append(f"{t:.2f},{x + 0.01:.4f},{y:.4f},0")
    path.write_text("\n".join(rows) + "\n")
    return x + SIZE_M / 2, y + SIZE_M / 2


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", _CLI, *args],
        capture_output=True,
        text=True,
        check=False,
    )


def _record_cli(proc: subprocess.CompletedProcess[str], refused: list[Refused]) -> str | None:
    """The JSON output of a CLI call that succeeded, else None (the refusal recorded)."""
    if proc.returncode == 0:
        return proc.stdout
    refused.append({"error": "cli", "status": proc.returncode, "stderr": proc.stderr})
    return None


def run_cli_teach(
    borders: str, map_yaml: str, out: str, until: float, rng: random.Random
) -> WriterLog:
    ok: list[Acked] = []
    refused: list[Refused] = []
    csv = Path(out) / f"path-{os.getpid()}.csv"
    n = 0
    while time.time() < until or (not ok and time.time() < until + EXTRA_S):
        x, y = rng.choice(SLOTS)
        kx, ky = square_path_csv(csv, x, y)
        border_id = f"cli-{n}"
        n += 1
        proc = _cli(
            "teach", "--map", map_yaml, "--path", str(csv), "--keep-off", str(kx), str(ky),
            "--out", out, "--borders", borders, "--id", border_id, "--json",
        )  # fmt: skip
        stdout = _record_cli(proc, refused)
        if stdout is not None:
            result = json.loads(stdout)
            ok.append({"revision": result["revision"], "kind": "add", "ids": [border_id],
                       "author": "cli"})  # fmt: skip
    return {"ok": ok, "refused": refused}


def run_cli_remove(
    borders: str, map_yaml: str, out: str, until: float, rng: random.Random
) -> WriterLog:
    ok: list[Acked] = []
    refused: list[Refused] = []
    while time.time() < until or (not ok and time.time() < until + EXTRA_S):
        listing = _cli("borders", "list", borders, "--json")
        ids = [row["id"] for row in json.loads(listing.stdout)["borders"]] if listing.stdout else []
        if rng.random() < 0.3 or not ids:
            proc = _cli("borders", "undo", borders, "--map", map_yaml, "--out", out, "--json")
        else:
            border_id = rng.choice(ids)
            proc = _cli(
                "borders", "remove", borders, border_id, "--map", map_yaml, "--out", out, "--json"
            )
        stdout = _record_cli(proc, refused)
        if stdout is not None:
            change = json.loads(stdout)["change"]
            ok.append({"revision": change["revision"], "kind": change["kind"],
                       "ids": change["borders"], "author": "cli"})  # fmt: skip
        time.sleep(rng.uniform(0.0, 0.3))
    return {"ok": ok, "refused": refused}


def run_api(role: str, borders: str, map_yaml: str, until: float, rng: random.Random) -> WriterLog:
    from tests.store.conftest import square
    from virtual_borders.maps.io import load_map
    from virtual_borders.store import Author, StoreError, open_geojson

    author = Author.ROBOT if role == "robot" else Author.WEB
    ok: list[Acked] = []
    refused: list[Refused] = []
    n = 0
    with open_geojson(borders, load_map(map_yaml)) as store:
        while time.time() < until or (not ok and time.time() < until + EXTRA_S):
            snap = store.snapshot()
            time.sleep(rng.uniform(0.0, 0.1))  # think time: others may change it meanwhile
            try:
                pick = rng.random()
                if role == "robot" and (pick < 0.6 or not snap.borders):
                    x, y = rng.choice(SLOTS)
                    n += 1
                    sq = square(f"{role}-{n}", x, y, SIZE_M)
                    change = store.add(sq, expected_revision=snap.revision, author=author)
                elif role == "robot":  # the pointer's "previous": remove the newest border
                    newest = snap.borders[-1].id
                    change = store.remove(newest, expected_revision=snap.revision, author=author)
                elif pick < 0.35 and snap.borders:
                    victim = rng.choice(snap.borders).id
                    change = store.remove(victim, expected_revision=snap.revision, author=author)
                elif pick < 0.55:
                    change = store.undo(expected_revision=snap.revision, author=author)
                elif pick < 0.7:
                    change = store.redo(expected_revision=snap.revision, author=author)
                elif snap.borders:
                    victim = rng.choice(snap.borders).id
                    change = store.rename(
                        victim, f"named by {role} {n}", expected_revision=snap.revision,
                        author=author,
                    )  # fmt: skip
                    n += 1
                else:
                    continue
            except StoreError as exc:
                refused.append({"error": type(exc).__name__, "message": str(exc)})
                continue
            ok.append({"revision": change.revision, "kind": change.kind.value,
                       "ids": list(change.border_ids), "author": author.value})  # fmt: skip
            time.sleep(rng.uniform(0.1, 0.8))
    return {"ok": ok, "refused": refused}


def _store_cli() -> Callable[[list[str]], int]:
    """The ``vborders`` entry point restricted to ``teach`` and ``borders`` (the same handlers
    and error handling, without importing every other command module)."""
    import argparse

    from virtual_borders.cli import borders_cmd, teach_cmd
    from virtual_borders.errors import VirtualBordersError

    parser = argparse.ArgumentParser(prog="vborders")
    commands = parser.add_subparsers()
    teach_cmd.register(commands)
    borders_cmd.register(commands)

    def run(argv: list[str]) -> int:
        args = parser.parse_args(argv)
        try:
            return int(args.handler(args))
        except VirtualBordersError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2

    return run


def run_loop(borders: str, map_yaml: str, out: str, rng: random.Random) -> None:
    """Teach, remove and undo through the CLI's own handlers, forever."""
    import contextlib
    import io

    from tests.store.conftest import square
    from virtual_borders.borders import BorderLayer
    from virtual_borders.maps.io import load_map
    from virtual_borders.store import write_derived

    main = _store_cli()
    # warm up (imports inside the handlers, first use of the rasteriser) so kills hit changes
    BorderLayer(load_map(map_yaml), [square("warm", *SLOTS[0])]).keepout_grid()
    del write_derived
    csv = Path(out) / f"path-{os.getpid()}.csv"
    print("ready", flush=True)
    n = 0
    while True:
        pick = rng.random()
        sink = io.StringIO()
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            if pick < 0.5:
                x, y = rng.choice(SLOTS)
                kx, ky = square_path_csv(csv, x, y)
                border_id = f"k{os.getpid()}-{n}"
                n += 1
                main(["teach", "--map", map_yaml, "--path", str(csv), "--keep-off", str(kx),
                      str(ky), "--out", out, "--borders", borders, "--id", border_id])  # fmt: skip
            elif pick < 0.75:
                main(["borders", "undo", borders, "--map", map_yaml, "--out", out])
            else:
                with contextlib.suppress(Exception):
                    doc = json.loads(Path(borders).read_text())
                    victim = rng.choice(doc["features"])["id"]
                    main(["borders", "remove", borders, victim, "--map", map_yaml, "--out", out])


def main_(argv: list[str]) -> int:
    role, borders, map_yaml, out, seconds, log, seed = argv
    rng = random.Random(int(seed))
    if role == "loop":
        run_loop(borders, map_yaml, out, rng)
        return 0
    until = time.time() + float(seconds)
    if role == "cli-teach":
        written = run_cli_teach(borders, map_yaml, out, until, rng)
    elif role == "cli-remove":
        written = run_cli_remove(borders, map_yaml, out, until, rng)
    else:
        written = run_api(role, borders, map_yaml, until, rng)
    Path(log).write_text(json.dumps(written))
    return 0


if __name__ == "__main__":
    sys.exit(main_(sys.argv[1:]))
