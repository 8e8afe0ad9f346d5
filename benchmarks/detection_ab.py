"""The detector of another revision against this one, in one process (as ``sim_ab.py`` does
for the simulator): the steady way to measure a detector speed-up on a busy machine.

``--rev``'s package is imported beside ``virtual_borders`` as ``vb_old``
(:func:`sim_ab.old_package`). On the frames of ``bench_detection.py`` (the test generator's
seeds 10,000 .., with depth, intrinsics and mount) both detectors run with the same
configuration (``--config default`` or ``verified``), one pass each over the frames in turn
(which goes first alternates), ``--pairs`` times; before that, every frame's candidates must
be equal (exit 1 otherwise). Also one ``frame.max()`` pass per pair. CPU ms per frame of each
pass, and per pair the old / new ratio (> 1: the new one is faster) and new / frame.max rate.

Run: ``PYTHONPATH=src python benchmarks/detection_ab.py [--rev main] [--config verified]``.
The last line is one JSON object (medians over the pairs, the load average at start and end).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import cv2
import numpy as np

from virtual_borders.detection import DetectorConfig, LaserSpotDetector

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_detection import Frame, _load_generator
from sim_ab import old_package


def _pass_ms(run: Callable[[Frame], object], frames: Sequence[Frame]) -> float:
    start = time.process_time()
    for frame in frames:
        run(frame)
    return 1e3 * (time.process_time() - start) / len(frames)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="detection_ab.py", description=__doc__)
    parser.add_argument("--rev", default="main")
    parser.add_argument("--config", choices=("default", "verified"), default="verified")
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--pairs", type=int, default=7)
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    load_start = os.getloadavg()[0]
    sys.path.insert(0, str(old_package(args.rev)))
    old_det = importlib.import_module("vb_old.detection")
    verified = args.config == "verified"
    new = LaserSpotDetector(DetectorConfig.verified() if verified else DetectorConfig())
    old_cfg = old_det.DetectorConfig.verified() if verified else old_det.DetectorConfig()
    old = old_det.LaserSpotDetector(old_cfg)
    gen = _load_generator()
    frames = [gen.make_frame(seed) for seed in range(10_000, 10_000 + args.frames)]
    old_cam = old_det.kinect_camera_info()
    old_mount = old_det.CameraMount(
        **{f.name: getattr(gen.MOUNT, f.name) for f in dataclasses.fields(gen.MOUNT) if f.init}
    )

    def run_new(f: Frame) -> object:
        return new.candidates(f.bgr, f.depth, gen.CAMERA, mount=gen.MOUNT)

    def run_old(f: Frame) -> object:
        return old.candidates(f.bgr, f.depth, old_cam, mount=old_mount)

    def key(dets: object) -> list[tuple[float, ...]]:
        assert isinstance(dets, list)
        return [(d.u, d.v, d.value, d.area_px, d.circularity, d.depth_m or 0.0) for d in dets]

    mismatches = sum(key(run_new(f)) != key(run_old(f)) for f in frames)
    ms: dict[str, list[float]] = {"old": [], "new": [], "max": []}
    for pair in range(args.pairs):
        order = [("old", run_old), ("new", run_new)]
        for name, run in order if pair % 2 == 0 else order[::-1]:
            ms[name].append(_pass_ms(run, frames))
        ms["max"].append(_pass_ms(lambda f: f.bgr.max(), frames))
    speedup = [o / n for o, n in zip(ms["old"], ms["new"], strict=True)]
    to_max = [m / n for m, n in zip(ms["max"], ms["new"], strict=True)]
    old_to_max = [m / o for m, o in zip(ms["max"], ms["old"], strict=True)]
    for name, values in ms.items():
        print(f"{name:>4} ms/frame: " + " ".join(f"{v:.3f}" for v in values))
    print("old/new: " + " ".join(f"{v:.3f}" for v in speedup))
    result = {
        "config": args.config,
        "rev": args.rev,
        "frames": len(frames),
        "mismatches": mismatches,
        "ms_old": round(float(np.median(ms["old"])), 3),
        "ms_new": round(float(np.median(ms["new"])), 3),
        "fps_old": round(1e3 / float(np.median(ms["old"])), 1),
        "fps_new": round(1e3 / float(np.median(ms["new"])), 1),
        "ratio_old_new": round(float(np.median(speedup)), 3),
        "ratio_frame_max_new": round(float(np.median(to_max)), 3),
        "ratio_frame_max_old": round(float(np.median(old_to_max)), 3),
        "load_start": load_start,
        "load_end": os.getloadavg()[0],
    }
    print(json.dumps(result))
    return 1 if mismatches else 0


if __name__ == "__main__":
    sys.exit(main())
