"""The fast renderer against the reference: the same frames over many poses and scenes.

Tolerances (the fast kernels repeat the reference's arithmetic, so almost every pixel is
identical; what can differ is the last bit of a rounding, e.g. the spot's Gaussian, whose
matrix inverse numpy computes by LU):
- colour: mean absolute difference <= 0.01 DN per channel, no pixel off by more than 2 DN;
- depth: within 1 mm wherever both frames have depth, and at most 0.01 % of the pixels a hole
  in one frame only;
- the spot: the detector finds it in both frames or in neither, within 0.1 px.

Both floor samplings of the fast renderer (``FloorSampling.EXACT``, the default, and
``WARP``, one homography per frame) are held to the same tolerances.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache

import numpy as np
import numpy.typing as npt
import pytest

from tests.sim.helpers import room
from virtual_borders.detection import LaserSpotDetector
from virtual_borders.detection.camera import CameraMount
from virtual_borders.frames import Pose2D
from virtual_borders.sim import load_scenario, scenario_names
from virtual_borders.sim.render import (
    CameraConfig,
    FloorSampling,
    ReferenceRenderer,
    RgbdRenderer,
    warm_up_renderer,
)
from virtual_borders.sim.render.camera import floor_homography
from virtual_borders.sim.scenario import Distractor, Scenario
from virtual_borders.sim.world import World

MEAN_DN = 0.01
MAX_DN = 2
DEPTH_MM = 1
HOLE_SHARE = 1e-4
SPOT_PX = 0.1

Frame = tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]]


def _led_room() -> Scenario:
    leds = (Distractor("standby_led", (2.0, 1.5), 0.01, 0.1),)
    return replace(room(appearance="wood"), distractors=leds)


EXACT, WARP = FloorSampling.EXACT, FloorSampling.WARP


@cache
def _pair(
    name: str, ideal: bool = False, floor: FloorSampling = EXACT
) -> tuple[RgbdRenderer, ReferenceRenderer]:
    scene = _led_room() if name == "led-room" else load_scenario(name)
    config = CameraConfig.ideal() if ideal else CameraConfig()
    config = replace(config, floor_sampling=floor)
    fast = RgbdRenderer(World(scene), config)
    return fast, ReferenceRenderer(fast.world, config)


def _poses(fast: RgbdRenderer, n: int, seed: int) -> list[Pose2D]:
    """The scene's start poses, then random free poses (0.3 m clear) with random headings."""
    scene = fast.world.scenario
    rng = np.random.default_rng(seed)
    free = np.argwhere(scene.prior.cells == 0)
    poses = list(scene.start_poses[: n // 2])
    while len(poses) < n:
        row, col = free[rng.integers(len(free))]
        x, y = (float(c) for c in scene.prior.cell_to_world([col, row]).ravel()[:2])
        if fast.world.clearance_at(x, y) >= 0.3:
            poses.append(Pose2D(x, y, float(rng.uniform(-math.pi, math.pi))))
    return poses


def _spot_ahead(pose: Pose2D, k: int) -> tuple[float, float] | None:
    """No spot every third frame, else a spot 0.7-2.5 m ahead, a little to the side."""
    if k % 3 == 2:
        return None
    ahead, side = 0.7 + 0.6 * (k % 4), 0.3 * math.sin(k)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return (pose.x + c * ahead - s * side, pose.y + s * ahead + c * side)


def _compare(fast: Frame, ref: Frame) -> None:
    diff = np.abs(fast[0].astype(np.int16) - ref[0].astype(np.int16))
    assert float(diff.mean()) <= MEAN_DN
    assert int(diff.max()) <= MAX_DN
    both = (fast[1] > 0) & (ref[1] > 0)
    assert int(np.abs(fast[1][both].astype(np.int32) - ref[1][both]).max(initial=0)) <= DEPTH_MM
    assert float(np.mean((fast[1] > 0) != (ref[1] > 0))) <= HOLE_SHARE


def _check_spot(fast: RgbdRenderer, f: Frame, r: Frame) -> None:
    detector = LaserSpotDetector()
    a = detector.detect(f[0], f[1], fast.info, mount=fast.mount)
    b = detector.detect(r[0], r[1], fast.info, mount=fast.mount)
    assert (a is None) == (b is None)
    if a is not None and b is not None:
        assert math.hypot(a.u - b.u, a.v - b.v) <= SPOT_PX


def _run(
    name: str,
    n_poses: int,
    *,
    ideal: bool = False,
    detect: bool = True,
    floor: FloorSampling = EXACT,
) -> int:
    fast, ref = _pair(name, ideal, floor)
    spots = 0
    for k, pose in enumerate(_poses(fast, n_poses, seed=len(name))):
        spot = _spot_ahead(pose, k)
        f = fast.render(pose, spot, np.random.default_rng(k))
        r = ref.render(pose, spot, np.random.default_rng(k))
        _compare(f, r)
        if detect and spot is not None:
            _check_spot(fast, f, r)
            spots += 1
    return spots


@pytest.mark.parametrize("floor", [EXACT, WARP])
@pytest.mark.parametrize("name", ["lab-01", "carpet", "led-room"])
def test_fast_frames_equal_the_reference(name: str, floor: FloorSampling) -> None:
    assert _run(name, 8, floor=floor) >= 5


@pytest.mark.parametrize("floor", [EXACT, WARP])
def test_fast_frames_equal_the_reference_without_noise(floor: FloorSampling) -> None:
    _run("lab-03", 6, ideal=True, detect=False, floor=floor)


@pytest.mark.slow
@pytest.mark.parametrize("floor", [EXACT, WARP])
@pytest.mark.parametrize("name", scenario_names())
def test_fast_frames_equal_the_reference_in_every_scenario(name: str, floor: FloorSampling) -> None:
    _run(name, 12, floor=floor)


def test_the_floor_homography_gives_each_pixels_floor_point() -> None:
    fast, _ = _pair("lab-01")
    for mount in (fast.mount, CameraMount(x_m=0.1, y_m=-0.05, z_m=0.7, pitch_rad=0.2)):
        rays = RgbdRenderer(fast.world, CameraConfig(mount=mount))._rays
        u, v = np.meshgrid(np.arange(fast.info.width), np.arange(fast.info.height))
        p = np.stack([u, v, np.ones(u.shape)], -1) @ floor_homography(fast.info, mount).T
        seen = ~rays.no_floor
        assert seen.any() and (mount is fast.mount or not seen.all())
        assert np.all(p[..., 2][seen] < 0) and np.all(p[..., 2][~seen] >= 0)
        xy = p[..., :2] / p[..., 2:]
        # the rays' floor points are float32: equal to their precision (metres)
        assert np.allclose(xy[seen], rays.floor_xy[seen], rtol=1e-6, atol=1e-6)


# the reference's depth of a pixel that sees no floor is inf (its noise inf - inf: NaN), a hole
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_warped_floor_leaves_rows_that_see_no_floor_to_the_exact_path() -> None:
    # pitched 0.15 rad down: the top rows of the image see above the horizon
    config = CameraConfig(mount=CameraMount(x_m=0.0, z_m=0.5, pitch_rad=0.15), floor_sampling=WARP)
    fast = RgbdRenderer(load_scenario("lab-01"), config)
    ref = ReferenceRenderer(fast.world, config)
    assert 0 < fast._warp_rows_from < fast.info.height
    for k, pose in enumerate(_poses(fast, 6, seed=5)):
        spot = _spot_ahead(pose, k)
        _compare(
            fast.render(pose, spot, np.random.default_rng(k)),
            ref.render(pose, spot, np.random.default_rng(k)),
        )


def test_warped_floor_rows_behind_the_walls_are_not_warped() -> None:
    fast, ref = _pair("lab-01", floor=WARP)
    free = fast.world.scenario.start_poses[0]
    near_wall = None
    for pose in _poses(fast, 40, seed=11):  # a pose facing a wall: its top rows show no floor
        scene = fast._scene_for(pose)
        if not (scene.flags[0] == 0).any():
            near_wall = pose
            break
    assert near_wall is not None, free
    calls: list[int] = []
    original = fast._warp_floor

    def spy(*args: object) -> int:
        calls.append(original(*args))  # type: ignore[arg-type]
        return calls[-1]

    fast._scene = None
    fast._warp_floor = spy  # type: ignore[method-assign,assignment]
    try:
        f = fast.render(near_wall, None, np.random.default_rng(1))
    finally:
        del fast._warp_floor
    flags = fast._scene_for(near_wall).flags
    first = int(np.flatnonzero((flags == 0).any(axis=1))[0])  # the first row with floor
    assert calls == [first] and 0 < first < fast.info.height
    _compare(f, ref.render(near_wall, None, np.random.default_rng(1)))


def test_noise_too_strong_for_an_int8_bank_still_equals_the_reference() -> None:
    # the fast renderer keeps its colour noise as int8 when it fits; std 60 DN does not fit
    config = CameraConfig(color_noise_std=60.0)
    fast = RgbdRenderer(load_scenario("carpet"), config)
    assert fast._noise_bank.dtype == np.int16
    ref = ReferenceRenderer(fast.world, config)
    for k, pose in enumerate(_poses(fast, 3, seed=4)):
        f = fast.render(pose, _spot_ahead(pose, k), np.random.default_rng(k))
        r = ref.render(pose, _spot_ahead(pose, k), np.random.default_rng(k))
        _compare(f, r)


def test_the_spot_is_where_the_reference_draws_it() -> None:
    fast, ref = _pair("led-room", ideal=True)
    pose = Pose2D(0.5, 1.5, 0.0)
    for spot in ((1.5, 1.5), (2.5, 1.2), (3.0, 1.9)):
        f = fast.render(pose, spot, np.random.default_rng(0))
        r = ref.render(pose, spot, np.random.default_rng(0))
        _compare(f, r)
        _check_spot(fast, f, r)


def test_the_ray_march_equals_world_cast() -> None:
    fast, _ = _pair("lab-01")
    rng = np.random.default_rng(3)
    for pose in _poses(fast, 6, seed=3):
        angles = rng.uniform(-math.pi, math.pi, 200)
        origin = (pose.x, pose.y)
        assert np.array_equal(fast.cast(origin, angles), fast.world.cast(origin, angles))


def test_a_still_robot_reuses_its_scene_and_gets_the_same_frames() -> None:
    fast, _ = _pair("carpet")
    fresh = RgbdRenderer(fast.world)
    a, b = _poses(fast, 2, seed=9)
    fast.render(a, None, np.random.default_rng(0))
    fast.render(b, None, np.random.default_rng(0))
    again = fast.render(b, (b.x + 1.0, b.y), np.random.default_rng(5))
    new = fresh.render(b, (b.x + 1.0, b.y), np.random.default_rng(5))
    assert np.array_equal(again[0], new[0]) and np.array_equal(again[1], new[1])
    other = fast.render(b, (b.x + 1.0, b.y), np.random.default_rng(6))
    assert not np.array_equal(other[0], again[0])  # the noise still changes


def test_warm_up_compiles_what_a_frame_uses() -> None:
    from virtual_borders.sim.render import kernels

    warm_up_renderer()
    names = ["cast_rays", "wall_bins", "scene_pass", "finish_pass", "laser_light", "splat"]
    names += ["redepth", "first_floor_row"]
    before = {n: len(getattr(kernels, n).signatures) for n in names}
    assert all(count >= 1 for count in before.values())
    for floor in FloorSampling:
        fast, _ = _pair("led-room", floor=floor)
        fast.render(Pose2D(0.5, 1.5, 0.0), (1.5, 1.5), np.random.default_rng(0))
    assert {n: len(getattr(kernels, n).signatures) for n in names} == before
