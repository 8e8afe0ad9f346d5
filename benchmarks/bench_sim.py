"""Speed of the simulator on one core: both RGB-D renderers at 640 x 480, a whole simulated
step, and a whole simulated teaching run.

- ``render``: frames per second of the fast renderer (``RgbdRenderer``, the simulator's), with
  its default exact floor and with ``FloorSampling.WARP`` (keys ``_warp``), and of the
  reference (``ReferenceRenderer``, today's numpy/OpenCV one) on the same walk (the
  robot turning 0.05 rad a frame, so every frame is a new view), measured in the same run,
  blocks of frames alternating between the two; the ratio of their rates, by the wall clock
  and by this process's CPU time (on a machine shared with other work the wall clock counts
  the time the process waited for a core; the CPU-time ratio is the steadier one).
- ``step``: render + detect + locate + follow + drive, steps per second.
- ``teach``: a whole teaching run (``evaluation.runs.teach``: person, camera, detector,
  follower, session, robot) in simulated seconds per wall second (the real-time factor),
  the share of its wall time spent rendering, the milliseconds per step (rendering and the
  rest), the real-time factor by CPU time, and the share of frames that reused the last
  frame's scene pass (the robot had not moved since); with region rendering (the teaching
  runs' default: only the pixels the session reads, ``Simulation(region_rendering=True)``)
  and the exact floor, with every frame rendered in full (keys ``teach_full_``, last), and
  with ``FloorSampling.WARP`` (keys ``teach_warp_``; region rendering, the scene pass in
  full); last the share of frames that needed the whole frame, the mean share of the pixels
  rendered and the ratio of the two real-time factors (keys ``teach_region_``). The
  renderer figures (``render``) are whole frames.

With ``--floor``, the floor drawn by one homography per frame (``floor``, issue 15's first
idea: the floor is a plane seen through the renderer's ideal pinhole, so pixel -> texture is
one 3x3 matrix per pose): ``cv2.warpPerspective`` (INTER_LINEAR, WARP_INVERSE_MAP, the
reference's constant border) over the rows that show floor, against the reference's
``cv2.remap`` of the precomputed floor points and the fast renderer's whole scene (walls,
classes, depth and floor), CPU ms per frame on the same walk, blocks alternating; and how far
the warped floor is from the reference's (mean and largest difference in DN, share of
differing values).

With ``--profile``, also where the CPU time goes (``profile``): per frame, each renderer
kernel and the Python around them (lab-01, carpet, house, the same walk); per step of the
teaching run, rendering, the simulated person, the teaching session (detector, locating,
follower, state machine), the robot and the rest (the loop, the simulation's bookkeeping).

Everything runs on one core: OpenCV with one thread, numba with one thread. The kernels are
compiled (or loaded from numba's cache) before timing. Prints one line per figure; the last
line is one JSON object. Absolute figures vary with the machine and its load; the ratios,
measured within one run, less so.

Run: ``.venv/bin/python benchmarks/bench_sim.py [--frames N] [--teach-s S] [--floor]
[--profile]``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Protocol

import cv2
import numba
import numpy as np
import numpy.typing as npt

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
from virtual_borders.sim.render import FloorSampling, RendererBase
from virtual_borders.sim.render.camera import floor_homography as camera_floor_homography
from virtual_borders.sim.render.region import RegionFrame
from virtual_borders.sim.scenario import Scenario
from virtual_borders.sim.world import World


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


def bench_render(name: str, frames: int, blocks: int = 4) -> dict[str, tuple[float, float]]:
    """Frames per second of the fast renderer (``exact``: the default floor sampling; ``warp``:
    ``FloorSampling.WARP``) and of the reference (``reference``) on a walk through ``name``,
    blocks of ``frames / blocks`` frames alternating (the best block of each): by the wall
    clock and by CPU time (less sensitive to other processes on a busy machine)."""
    scenario = load_scenario(name)
    exact = RgbdRenderer(scenario, CameraConfig())
    renderers: dict[str, RendererBase] = {
        "reference": ReferenceRenderer(exact.world, CameraConfig()),
        "exact": exact,
        "warp": RgbdRenderer(exact.world, CameraConfig(floor_sampling=FloorSampling.WARP)),
    }
    start = scenario.start_poses[0]
    poses = [Pose2D(start.x, start.y, start.yaw + 0.05 * k) for k in range(frames)]
    spot = (start.x + math.cos(start.yaw), start.y + math.sin(start.yaw))
    for renderer in renderers.values():
        _rate(renderer, poses[:3], spot)
    size = max(frames // blocks, 1)
    best = dict.fromkeys(renderers, (0.0, 0.0))
    for b in range(blocks):
        block = poses[b * size : (b + 1) * size]
        for label, renderer in renderers.items():
            wall, cpu = _rate(renderer, block, spot)
            best[label] = (max(best[label][0], wall), max(best[label][1], cpu))
    return best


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


@dataclass(frozen=True)
class TeachFigures:
    """One teaching run's figures (:func:`bench_teach`)."""

    simulated_s: float
    factor: float  # simulated s per wall s
    render_share: float  # of the wall time
    steps: int
    cpu_factor: float  # simulated s per CPU s
    reused: int  # frames whose scene pass was the last frame's
    full_frames: int  # frames rendered in full (all of them without region rendering)
    pixel_share: float  # mean share of a frame's pixels rendered


class _RenderTiming:
    """Wall time spent rendering and each frame's share of pixels rendered, by wrappers of
    ``RgbdRenderer.render``, ``begin`` and ``fill`` (:func:`_timed_rendering`)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.shares: list[float] = []
        self.last: RegionFrame | None = None  # the region frame begun last
        self.inside = False  # in render (whose begin and fill are its own)

    def frame_done(self) -> None:
        """The frame begun last has been read: count its share."""
        if self.last is not None:
            self.shares.append(self.last.rendered_px / self.last.depth.size)
            self.last = None


@contextmanager
def _timed_rendering(floor: FloorSampling) -> Iterator[_RenderTiming]:
    """The fast renderer with ``floor`` sampling by default, timed (see :class:`_RenderTiming`)."""
    timing = _RenderTiming()
    original, begin, fill = RgbdRenderer.render, RgbdRenderer.begin, RgbdRenderer.fill
    original_init = RgbdRenderer.__init__

    def init(
        self: RgbdRenderer, world: World | Scenario, config: CameraConfig | None = None
    ) -> None:
        original_init(self, world, config or CameraConfig(floor_sampling=floor))

    def timed(
        self: RgbdRenderer,
        true_pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        rng: np.random.Generator,
    ) -> tuple[np.typing.NDArray[np.uint8], np.typing.NDArray[np.uint16]]:
        t0 = time.perf_counter()
        timing.inside = True
        try:
            out = original(self, true_pose, spot_xy, rng)
        finally:
            timing.inside = False
        timing.seconds += time.perf_counter() - t0
        timing.shares.append(1.0)
        return out

    def timed_begin(
        self: RgbdRenderer,
        true_pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        rng: np.random.Generator,
    ) -> RegionFrame:
        if timing.inside:
            return begin(self, true_pose, spot_xy, rng)
        timing.frame_done()
        t0 = time.perf_counter()
        timing.last = begin(self, true_pose, spot_xy, rng)
        timing.seconds += time.perf_counter() - t0
        return timing.last

    def timed_fill(self: RgbdRenderer, frame: RegionFrame, rect: tuple[int, int, int, int]) -> None:
        t0 = time.perf_counter()
        fill(self, frame, rect)
        if not timing.inside:
            timing.seconds += time.perf_counter() - t0

    RgbdRenderer.__init__ = init  # type: ignore[method-assign]
    RgbdRenderer.render = timed  # type: ignore[method-assign]
    RgbdRenderer.begin = timed_begin  # type: ignore[method-assign]
    RgbdRenderer.fill = timed_fill  # type: ignore[method-assign]
    try:
        yield timing
    finally:
        RgbdRenderer.render = original  # type: ignore[method-assign]
        RgbdRenderer.begin = begin  # type: ignore[method-assign]
        RgbdRenderer.fill = fill  # type: ignore[method-assign]
        RgbdRenderer.__init__ = original_init  # type: ignore[method-assign]
    timing.frame_done()


def bench_teach(
    name: str, duration_s: float, floor: FloorSampling = FloorSampling.EXACT, region: bool = True
) -> TeachFigures:
    """A teaching run of ``name`` (at most ``duration_s`` simulated; the simulation's camera
    with ``floor`` sampling, the rest of its defaults; ``region``: region rendering, the
    teaching runs' default, else every frame in full): simulated seconds, the
    real-time factor (simulated s per wall s), the share of wall time spent rendering, the
    number of steps (camera frames), simulated s per s of CPU time, the number of frames
    whose scene pass was the last frame's (the robot had not moved: only the sensor pass and
    the spot were redone), the frames that were rendered in full and the mean share of the
    pixels rendered."""
    with _timed_rendering(floor):
        teach(RunSpec(name, max_duration_s=1.0), region_rendering=region)  # caches, kernels
    with _timed_rendering(floor) as timing:
        t0, c0 = time.perf_counter(), time.process_time()
        run = teach(RunSpec(name, max_duration_s=duration_s), region_rendering=region)
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
    simulated = run.result.total_time_s
    shares = timing.shares
    return TeachFigures(
        simulated,
        simulated / wall,
        timing.seconds / wall,
        len(run.log.times_s),
        simulated / max(cpu, 1e-9),
        run.simulation.renderer.scene_reuses,
        sum(s == 1.0 for s in shares),
        float(np.mean(shares)) if shares else 1.0,
    )


def floor_homography(renderer: RendererBase, pose: Pose2D) -> npt.NDArray[np.float64]:
    """The 3x3 map from pixel (u, v, 1) to floor texture (col, row, 1) at ``pose``: the
    camera's pixel -> floor homography (``render.camera.floor_homography``), moved into the
    map by the pose and into the texture by its affine."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    to_map = np.array([[c, -s, pose.x], [s, c, pose.y], [0.0, 0.0, 1.0]])
    tex = np.vstack([renderer.world.map_to_texture(), [0.0, 0.0, 1.0]])
    out: npt.NDArray[np.float64] = (
        tex @ to_map @ camera_floor_homography(renderer.info, renderer.mount)
    )
    return out


def _warped_floor(renderer: RendererBase, pose: Pose2D, first_row: int) -> npt.NDArray[np.uint8]:
    """The floor of rows ``first_row`` on by ``cv2.warpPerspective`` (rows above: zeros)."""
    info = renderer.info
    shift = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, float(first_row)], [0.0, 0.0, 1.0]])
    out = np.zeros((info.height, info.width, 3), np.uint8)
    cv2.warpPerspective(
        renderer.world.texture,
        floor_homography(renderer, pose) @ shift,
        (info.width, info.height - first_row),
        dst=out[first_row:],
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=(40, 40, 40),
    )
    return out


def bench_floor(name: str, frames: int, blocks: int = 4) -> dict[str, float]:
    """CPU ms per frame of the warped floor, the reference's remapped floor and the fast
    renderer's whole scene (the best block of each), and the warped floor's difference from
    the reference's (DN, over the rows warped) on ``name``'s walk."""
    scenario = load_scenario(name)
    fast = RgbdRenderer(scenario, CameraConfig())
    ref = ReferenceRenderer(fast.world, CameraConfig())
    start = scenario.start_poses[0]
    poses = [Pose2D(start.x, start.y, start.yaw + 0.05 * k) for k in range(frames)]
    rows = []  # each frame's first row with a floor pixel (the warp's best case)
    diffs: list[tuple[float, int, float]] = []
    for pose in poses:
        flags = fast._scene_for(pose).flags
        has_floor = np.flatnonzero((flags == 0).any(axis=1))
        rows.append(int(has_floor[0]) if has_floor.size else fast.info.height)
        warped, exact = _warped_floor(fast, pose, rows[-1]), ref._floor_image(pose)
        d = np.abs(warped[rows[-1] :].astype(np.int16) - exact[rows[-1] :])
        diffs.append((float(d.mean()), int(d.max(initial=0)), float((d > 0).mean())))
    size = max(frames // blocks, 1)
    best = {"warp": math.inf, "remap": math.inf, "scene": math.inf}
    for b in range(blocks):
        block = range(b * size, min((b + 1) * size, frames))
        jobs: dict[str, Callable[[int], object]] = {
            "warp": lambda k: _warped_floor(fast, poses[k], rows[k]),
            "remap": lambda k: ref._floor_image(poses[k]),
            "scene": lambda k: fast._scene_for(poses[k]),
        }
        for label, job in jobs.items():
            c0 = time.process_time()
            for k in block:
                job(k)
            best[label] = min(best[label], 1000 * (time.process_time() - c0) / len(block))
    arr = np.array(diffs)
    return {
        "warp_ms": best["warp"],
        "remap_ms": best["remap"],
        "scene_ms": best["scene"],
        "warp_rows": float(np.mean([fast.info.height - r for r in rows])),
        "warp_mean_dn": float(arr[:, 0].mean()),
        "warp_max_dn": float(arr[:, 1].max()),
        "warp_differing": float(arr[:, 2].mean()),
    }


def _print_floor(frames: int, figures: dict[str, float]) -> None:
    for name in ("lab-01", "carpet", "house"):
        f = bench_floor(name, frames)
        print(
            f"floor {name:8s} (CPU ms/frame): warpPerspective {f['warp_ms']:.2f} over "
            f"{f['warp_rows']:.0f} rows, the reference's remap {f['remap_ms']:.2f}, the fast "
            f"renderer's whole scene (walls, classes, depth, floor) {f['scene_ms']:.2f}; warped "
            f"against the reference: mean {f['warp_mean_dn']:.1e} DN, at most "
            f"{f['warp_max_dn']:.0f} DN, {100 * f['warp_differing']:.3f} % of the values"
        )
        figures.update({f"floor_{k}_{name}": round(v, 6) for k, v in f.items()})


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


def profile_render(
    name: str, frames: int, floor: FloorSampling = FloorSampling.EXACT
) -> dict[str, float]:
    """CPU ms per frame of each fast-renderer kernel and of the Python around them (with
    ``FloorSampling.WARP``: ``warp``, the warped floor)."""
    from virtual_borders.sim.render import kernels

    scenario = load_scenario(name)
    fast = RgbdRenderer(scenario, CameraConfig(floor_sampling=floor))
    start = scenario.start_poses[0]
    poses = [Pose2D(start.x, start.y, start.yaw + 0.05 * k) for k in range(frames)]
    spot = (start.x + math.cos(start.yaw), start.y + math.sin(start.yaw))
    _rate(fast, poses[:3], spot)
    names = [n for n in kernels.__all__ if n not in ("FLOOR", "NOTHING", "WALL", "compiled")]
    # first_floor_row is timed within "warp" (the warped floor: it and cv2.warpPerspective)
    targets: list[tuple[object, str, str]] = [
        (kernels, n, n) for n in names if n != "first_floor_row"
    ]
    if floor is FloorSampling.WARP:
        targets.append((RgbdRenderer, "_warp_floor", "warp"))
    with _cpu_timers(targets) as totals:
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
    targets: list[tuple[object, str, str]] = [  # (region rendering: begin, then fill)
        (RgbdRenderer, "begin", "render"),
        (RgbdRenderer, "fill", "render"),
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
        for floor, key in ((FloorSampling.EXACT, ""), (FloorSampling.WARP, "_warp")):
            parts = profile_render(name, frames, floor)
            print(f"profile render {name:8s} {floor.value} (CPU ms/frame): " + _joined(parts))
            figures.update(
                {f"profile_render{key}_ms_{k}_{name}": round(v, 3) for k, v in parts.items()}
            )
    parts = profile_teach("lab-01", teach_s)
    print("profile teach lab-01 (CPU ms/step): " + _joined(parts))
    figures.update({f"profile_teach_ms_{k}_lab-01": round(v, 3) for k, v in parts.items()})


def _report_teach(
    out: TeachFigures, floor: FloorSampling, key: str, figures: dict[str, float]
) -> None:
    simulated, factor, share, steps = out.simulated_s, out.factor, out.render_share, out.steps
    cpu_factor, reused = out.cpu_factor, out.reused
    step_ms = 1000 * simulated / factor / max(steps, 1)
    figures[f"teach{key}_simulated_s_lab-01"] = round(simulated, 1)
    figures[f"teach{key}_realtime_factor_lab-01"] = round(factor, 2)
    figures[f"teach{key}_render_share_lab-01"] = round(share, 3)
    figures[f"teach{key}_cpu_realtime_factor_lab-01"] = round(cpu_factor, 2)
    figures[f"teach{key}_scene_reused_share_lab-01"] = round(reused / max(steps, 1), 3)
    figures[f"teach{key}_step_ms_render_lab-01"] = round(step_ms * share, 2)
    figures[f"teach{key}_step_ms_other_lab-01"] = round(step_ms * (1 - share), 2)
    how = "region rendering" if key != "_full" else "every frame in full"
    print(
        f"teaching run lab-01 ({floor.value} floor, {how}): {simulated:.1f} s simulated at "
        f"{factor:.2f} x real time (rendering {100 * share:.0f}% of the wall time); per step "
        f"{step_ms:.2f} ms: rendering {step_ms * share:.2f} ms, the rest (person, detector, "
        f"session, robot) {step_ms * (1 - share):.2f} ms; by CPU time {cpu_factor:.2f} x real "
        f"time; {reused} of {steps} frames reused the last frame's scene (the robot stood "
        f"still); {out.full_frames} frames rendered in full, {100 * out.pixel_share:.1f}% of "
        "the pixels rendered on average"
    )


def _teach_pairs(teach_s: float, pairs: int = 2) -> tuple[TeachFigures, TeachFigures]:
    """The lab-01 teaching run with region rendering and with every frame in full,
    alternating, ``pairs`` times each: the faster run of each (by CPU time)."""
    region: list[TeachFigures] = []
    full: list[TeachFigures] = []
    for _ in range(pairs):
        region.append(bench_teach("lab-01", teach_s))
        full.append(bench_teach("lab-01", teach_s, region=False))
    return max(region, key=lambda f: f.cpu_factor), max(full, key=lambda f: f.cpu_factor)


def _report_regions(region: TeachFigures, full: TeachFigures, figures: dict[str, float]) -> None:
    """The region-rendering keys (after every other, last in the JSON line)."""
    _report_teach(full, FloorSampling.EXACT, "_full", figures)
    steps = max(region.steps, 1)
    figures["teach_region_full_frame_share_lab-01"] = round(region.full_frames / steps, 3)
    figures["teach_region_pixel_share_lab-01"] = round(region.pixel_share, 3)
    figures["teach_region_speedup_lab-01"] = round(region.factor / full.factor, 2)
    figures["teach_region_cpu_speedup_lab-01"] = round(region.cpu_factor / full.cpu_factor, 2)
    print(
        f"region rendering against every frame in full (lab-01, same run): "
        f"{region.factor / full.factor:.2f} x by the wall clock, "
        f"{region.cpu_factor / full.cpu_factor:.2f} x by CPU time; "
        f"{100 * region.full_frames / steps:.1f}% of the frames needed the whole frame"
    )


def _joined(parts: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.2f}" for k, v in parts.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=200, help="frames per figure")
    parser.add_argument("--teach-s", type=float, default=120.0, help="simulated s of teaching")
    parser.add_argument("--floor", action="store_true", help="the floor by one homography")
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
        rates = bench_render(name, args.frames)
        ref, ref_cpu = rates["reference"]
        figures[f"reference_fps_{name}"] = round(ref, 1)
        for label, key in (("exact", ""), ("warp", "_warp")):
            fast, fast_cpu = rates[label]
            figures[f"render_fps{key}_{name}"] = round(fast, 1)
            figures[f"render_speedup{key}_{name}"] = round(fast / ref, 2)
            figures[f"render_cpu_speedup{key}_{name}"] = round(fast_cpu / ref_cpu, 2)
            print(
                f"render 640x480 {name:8s}: fast ({label} floor) {fast:6.1f} frames/s "
                f"({1000 / fast:5.2f} ms), reference {ref:6.1f} frames/s ({1000 / ref:5.2f} ms): "
                f"{fast / ref:5.2f} x; by CPU time {fast_cpu:6.1f} against {ref_cpu:6.1f} "
                f"frames/s: {fast_cpu / ref_cpu:5.2f} x"
            )
    step_fps, detected = bench_step("carpet", args.frames)
    figures["step_fps_carpet"] = round(step_fps, 1)
    figures["detected_fraction_carpet"] = round(detected, 3)
    print(f"whole step (render+detect+locate+follow+drive) carpet: {step_fps:6.1f} steps/s")
    print(f"  spot detected in {100 * detected:.1f}% of the frames with the spot in view")
    region, full = _teach_pairs(args.teach_s)
    _report_teach(region, FloorSampling.EXACT, "", figures)
    _report_teach(
        bench_teach("lab-01", args.teach_s, FloorSampling.WARP),
        FloorSampling.WARP,
        "_warp",
        figures,
    )
    if args.floor:
        _print_floor(args.frames, figures)
    if args.profile:
        _print_profiles(args.frames, args.teach_s, figures)
    _report_regions(region, full, figures)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
