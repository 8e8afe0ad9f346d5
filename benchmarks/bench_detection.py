"""Frames per second of the laser-spot detector at 640 x 480 on one core.

Frames come from the test generator (tests/detection/laser_frames.py): ordinary frames with
and without a spot (all floors, exposures and distractors), and frames full of bright red
clutter (the worst case; ``fps_worst`` is the slowest of them, each measured on its own). Each
frame is detected with depth, intrinsics and the camera mount, as on the robot, by the fast
detector and by the straightforward whole-frame reference; the detections must be equal.
``--verified``: both with ``DetectorConfig.verified()`` (the loose candidate stage, the red
path and the verifier) instead of the default configuration.
Speeds are frames per CPU second of this (single-threaded) process. The last line is JSON:
``fps`` (ordinary frames), ``fps_reference``, ``ratio``, ``fps_worst`` (clutter), the ratios
the issue asks for, all from this one run on the same frames (``ratio``: fast / straightforward
whole-frame, goal >= 8; ``ratio_paper``: fast / the authors' published pipeline with the same
OpenCV calls, :mod:`virtual_borders.detection.baseline`, goal >= 5; ``ratio_frame_max``: fast /
one plain ``frame.max()`` read, goal >= 0.25; ``ratio_worst``: worst clutter frame, fast /
straightforward, goal >= 1.5), ``fps_verified`` (``DetectorConfig.verified()`` on the same
frames; in a ``--verified`` run the same as ``fps``), ``ratio_verified_paper`` (it over the
authors' pipeline), ``ratio_frame_max_paired`` (the same ratio as the median of 9 rounds
of one pass of each, back to back: steadier on a loaded machine), ``load_start`` /
``load_end`` (the 1-minute load average), plus the
split with / without a spot, by exposure (dim, normal, bright: a bright frame has V >= the
detector's V threshold over much of the floor, so that V's box mean is computed over the
whole frame) and with a search window.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Protocol

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection import (
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    SpotDetection,
)
from virtual_borders.detection.baseline import paper_detect

ROOT = Path(__file__).resolve().parents[1]
N_FRAMES = 200
N_CLUTTER = 5
MIN_SECONDS = 1.0
PAIRED_ROUNDS = 9


def _load_generator() -> ModuleType:
    path = ROOT / "tests" / "detection" / "laser_frames.py"
    spec = importlib.util.spec_from_file_location("laser_frames", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot load the frame generator at {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules["laser_frames"] = module
    spec.loader.exec_module(module)
    return module


class Frame(Protocol):
    """What the benchmark reads of a generated frame (tests/detection/laser_frames.py)."""

    bgr: npt.NDArray[np.uint8]
    depth: npt.NDArray[np.uint16] | None
    spot: tuple[float, float] | None
    tags: tuple[str, ...]


Detect = Callable[[Frame], SpotDetection | None]


def _fps(detect: Detect, frames: Sequence[Frame]) -> float:
    """Frames per CPU second of this process (one core: cv2.setNumThreads(1)) over repeated
    passes of ``frames``, at least MIN_SECONDS; CPU time, so that other processes on the
    machine do not count."""
    for frame in frames[:10]:
        detect(frame)
    done, start = 0, time.process_time()
    while True:
        for frame in frames:
            detect(frame)
        done += len(frames)
        elapsed = time.process_time() - start
        if elapsed >= MIN_SECONDS:
            return done / elapsed


def _paired_ratio(fast: Detect, floor: Detect, frames: Sequence[Frame], rounds: int) -> float:
    """The median over ``rounds`` of (frames/s of ``fast``) / (frames/s of ``floor``), each
    round one pass of each over ``frames`` back to back: on a loaded machine the two rates
    then see the same load, where rates measured seconds apart do not."""
    ratios = []
    for _ in range(rounds):
        start = time.process_time()
        for frame in frames:
            fast(frame)
        middle = time.process_time()
        for frame in frames:
            floor(frame)
        ratios.append((time.process_time() - middle) / (middle - start))
    return float(np.median(ratios))


def _none(_: object) -> None:
    return None


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bench_detection.py",
        description=(
            "Frames per CPU second of the laser-spot detector (640 x 480, one core) against "
            "the straightforward whole-frame reference, the authors' pipeline and one "
            "frame.max() read, on the test generator's frames; the detections of the fast "
            "and the reference detector must be equal (exit 1 otherwise). The last line is "
            "JSON: fps, fps_reference, ratio (goal >= 8), fps_paper, ratio_paper (goal >= 5), "
            "fps_frame_max, ratio_frame_max (goal >= 0.25; ratio_frame_max_paired: the median of "
            "rounds of one pass of each, back to back), fps_worst, fps_worst_reference, "
            "ratio_worst (goal >= 1.5), fps_verified and ratio_verified_paper (the verified "
            "path, its ratio to the authors' pipeline), the split by spot, exposure and "
            "search window, mismatches."
        ),
    )
    parser.add_argument(
        "--verified",
        action="store_true",
        help="measure DetectorConfig.verified() (candidate stage, red path, verifier) "
        "instead of the default configuration",
    )
    parser.add_argument(
        "--frames",
        type=int,
        default=N_FRAMES,
        metavar="N",
        help=f"ordinary frames (seeds 10000..10000+N-1; default {N_FRAMES})",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.frames < 1:
        raise SystemExit("--frames must be at least 1")
    config = DetectorConfig.verified() if args.verified else DetectorConfig()
    cv2.setNumThreads(1)
    load_start = os.getloadavg()[0]
    gen = _load_generator()
    camera, mount = gen.CAMERA, gen.MOUNT
    frames = [gen.make_frame(seed) for seed in range(10_000, 10_000 + args.frames)]
    clutter = [gen.clutter_frame(seed) for seed in range(N_CLUTTER)]
    fast, ref = LaserSpotDetector(config), ReferenceDetector(config)

    def run_fast(f: Frame) -> SpotDetection | None:
        return fast.detect(f.bgr, f.depth, camera, mount=mount)

    def run_ref(f: Frame) -> SpotDetection | None:
        return ref.detect(f.bgr, f.depth, camera, mount=mount)

    def run_window(f: Frame) -> SpotDetection | None:
        near = f.spot if f.spot is not None else (320.0, 240.0)
        return fast.detect(f.bgr, f.depth, camera, near=near, mount=mount)

    mismatches = sum(
        fast.candidates(f.bgr, f.depth, camera, mount=mount)
        != ref.candidates(f.bgr, f.depth, camera, mount=mount)
        for f in [*frames, *clutter]
    )
    with_spot = [f for f in frames if f.spot is not None]
    without = [f for f in frames if f.spot is None]
    figures = {
        "frames": len(frames),
        "fps": _fps(run_fast, frames),
        "fps_reference": _fps(run_ref, frames),
        "fps_with_spot": _fps(run_fast, with_spot),
        "fps_without_spot": _fps(run_fast, without),
        "fps_search_window": _fps(run_window, with_spot),
        **{
            f"fps_{exposure}": _fps(run_fast, [f for f in frames if exposure in f.tags])
            for exposure in ("dim", "normal", "bright")
        },
        "fps_worst": min(_fps(run_fast, [f]) for f in clutter),
        "fps_worst_reference": min(_fps(run_ref, [f]) for f in clutter),
        "clutter_frames": len(clutter),
        "clutter_candidates": min(
            len(fast.candidates(f.bgr, f.depth, camera, mount=mount)) for f in clutter
        ),
        "mismatches": mismatches,
    }
    figures["fps_paper"] = _fps(lambda f: _none(paper_detect(f.bgr)), frames)
    figures["fps_frame_max"] = _fps(lambda f: _none(f.bgr.max()), frames)
    if config.verify:
        figures["fps_verified"] = figures["fps"]
    else:  # the verified path on the same frames, in the same run
        verified = LaserSpotDetector(DetectorConfig.verified())
        figures["fps_verified"] = _fps(
            lambda f: verified.detect(f.bgr, f.depth, camera, mount=mount), frames
        )
    figures["ratio_verified_paper"] = figures["fps_verified"] / figures["fps_paper"]
    figures["ratio"] = figures["fps"] / figures["fps_reference"]
    figures["ratio_paper"] = figures["fps"] / figures["fps_paper"]
    figures["ratio_frame_max"] = figures["fps"] / figures["fps_frame_max"]
    figures["ratio_frame_max_paired"] = _paired_ratio(
        run_fast, lambda f: _none(f.bgr.max()), frames, PAIRED_ROUNDS
    )
    figures["ratio_worst"] = figures["fps_worst"] / figures["fps_worst_reference"]
    # the machine's 1-minute load average at the start and at the end (ratios are what
    # count; absolute figures drop under load)
    figures["load_start"], figures["load_end"] = load_start, os.getloadavg()[0]
    for key, value in figures.items():
        digits = 3 if key.startswith("ratio") else 1
        print(
            f"{key:>20}: {value:.{digits}f}" if isinstance(value, float) else f"{key:>20}: {value}"
        )
    name = "verified" if config.verify else "default"
    print(f"{'config':>20}: {name}")
    # ratios to 3 decimals (a goal of 0.25 must not read as 0.3), frames per second to 1
    rounded = {
        k: round(v, 3 if k.startswith("ratio") else 1) if isinstance(v, float) else v
        for k, v in figures.items()
    }
    print(json.dumps({"config": name, **rounded}))
    return 1 if mismatches else 0


if __name__ == "__main__":
    sys.exit(main())
