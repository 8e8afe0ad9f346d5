"""Speed of the simulator on one core: both RGB-D renderers at 640 x 480, a whole simulated
step, and a whole simulated teaching run.

- ``render``: frames per second of the fast renderer (``RgbdRenderer``, the simulator's) and
  of the reference (``ReferenceRenderer``, today's numpy/OpenCV one) on the same walk (the
  robot turning 0.05 rad a frame, so every frame is a new view), measured in the same run,
  blocks of frames alternating between the two; the ratio of their rates, by the wall clock
  and by this process's CPU time (on a machine shared with other work the wall clock counts
  the time the process waited for a core; the CPU-time ratio is the steadier one).
- ``step``: render + detect + locate + follow + drive, steps per second.
- ``teach``: a whole teaching run (``evaluation.runs.teach``: person, camera, detector,
  follower, session, robot) in simulated seconds per wall second (the real-time factor),
  the share of its wall time spent rendering, the milliseconds per step (rendering and the
  rest), the real-time factor by CPU time, and the share of frames that reused the last
  frame's scene pass (the robot had not moved since).

With ``--profile``, also where the CPU time goes (``profile``): per frame, each renderer
kernel and the Python around them (lab-01, carpet, house, the same walk); per step of the
teaching run, rendering, the simulated person, the teaching session (detector, locating,
follower, state machine), the robot and the rest (the loop, the simulation's bookkeeping).

Everything runs on one core: OpenCV with one thread, numba with one thread. The kernels are
compiled (or loaded from numba's cache) before timing. Prints one line per figure; the last
line is one JSON object. Absolute figures vary with the machine and its load; the ratios,
measured within one run, less so.

Run: ``.venv/bin/python benchmarks/bench_sim.py [--frames N] [--teach-s S] [--profile]``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol

import cv2
import numba
import numpy as np

from virtual_borders.control import FollowMode, SpotFollower
from virtual_borders.detection import DetectorConfig, LaserSpotDetector, locate_spot
from virtual_borders.evaluation.runs import RunSpec, teach
from virtual_borders.frames import Pose2D
from virtual_borders.sim import (
    CameraConfig,
    ReferenceRenderer,
    RgbdRenderer,
    Simulation,
    load_scenario,
    warm_up_renderer,
)
from virtual_borders.sim.render import RendererBase


def _rate(
    renderer: RendererBase, poses: list[Pose2D], spot: tuple[float, float]
) -> tuple[float, float]:
    """Frames per wall second and per second of this process's CPU time."""
    rng = np.random.default_rng(0)
    t0, c0 = time.perf_counter(), time.process_time()
    for pose in poses:
        renderer.render(pose, spot, rng)  # type: ignore[attr-defined]
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return len(poses) / wall, len(poses) / max(cpu, 1e-9)


def bench_render(name: str, frames: int, blocks: int = 4) -> tuple[float, float, float, float]:
    """Frames per second of the fast and of the reference renderer on a walk through
    ``name``, blocks of ``frames / blocks`` frames alternating (the best block of each): by
    the wall clock, then by CPU time (less sensitive to other processes on a busy machine)."""
    scenario = load_scenario(name)
    fast = RgbdRenderer(scenario, CameraConfig())
    ref = ReferenceRenderer(fast.world, CameraConfig())
    start = scenario.start_poses[0]
    poses = [Pose2D(start.x, start.y, start.yaw + 0.05 * k) for k in range(frames)]
    spot = (start.x + math.cos(start.yaw), start.y + math.sin(start.yaw))
    for renderer in (fast, ref):
        _rate(renderer, poses[:3], spot)
    size = max(frames // blocks, 1)
    fast_fps, ref_fps, fast_cpu, ref_cpu = 0.0, 0.0, 0.0, 0.0
    for b in range(blocks):
        block = poses[b * size : (b + 1) * size]
        wall, cpu = _rate(ref, block, spot)
        ref_fps, ref_cpu = max(ref_fps, wall), max(ref_cpu, cpu)
        wall, cpu = _rate(fast, block, spot)
        fast_fps, fast_cpu = max(fast_fps, wall), max(fast_cpu, cpu)
    return fast_fps, ref_fps, fast_cpu, ref_cpu


def bench_step(name: str, frames: int) -> tuple[float, float]:
    """Steps per second of render + detect + locate + follow + drive, and the fraction of
    frames with the spot in the camera's view in which it was detected and located."""
    sim = Simulation(load_scenario(name), seed=0)
    detector = LaserSpotDetector(DetectorConfig())
    follower = SpotFollower()
    seen = visible = 0
    t0 = time.perf_counter()
    for _ in range(frames):
        frame = sim.sense()
        det = detector.detect(frame.bgr, frame.depth, frame.camera_info, mount=frame.mount)
        where = None
        if det is not None:
            loc = locate_spot(det, frame.depth, frame.camera_info, frame.mount, frame.pose)
            if loc is not None:
                where = (float(loc.base[0]), float(loc.base[1]))
        in_view = False
        if sim.spot is not None:
            p = sim.renderer.project_floor_point(sim.true_pose, sim.spot)
            in_view = p is not None and 4 <= p[0] < 636 and 4 <= p[1] < 476
        visible += in_view
        seen += in_view and where is not None
        sim.drive(follower.update(where, frame.stamp_s, FollowMode.FOLLOW))
    rate = frames / (time.perf_counter() - t0)
    return rate, seen / max(visible, 1)


def bench_teach(name: str, duration_s: float) -> tuple[float, float, float, int, float, int]:
    """A teaching run of ``name`` (at most ``duration_s`` simulated): simulated seconds, the
    real-time factor (simulated s per wall s), the share of wall time spent rendering, the
    number of steps (camera frames), simulated s per s of CPU time and the number of frames
    whose scene pass was the last frame's (the robot had not moved: only the sensor pass and
    the spot were redone)."""
    rendering, cpu = [0.0], [0.0]
    original = RgbdRenderer.render

    def timed(
        self: RgbdRenderer,
        true_pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        rng: np.random.Generator,
    ) -> tuple[np.typing.NDArray[np.uint8], np.typing.NDArray[np.uint16]]:
        t0 = time.perf_counter()
        out = original(self, true_pose, spot_xy, rng)
        rendering[0] += time.perf_counter() - t0
        return out

    teach(RunSpec(name, max_duration_s=1.0))  # load the scenario's caches and the kernels
    RgbdRenderer.render = timed  # type: ignore[method-assign]
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        run = teach(RunSpec(name, max_duration_s=duration_s))
        wall = time.perf_counter() - t0
        cpu[0] = time.process_time() - c0
    finally:
        RgbdRenderer.render = original  # type: ignore[method-assign]
    simulated = run.result.total_time_s
    steps = len(run.log.times_s)
    reused = run.simulation.renderer.scene_reuses
    return (
        simulated,
        simulated / wall,
        rendering[0] / wall,
        steps,
        simulated / max(cpu[0], 1e-9),
        reused,
    )


class _Fn(Protocol):
    def __call__(self, *args: object, **kwargs: object) -> object: ...


@contextmanager
def _cpu_timers(targets: list[tuple[object, str, str]]) -> Iterator[dict[str, float]]:
    """While inside, each ``(owner, attribute, label)`` callable adds its CPU seconds to
    ``totals[label]``; restored afterwards."""
    totals: dict[str, float] = {}
    saved: list[tuple[object, str, _Fn]] = [
        (owner, attr, owner.__dict__[attr]) for owner, attr, _ in targets
    ]

    def timed(fn: _Fn, label: str) -> _Fn:
        def call(*args: object, **kwargs: object) -> object:
            c0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                totals[label] = totals.get(label, 0.0) + time.process_time() - c0

        return call

    for (owner, attr, label), (_, _, fn) in zip(targets, saved, strict=True):
        setattr(owner, attr, timed(fn, label))
    try:
        yield totals
    finally:
        for owner, attr, fn in saved:
            setattr(owner, attr, fn)


def profile_render(name: str, frames: int) -> dict[str, float]:
    """CPU ms per frame of each fast-renderer kernel and of the Python around them."""
    from virtual_borders.sim.render import kernels

    scenario = load_scenario(name)
    fast = RgbdRenderer(scenario, CameraConfig())
    start = scenario.start_poses[0]
    poses = [Pose2D(start.x, start.y, start.yaw + 0.05 * k) for k in range(frames)]
    spot = (start.x + math.cos(start.yaw), start.y + math.sin(start.yaw))
    _rate(fast, poses[:3], spot)
    names = [n for n in kernels.__all__ if n not in ("FLOOR", "NOTHING", "WALL", "compiled")]
    with _cpu_timers([(kernels, n, n) for n in names]) as totals:
        c0 = time.process_time()
        _rate(fast, poses, spot)
        total = time.process_time() - c0
    out = {k: 1000 * v / frames for k, v in sorted(totals.items())}
    out["python"] = 1000 * (total - sum(totals.values())) / frames
    out["total"] = 1000 * total / frames
    return out


def profile_teach(name: str, duration_s: float) -> dict[str, float]:
    """CPU ms per step of a teaching run: rendering, person, session, robot, the rest."""
    from virtual_borders.sim.person import SimulatedPerson
    from virtual_borders.sim.robot import DiffDriveRobot
    from virtual_borders.teaching.session import TeachingSession

    teach(RunSpec(name, max_duration_s=1.0))
    targets: list[tuple[object, str, str]] = [
        (RgbdRenderer, "render", "render"),
        (SimulatedPerson, "update", "person"),
        (TeachingSession, "process_frame", "session"),
        (DiffDriveRobot, "step", "robot"),
    ]
    with _cpu_timers(targets) as totals:
        c0 = time.process_time()
        run = teach(RunSpec(name, max_duration_s=duration_s))
        total = time.process_time() - c0
    steps = max(len(run.log.times_s), 1)
    out = {k: 1000 * v / steps for k, v in totals.items()}
    out["rest"] = 1000 * (total - sum(totals.values())) / steps
    out["total"] = 1000 * total / steps
    return out


def _print_profiles(frames: int, teach_s: float, figures: dict[str, float]) -> None:
    for name in ("lab-01", "carpet", "house"):
        parts = profile_render(name, frames)
        print(f"profile render {name:8s} (CPU ms/frame): " + _joined(parts))
        figures.update({f"profile_render_ms_{k}_{name}": round(v, 3) for k, v in parts.items()})
    parts = profile_teach("lab-01", teach_s)
    print("profile teach lab-01 (CPU ms/step): " + _joined(parts))
    figures.update({f"profile_teach_ms_{k}_lab-01": round(v, 3) for k, v in parts.items()})


def _joined(parts: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.2f}" for k, v in parts.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=200, help="frames per figure")
    parser.add_argument("--teach-s", type=float, default=120.0, help="simulated s of teaching")
    parser.add_argument("--profile", action="store_true", help="where the CPU time goes")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    numba.set_num_threads(1)
    t0 = time.perf_counter()
    warm_up_renderer()
    print(f"renderer kernels compiled or loaded in {time.perf_counter() - t0:.1f} s")
    LaserSpotDetector().warm_up()
    figures: dict[str, float] = {}
    for name in ("lab-01", "carpet", "house"):
        fast, ref, fast_cpu, ref_cpu = bench_render(name, args.frames)
        figures[f"render_fps_{name}"] = round(fast, 1)
        figures[f"reference_fps_{name}"] = round(ref, 1)
        figures[f"render_speedup_{name}"] = round(fast / ref, 2)
        figures[f"render_cpu_speedup_{name}"] = round(fast_cpu / ref_cpu, 2)
        print(
            f"render 640x480 {name:8s}: fast {fast:6.1f} frames/s ({1000 / fast:5.2f} ms), "
            f"reference {ref:6.1f} frames/s ({1000 / ref:5.2f} ms): {fast / ref:5.2f} x; "
            f"by CPU time {fast_cpu:6.1f} against {ref_cpu:6.1f} frames/s: "
            f"{fast_cpu / ref_cpu:5.2f} x"
        )
    step_fps, detected = bench_step("carpet", args.frames)
    figures["step_fps_carpet"] = round(step_fps, 1)
    figures["detected_fraction_carpet"] = round(detected, 3)
    print(f"whole step (render+detect+locate+follow+drive) carpet: {step_fps:6.1f} steps/s")
    print(f"  spot detected in {100 * detected:.1f}% of the frames with the spot in view")
    simulated, factor, share, steps, cpu_factor, reused = bench_teach("lab-01", args.teach_s)
    step_ms = 1000 * simulated / factor / max(steps, 1)
    figures["teach_simulated_s_lab-01"] = round(simulated, 1)
    figures["teach_realtime_factor_lab-01"] = round(factor, 2)
    figures["teach_render_share_lab-01"] = round(share, 3)
    figures["teach_cpu_realtime_factor_lab-01"] = round(cpu_factor, 2)
    figures["teach_scene_reused_share_lab-01"] = round(reused / max(steps, 1), 3)
    figures["teach_step_ms_render_lab-01"] = round(step_ms * share, 2)
    figures["teach_step_ms_other_lab-01"] = round(step_ms * (1 - share), 2)
    print(
        f"teaching run lab-01: {simulated:.1f} s simulated at {factor:.2f} x real time "
        f"(rendering {100 * share:.0f}% of the wall time); per step {step_ms:.2f} ms: "
        f"rendering {step_ms * share:.2f} ms, the rest (person, detector, session, robot) "
        f"{step_ms * (1 - share):.2f} ms; by CPU time {cpu_factor:.2f} x real time; "
        f"{reused} of {steps} frames reused the last frame's scene (the robot stood still)"
    )
    if args.profile:
        _print_profiles(args.frames, args.teach_s, figures)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
