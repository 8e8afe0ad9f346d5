"""The simulator of another revision against this one, in one process: the steady way to
measure a speed-up on a busy machine (both versions see the same load at the same time).

A copy of ``--rev``'s package is exported with ``git archive`` and renamed ``vb_old`` (its
imports rewritten; kept in the temporary directory per commit, so that its numba cache
survives), then imported beside ``virtual_borders``:

- ``render``: both fast renderers on the same walk (the first start pose moving 4 mm and
  turning 0.05 rad a frame, the spot 1 m ahead), blocks of frames alternating (which goes
  first alternates too), the same render rng per block; the frames are compared byte for
  byte; CPU ms per frame and the old / new ratio of each pair of blocks (the first pair, a
  warm-up, left out);
- ``teach``: lab-01's teaching run (seed 0, ``--teach-s`` simulated), old and new in turn;
  CPU ms per 15 Hz step, the real-time factor by CPU time and the ratio per pair.

Run: ``.venv/bin/python benchmarks/sim_ab.py [--rev main] [--teach-pairs 3]``. The last line
is one JSON object.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import cv2
import numba
import numpy as np
import numpy.typing as npt

from virtual_borders.evaluation.runs import RunSpec, teach
from virtual_borders.frames import Pose2D
from virtual_borders.sim import CameraConfig, RgbdRenderer, load_scenario

_ROOT = Path(__file__).resolve().parents[1]


Frame = tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]]


def old_package(rev: str) -> Path:
    """The folder holding ``vb_old``, ``rev``'s ``virtual_borders`` renamed."""
    commit = subprocess.run(
        ["git", "rev-parse", rev], cwd=_ROOT, check=True, capture_output=True, text=True
    ).stdout.strip()
    home = Path(tempfile.gettempdir()) / f"vborders-ab-{commit[:12]}"
    if (home / "vb_old" / "__init__.py").exists():
        return home
    home.mkdir(parents=True, exist_ok=True)
    tar = subprocess.run(
        ["git", "archive", commit, "src/virtual_borders"],
        cwd=_ROOT,
        check=True,
        capture_output=True,
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(home)], input=tar, check=True)
    (home / "src" / "virtual_borders").rename(home / "vb_old")
    word = re.compile(r"\bvirtual_borders\b")
    for path in (home / "vb_old").rglob("*.py"):
        path.write_text(word.sub("vb_old", path.read_text()))
    return home


def _walk(name: str) -> tuple[list[tuple[float, float, float]], tuple[float, float]]:
    st = load_scenario(name).start_poses[0]
    c, s = math.cos(st.yaw), math.sin(st.yaw)
    walk = [(st.x + 0.004 * k * c, st.y + 0.004 * k * s, st.yaw + 0.05 * k) for k in range(40)]
    return walk, (st.x + c, st.y + s)


def ab_render(old: ModuleType, old_frames: ModuleType, name: str, blocks: int) -> dict[str, float]:
    """CPU ms per frame of both renderers on ``name``'s walk, the median old / new ratio of
    the block pairs and whether every frame was byte for byte the same."""
    new_r = RgbdRenderer(load_scenario(name), CameraConfig())
    old_r = old.RgbdRenderer(old.load_scenario(name), old.CameraConfig())
    walk, spot = _walk(name)
    times: dict[str, list[float]] = {"old": [], "new": []}
    same = True

    def run_old(block: int) -> list[Frame]:
        rng = np.random.default_rng(block)
        poses = [old_frames.Pose2D(*w) for w in walk]
        return [old_r.render(p, spot, rng) for p in poses]

    def run_new(block: int) -> list[Frame]:
        rng = np.random.default_rng(block)
        return [new_r.render(Pose2D(*w), spot, rng) for w in walk]

    both: list[tuple[str, Callable[[int], list[Frame]]]] = [("old", run_old), ("new", run_new)]
    for block in range(blocks):
        frames: dict[str, list[Frame]] = {}
        for label, run in both if block % 2 == 0 else both[::-1]:
            c0 = time.process_time()
            frames[label] = run(block)
            times[label].append(1000 * (time.process_time() - c0) / len(walk))
        same &= all(
            np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
            for a, b in zip(frames["old"], frames["new"], strict=True)
        )
    ratios = sorted(o / n for o, n in zip(times["old"][1:], times["new"][1:], strict=True))
    return {
        "old_ms": float(np.median(times["old"][1:])),
        "new_ms": float(np.median(times["new"][1:])),
        "ratio": ratios[len(ratios) // 2],
        "ratio_min": ratios[0],
        "ratio_max": ratios[-1],
        "identical": float(same),
    }


def ab_teach(runs: ModuleType, duration_s: float, pairs: int) -> dict[str, list[float]]:
    """CPU ms per step and the CPU real-time factor of lab-01's run, old and new in turn."""
    teach(RunSpec("lab-01", max_duration_s=1.0))
    runs.teach(runs.RunSpec("lab-01", max_duration_s=1.0))
    out: dict[str, list[float]] = {"old_ms": [], "new_ms": [], "old_rtf": [], "new_rtf": []}
    for _ in range(pairs):
        for label in ("old", "new"):
            c0 = time.process_time()
            if label == "old":
                run = runs.teach(runs.RunSpec("lab-01", max_duration_s=duration_s))
            else:
                run = teach(RunSpec("lab-01", max_duration_s=duration_s))
            cpu = time.process_time() - c0
            out[f"{label}_ms"].append(1000 * cpu / max(len(run.log.times_s), 1))
            out[f"{label}_rtf"].append(float(run.result.total_time_s) / max(cpu, 1e-9))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rev", default="main", help="the revision to compare with")
    parser.add_argument("--blocks", type=int, default=6, help="render blocks per renderer")
    parser.add_argument("--teach-s", type=float, default=30.0, help="simulated s per run")
    parser.add_argument("--teach-pairs", type=int, default=3, help="old/new teaching runs")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    numba.set_num_threads(1)
    sys.path.insert(0, str(old_package(args.rev)))
    old_sim = importlib.import_module("vb_old.sim")
    old_frames = importlib.import_module("vb_old.frames")
    old_runs = importlib.import_module("vb_old.evaluation.runs")
    figures: dict[str, float] = {}
    for name in ("lab-01", "carpet", "house"):
        r = ab_render(old_sim, old_frames, name, args.blocks)
        print(
            f"render {name:8s}: CPU ms/frame {args.rev} {r['old_ms']:.2f}, this {r['new_ms']:.2f}:"
            f" {r['ratio']:.3f} x (block pairs {r['ratio_min']:.3f}-{r['ratio_max']:.3f}),"
            f" frames {'identical' if r['identical'] else 'DIFFER'}"
        )
        figures.update({f"render_{k}_{name}": round(v, 3) for k, v in r.items()})
    t = ab_teach(old_runs, args.teach_s, args.teach_pairs)
    ratios = [o / n for o, n in zip(t["old_ms"], t["new_ms"], strict=True)] or [math.nan]
    print(
        f"teach lab-01 {args.teach_s:.0f} s: CPU ms/step {args.rev} "
        + " ".join(f"{v:.2f}" for v in t["old_ms"])
        + ", this "
        + " ".join(f"{v:.2f}" for v in t["new_ms"])
        + "; real-time factor by CPU "
        + " ".join(f"{v:.2f}" for v in t["old_rtf"])
        + " -> "
        + " ".join(f"{v:.2f}" for v in t["new_rtf"])
        + "; ratio per pair "
        + " ".join(f"{v:.3f}" for v in ratios)
    )
    figures["teach_ratio_median"] = round(float(np.median(ratios)), 3)
    figures.update({f"teach_{k}": round(float(np.median(v)), 3) for k, v in t.items()})
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
