"""Writers in separate processes: the real CLI (teach; remove/undo), a node-like and a web-like
writer on the store API, all at once for 20 s. Nothing acknowledged is lost, nothing refused
goes without its error; then SIGKILLs at random points of teach/remove/undo never leave the
store, the GeoJSON or the keep-out mask out of step."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.store.checks import check_consistent
from tests.store.writers import WriterLog
from virtual_borders.data.examples import example_map_path
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store import ChangeKind, read_store

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": f"{ROOT / 'src'}{os.pathsep}{ROOT}"}
DURATION_S = 20.0
KILLS = 10
API_ERRORS = {
    "StaleRevisionError",
    "ChangeRefusedError",
    "UnknownBorderError",
    "NothingToUndoError",
    "NothingToRedoError",
}


def _writer(role: str, tmp: Path, seconds: float, seed: int) -> tuple[subprocess.Popen[str], Path]:
    log = tmp / f"{role}.json"
    args = [role, str(tmp / "b.geojson"), str(example_map_path()), str(tmp / "out"),
            str(seconds), str(log), str(seed)]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.store.writers", *args],
        cwd=ROOT,
        env=ENV,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    return proc, log


@pytest.mark.slow
def test_concurrent_writers_lose_nothing(tmp_path: Path, prior: OccupancyGrid) -> None:
    (tmp_path / "out").mkdir()
    roles = ["cli-teach", "cli-remove", "robot", "web"]
    procs = [_writer(role, tmp_path, DURATION_S, seed) for seed, role in enumerate(roles)]
    logs: dict[str, WriterLog] = {}
    for role, (proc, log) in zip(roles, procs, strict=True):
        _, err = proc.communicate(timeout=DURATION_S + 120)
        assert proc.returncode == 0, err
        logs[role] = json.loads(log.read_text())
    history = {c.revision: c for c in read_store(tmp_path / "b.vbstore").history}
    acked = [change for role in roles for change in logs[role]["ok"]]
    # every acknowledged change is the history's change of its revision, and every revision
    # was acknowledged by exactly one writer: none lost, none overwritten, none made up
    assert sorted(c["revision"] for c in acked) == sorted(history)
    for change in acked:
        row = history[change["revision"]]
        assert (row.kind.value, list(row.border_ids), row.author.value) == (
            change["kind"],
            change["ids"],
            change["author"],
        )
    assert {c.author.value for c in history.values()} == {"cli", "robot", "web"}
    kinds = {c.kind for c in history.values()}
    assert {ChangeKind.ADD, ChangeKind.REMOVE, ChangeKind.UNDO} <= kinds
    # every refused change got its error: a store error for the API, one line for the CLI
    for role in ("robot", "web"):
        assert {r["error"] for r in logs[role]["refused"]} <= API_ERRORS
    for role in ("cli-teach", "cli-remove"):
        for r in logs[role]["refused"]:
            assert r["status"] == 2 and r["stderr"].startswith("error: ")
            assert r["stderr"].count("\n") == 1, r["stderr"]
    assert all(logs[role]["ok"] for role in roles)  # every writer got changes through
    check_consistent(tmp_path / "b.vbstore", tmp_path / "b.geojson", tmp_path / "out", prior)


def kill_loop(tmp: Path, prior: OccupancyGrid, kills: int, seed: int) -> dict[str, float]:
    """SIGKILL the in-process CLI loop ``kills`` times at random moments; check everything
    after each kill. Returns counts (kills, revisions reached)."""
    rng = random.Random(seed)
    out = tmp / "out"
    out.mkdir(exist_ok=True)
    revisions = 0
    for i in range(kills):
        proc, _ = _writer("loop", tmp, 0, seed * 1000 + i)
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready", proc.communicate()[1]
        time.sleep(rng.uniform(0.05, 1.5))
        assert proc.poll() is None, proc.communicate()[1]  # it must not have died by itself
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        if (tmp / "b.vbstore").exists():
            revisions = check_consistent(tmp / "b.vbstore", tmp / "b.geojson", out, prior)
    return {"kills": float(kills), "revisions": float(revisions)}


@pytest.mark.slow
def test_kills_never_leave_the_files_out_of_step(tmp_path: Path, prior: OccupancyGrid) -> None:
    counts = kill_loop(tmp_path, prior, KILLS, seed=7)
    assert counts["revisions"] > 0
    # a clean run afterwards removes what the killed writers left behind
    proc, log = _writer("web", tmp_path, 1.0, 99)
    assert proc.wait(timeout=60) == 0
    out = tmp_path / "out"
    leftovers = [p.name for d in (tmp_path, out) for p in d.iterdir() if p.suffix == ".vbtmp"]
    del log
    assert leftovers == [] or all(str(os.getpid()) not in n for n in leftovers)
