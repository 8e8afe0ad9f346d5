"""Fingerprint of the simulator's outcomes, to show that a speed-up changed nothing.

Prints one JSON object: the SHA-256 of the fast renderer's frames (colour and depth) on walks
through several scenarios, and the outcome of whole simulated teaching runs (Jaccard index,
teaching and total time, the taught borders' points and L*, a digest of the logged poses,
spots and commands). Two runs of this script on two versions of the code print the same
object exactly when the frames are bit-identical and the runs reproduce.

- ``frames``: scenarios lab-01, lab-06, lab-10 (sunlit patch, distractors), carpet, house and
  demo; 12 poses each (the first start pose turning and moving, the spot 1 m ahead and in a
  few frames out of view), the render rng seeded 0.
- ``runs``: single-user run 0 of lab-01 and lab-10 (the expert, ``single_user_specs``),
  multi-user user 0 on the carpet (a novice, ``multi_user_specs``) cut at 30 s simulated, and
  single-user run 0 of lab-03 with marker cards (the expert's card person, the card
  overlay and OpenCV's ArUco detector) cut at 40 s simulated.

Run: ``.venv/bin/python benchmarks/sim_fingerprint.py [--quick] > fp.json``; compare two
outputs with ``diff``. ``--quick``: frames and the two cut runs only.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math

import numpy as np

from virtual_borders.evaluation.experiments import multi_user_specs, single_user_specs
from virtual_borders.evaluation.runs import TaughtRun, teach
from virtual_borders.frames import Pose2D
from virtual_borders.sim import CameraConfig, RgbdRenderer, load_scenario
from virtual_borders.teaching.devices import DeviceKind

_SCENARIOS = ("lab-01", "lab-06", "lab-10", "carpet", "house", "demo")


def _digest(*arrays: object) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a)).tobytes())
    return h.hexdigest()[:16]


def frame_digests() -> dict[str, str]:
    """Each scenario's walk: one digest of all its colour and depth frames."""
    out: dict[str, str] = {}
    for name in _SCENARIOS:
        scenario = load_scenario(name)
        renderer = RgbdRenderer(scenario, CameraConfig())
        start = scenario.start_poses[0]
        rng = np.random.default_rng(0)
        h = hashlib.sha256()
        for k in range(12):
            pose = Pose2D(
                start.x + 0.03 * k * math.cos(start.yaw),
                start.y + 0.03 * k * math.sin(start.yaw),
                start.yaw + 0.21 * k,
            )
            if k == 5:
                pose = Pose2D(pose.x, pose.y, pose.yaw)  # the same pose again (scene reuse)
            reach = 1.0 if k % 4 else 4.0  # every fourth spot far off (out of view)
            spot = None if k == 7 else (pose.x + reach * math.cos(pose.yaw), pose.y)
            bgr, depth = renderer.render(pose, spot, rng)
            h.update(bgr.tobytes())
            h.update(depth.tobytes())
        out[name] = h.hexdigest()[:16]
    return out


def run_outcome(run: TaughtRun) -> dict[str, object]:
    """What a run produced, exactly (floats as repr)."""
    result = dataclasses.asdict(run.result)
    result.pop("wall_time_s")
    result.pop("parameters")
    log = run.log
    borders = [
        {
            "kind": b.kind.value,
            "points": _digest(b.points),
            "keep_off": repr(b.keep_off),
        }
        for b in run.session.layer.borders
    ]
    return {
        "result": {k: repr(v) for k, v in result.items()},
        "borders": borders,
        "log": _digest(log.times_s, log.poses, log.spots, log.commands),
        "states": _digest([s.value for s in log.states]),
        "steps": len(log.times_s),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="frames and the two cut runs only")
    args = parser.parse_args()
    runs: dict[str, object] = {}
    novice = dataclasses.replace(multi_user_specs()[0], max_duration_s=30.0)
    runs["carpet-novice-0-30s"] = run_outcome(teach(novice))
    (lab03,) = single_user_specs(runs=1, scenarios=["lab-03"])
    cards = dataclasses.replace(lab03, device=DeviceKind.MARKER, max_duration_s=40.0)
    runs["lab-03-marker-0-40s"] = run_outcome(teach(cards))
    if not args.quick:
        for spec in single_user_specs(runs=1):
            if spec.scenario in ("lab-01", "lab-10"):
                runs[f"{spec.scenario}-expert-{spec.run}"] = run_outcome(teach(spec))
    print(json.dumps({"frames": frame_digests(), "runs": runs}, indent=1, sort_keys=True))


if __name__ == "__main__":
    main()
