"""Where the default detector's time goes, stage by stage, in units of one ``frame.max()``.

On the frames of ``bench_detection.py`` (the test generator's seeds 10,000 .., each cold in
the cache, as a camera's frames are) four things are timed, one pass each over all frames in
turn, ``--passes`` times (the median per stage; CPU time of this process, one core):

- ``frame_max``: one plain ``frame.max()`` read (the unit);
- ``seed``: the seed pass alone (``kernels.seed_cells``: the band maxima, the bytes test and
  the HSV verdict in hot cells);
- ``kernel``: the whole compiled call of a frame (``kernels.frame_detections``: seed pass,
  regions, their stages and blobs, the depth filters, the ranking), with the detector's own
  parameters;
- ``detect``: ``LaserSpotDetector.detect`` with depth, intrinsics and mount (the kernel plus
  the Python around it: input checks, the output array, the detections made).

The same split for the bright frames (V above the detector's threshold over much of the
floor) and the others. Run: ``PYTHONPATH=src python benchmarks/bench_detection_stages.py``;
the last line is JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection import DetectorConfig, LaserSpotDetector, kernels

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_detection import Frame, _load_generator


def _pass_us(run: Callable[[Frame], object], frames: Sequence[Frame]) -> float:
    start = time.process_time()
    for frame in frames:
        run(frame)
    return 1e6 * (time.process_time() - start) / len(frames)


def _stages(frames: Sequence[Frame], passes: int) -> dict[str, float]:
    """Median microseconds per frame of each stage over ``passes`` rounds."""
    det = LaserSpotDetector(DetectorConfig())
    gen = sys.modules["laser_frames"]
    camera, mount = gen.CAMERA, gen.MOUNT
    p = det._params()
    ints, tables, divisors = p.frame_ints, p.frame_tables, p.frame_divisors
    floats, _ = det._floats(camera, mount)
    limits = (int(ints[2]), int(ints[3]), int(ints[4]))
    seed_tables = (tables[0:3], tables[3:5], divisors[0], divisors[1])

    def flat(f: Frame) -> np.ndarray[tuple[int, int], np.dtype[np.uint8]]:
        h, w = f.bgr.shape[:2]
        return f.bgr.reshape(h, w * 3)

    out = np.empty((256, len(kernels.DETECTION_FIELDS)))
    no_depth = np.zeros((1, 1), np.uint16)

    def depth_mode(f: Frame) -> tuple[npt.NDArray[np.generic[object]], int]:
        if f.depth is None:
            return no_depth, kernels.NO_DEPTH
        return f.depth, kernels.DEPTH_MM if f.depth.dtype == np.uint16 else kernels.DEPTH_M

    runs: dict[str, Callable[[Frame], object]] = {
        "frame_max": lambda f: f.bgr.max(),
        "seed": lambda f: kernels.seed_cells(
            flat(f), f.bgr.shape[1], int(ints[0]), limits, seed_tables
        ),
        "kernel": lambda f: kernels.frame_detections(
            flat(f), *depth_mode(f), ints, floats, tables, divisors, out
        ),
        "detect": lambda f: det.detect(f.bgr, f.depth, camera, mount=mount),
    }
    for run in runs.values():  # compile and warm up
        run(frames[0])
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(passes):
        for name, run in runs.items():
            times[name].append(_pass_us(run, frames))
    return {name: float(np.median(values)) for name, values in times.items()}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_detection_stages.py", description=__doc__)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--passes", type=int, default=7)
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    load_start = os.getloadavg()[0]
    gen = _load_generator()
    frames = [gen.make_frame(seed) for seed in range(10_000, 10_000 + args.frames)]
    groups = {
        "all": frames,
        "bright": [f for f in frames if "bright" in f.tags],
        "other": [f for f in frames if "bright" not in f.tags],
    }
    result: dict[str, object] = {"frames": len(frames), "passes": args.passes}
    for group, members in groups.items():
        if not members:
            continue
        us = _stages(members, args.passes)
        unit = us["frame_max"]
        print(
            f"{group} ({len(members)} frames): "
            + ", ".join(f"{k} {v:.1f} us = {v / unit:.2f}" for k, v in us.items())
        )
        result[group] = {k: round(v / unit, 3) for k, v in us.items()} | {
            "frame_max_us": round(unit, 1)
        }
    result["load_start"], result["load_end"] = load_start, os.getloadavg()[0]
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
