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
- ``teach``: lab-01's teaching run (seed 0, ``--teach-s`` simulated; ``--teach-scenarios``
  for others), old and new in turn (which goes first alternates), each after a 1 s run of
  the same scenario in the same process (as an experiment's runs follow one another); CPU ms
  per 15 Hz step, of it rendering (``RgbdRenderer.render``, both timed) and the rest, and
  each part (the person, the session's detector call with its fixed-point filter, its
  locating of the spot, the rest of the session, the robot, the rest: loop, bookkeeping, a
  run's set-up and scoring), the real-time factor by CPU time with and without rendering,
  the ratios per pair, and the CPU ms of a run of no simulated time (set-up and scoring).

With ``--floor warp`` this side's renderer samples the floor that way (its
``CameraConfig.floor_sampling``, in the render blocks and the teaching runs), the other keeps
its default: the speed of a floor mode against ``--rev``'s default renderer, in one process.

Run: ``.venv/bin/python benchmarks/sim_ab.py [--rev main] [--teach-pairs 3] [--no-render]
[--floor exact|warp]``.
The last line is one JSON object.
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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Protocol

import cv2
import numba
import numpy as np
import numpy.typing as npt

from virtual_borders.evaluation.runs import RunSpec
from virtual_borders.frames import Pose2D
from virtual_borders.sim import CameraConfig, RgbdRenderer, load_scenario
from virtual_borders.sim.render import FloorSampling
from virtual_borders.sim.scenario import Scenario
from virtual_borders.sim.world import World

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


def ab_render(
    old: ModuleType,
    old_frames: ModuleType,
    name: str,
    blocks: int,
    floor: FloorSampling = FloorSampling.EXACT,
) -> dict[str, float]:
    """CPU ms per frame of both renderers on ``name``'s walk (this side's floor sampled as
    ``floor``), the median old / new ratio of the block pairs and whether every frame was
    byte for byte the same."""
    new_r = RgbdRenderer(load_scenario(name), CameraConfig(floor_sampling=floor))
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


class _Method(Protocol):
    def __call__(self, *args: object, **kwargs: object) -> object: ...


#: the parts of a step timed in ``ab_teach``: label, module (under the package), class, method
_PARTS = (
    ("render", "sim.render", "RgbdRenderer", "render"),
    ("person", "sim.person", "SimulatedPerson", "update"),
    ("session", "teaching.session", "TeachingSession", "process_frame"),
    ("detect", "teaching.session", "TeachingSession", "_pick"),
    ("locate", "teaching.session", "TeachingSession", "_locate"),
    ("robot", "sim.robot", "DiffDriveRobot", "step"),
)


def _timed(cls: type, attr: str, totals: dict[str, float], label: str) -> Callable[[], None]:
    """Make ``cls.attr`` add its CPU seconds to ``totals[label]``; returns the undo."""
    original: _Method = cls.__dict__[attr]

    def call(*args: object, **kwargs: object) -> object:
        c0 = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            totals[label] += time.process_time() - c0

    setattr(cls, attr, call)

    def undo() -> None:
        setattr(cls, attr, original)

    return undo


def _part_timers(package: str, totals: dict[str, float]) -> list[Callable[[], None]]:
    undo = []
    for label, module, cls, attr in _PARTS:
        owner = getattr(importlib.import_module(f"{package}.{module}"), cls)
        undo.append(_timed(owner, attr, totals, label))
    return undo


def _fixed_ms(runs: ModuleType, run_spec: type, scenario: str) -> float:
    """CPU ms of a run of no simulated time: what a run costs before and after its steps."""
    c0 = time.process_time()
    runs.teach(run_spec(scenario, max_duration_s=0.0))
    return 1000 * (time.process_time() - c0)


@contextmanager
def _floor_sampling(floor: FloorSampling) -> Iterator[None]:
    """While inside, this side's renderers made without a camera config sample the floor as
    ``floor`` (the simulation makes its renderer with the default config)."""
    original = RgbdRenderer.__init__

    def init(
        self: RgbdRenderer, world: World | Scenario, config: CameraConfig | None = None
    ) -> None:
        original(self, world, config or CameraConfig(floor_sampling=floor))

    RgbdRenderer.__init__ = init  # type: ignore[method-assign]
    try:
        yield
    finally:
        RgbdRenderer.__init__ = original  # type: ignore[method-assign]


def ab_teach(
    runs: ModuleType,
    scenario: str,
    duration_s: float,
    pairs: int,
    floor: FloorSampling = FloorSampling.EXACT,
) -> dict[str, list[float]]:
    """Per pair, old and new in turn (which goes first alternates): CPU ms per step of
    ``scenario``'s run (seed 0) in all, rendering and the rest, and of each part of
    ``_PARTS`` (``session_other``: the session less detecting and locating; ``other``: the
    loop, the simulation's bookkeeping, a run's set-up and scoring), the CPU real-time
    factor with and without rendering, and a run of no simulated time (CPU ms); this side's
    floor sampled as ``floor``."""
    with _floor_sampling(floor):
        return _ab_teach(runs, scenario, duration_s, pairs)


def _ab_teach(
    runs: ModuleType, scenario: str, duration_s: float, pairs: int
) -> dict[str, list[float]]:
    new_runs = importlib.import_module("virtual_borders.evaluation.runs")
    both = {"old": (runs, runs.RunSpec), "new": (new_runs, RunSpec)}
    for module, spec in both.values():
        module.teach(spec(scenario, max_duration_s=1.0))
    out: dict[str, list[float]] = {}
    totals = {w: dict.fromkeys([p[0] for p in _PARTS], 0.0) for w in both}
    undo = _part_timers("vb_old", totals["old"]) + _part_timers("virtual_borders", totals["new"])
    try:
        for pair in range(pairs):
            for label in ("old", "new") if pair % 2 == 0 else ("new", "old"):
                module, spec = both[label]
                parts = totals[label]
                for key in parts:
                    parts[key] = 0.0
                c0 = time.process_time()
                run = module.teach(spec(scenario, max_duration_s=duration_s))
                cpu = time.process_time() - c0
                steps = max(len(run.log.times_s), 1)
                simulated = float(run.result.total_time_s)
                rest = cpu - parts["render"]
                figures = {k: 1000 * v / steps for k, v in parts.items()}
                figures["session_other"] = figures["session"] - figures["detect"]
                figures["session_other"] -= figures["locate"]
                figures["other"] = 1000 * cpu / steps - sum(
                    figures[k] for k in ("render", "person", "session", "robot")
                )
                figures.update(
                    ms=1000 * cpu / steps,
                    rest_ms=1000 * rest / steps,
                    rtf=simulated / max(cpu, 1e-9),
                    rest_rtf=simulated / max(rest, 1e-9),
                    fixed_ms=_fixed_ms(module, spec, scenario),
                )
                for key, value in figures.items():
                    out.setdefault(f"{label}_{key}", []).append(value)
    finally:
        for u in undo:
            u()
    return out


def _print_teach(
    rev: str, scenario: str, teach_s: float, t: dict[str, list[float]], figures: dict[str, float]
) -> None:
    def joined(key: str) -> str:
        return " ".join(f"{v:.2f}" for v in t[key])

    def ratios(key: str) -> list[float]:
        return [o / n for o, n in zip(t[f"old_{key}"], t[f"new_{key}"], strict=True)] or [math.nan]

    every, rest = ratios("ms"), ratios("rest_ms")
    print(
        f"teach {scenario} {teach_s:.0f} s: CPU ms/step {rev} {joined('old_ms')}, this "
        f"{joined('new_ms')} (rendering {rev} {joined('old_render')}, this "
        f"{joined('new_render')}; the rest {rev} {joined('old_rest_ms')}, this "
        f"{joined('new_rest_ms')}); real-time factor by CPU {joined('old_rtf')} -> "
        f"{joined('new_rtf')}, without rendering {joined('old_rest_rtf')} -> "
        f"{joined('new_rest_rtf')}; ratio per pair "
        + " ".join(f"{v:.3f}" for v in every)
        + ", of the rest "
        + " ".join(f"{v:.3f}" for v in rest)
    )
    parts = ("render", "person", "detect", "locate", "session_other", "robot", "other")
    print(
        f"  CPU ms/step by part (medians) {rev} -> this: "
        + ", ".join(
            f"{k} {np.median(t[f'old_{k}']):.3f} -> {np.median(t[f'new_{k}']):.3f}" for k in parts
        )
        + f"; a run of 0 s: {np.median(t['old_fixed_ms']):.1f} -> "
        f"{np.median(t['new_fixed_ms']):.1f} ms"
    )
    tag = "teach" if scenario == "lab-01" else f"teach_{scenario}"
    figures[f"{tag}_ratio_median"] = round(float(np.median(every)), 3)
    figures[f"{tag}_rest_ratio_median"] = round(float(np.median(rest)), 3)
    figures.update({f"{tag}_{k}": round(float(np.median(v)), 3) for k, v in t.items()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rev", default="main", help="the revision to compare with")
    parser.add_argument("--blocks", type=int, default=6, help="render blocks per renderer")
    parser.add_argument("--teach-s", type=float, default=30.0, help="simulated s per run")
    parser.add_argument("--teach-pairs", type=int, default=3, help="old/new teaching runs")
    parser.add_argument(
        "--teach-scenarios", nargs="+", default=["lab-01"], help="scenarios of the teaching runs"
    )
    parser.add_argument("--no-render", action="store_true", help="the teaching runs only")
    parser.add_argument(
        "--floor",
        choices=[f.value for f in FloorSampling],
        default=FloorSampling.EXACT.value,
        help="this side's floor sampling",
    )
    args = parser.parse_args()
    floor = FloorSampling(args.floor)
    cv2.setNumThreads(1)
    numba.set_num_threads(1)
    sys.path.insert(0, str(old_package(args.rev)))
    old_sim = importlib.import_module("vb_old.sim")
    old_frames = importlib.import_module("vb_old.frames")
    old_runs = importlib.import_module("vb_old.evaluation.runs")
    figures: dict[str, float] = {}
    for name in () if args.no_render else ("lab-01", "carpet", "house"):
        r = ab_render(old_sim, old_frames, name, args.blocks, floor)
        print(
            f"render {name:8s}: CPU ms/frame {args.rev} {r['old_ms']:.2f}, this {r['new_ms']:.2f}:"
            f" {r['ratio']:.3f} x (block pairs {r['ratio_min']:.3f}-{r['ratio_max']:.3f}),"
            f" frames {'identical' if r['identical'] else 'DIFFER'}"
        )
        figures.update({f"render_{k}_{name}": round(v, 3) for k, v in r.items()})
    for scenario in args.teach_scenarios:
        t = ab_teach(old_runs, scenario, args.teach_s, args.teach_pairs, floor)
        _print_teach(args.rev, scenario, args.teach_s, t, figures)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
