"""The temporal rule with scripted frames: a robot drives (or stands) while a glint fixed to
the floor and a held, jittering pointer spot are in view; the frames are drawn from the
pinhole model, with the depth of the floor plane."""

from __future__ import annotations

import math

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from virtual_borders.detection import CameraMount, LaserSpotDetector, kinect_camera_info
from virtual_borders.detection.temporal import FixedPointFilter, TemporalConfig
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D

INFO = kinect_camera_info()
MOUNT = CameraMount(z_m=0.5, pitch_rad=0.5)
DETECTOR = LaserSpotDetector()
GLINT = (2.2, 0.35)  # map metres, on the floor
PERIOD_S = 0.1


def _floor_depth() -> npt.NDArray[np.float32]:
    u, v = np.meshgrid(np.arange(INFO.width, dtype=float), np.arange(INFO.height, dtype=float))
    rays = np.stack([(u - INFO.cx) / INFO.fx, (v - INFO.cy) / INFO.fy, np.ones_like(u)], -1)
    dz = (rays @ MOUNT.rotation_optical_to_base.T)[..., 2]
    with np.errstate(divide="ignore"):
        t = np.where(dz < -1e-6, -MOUNT.z_m / dz, 0.0)
    return np.where(t < 8.0, t, 0.0).astype(np.float32)


DEPTH = _floor_depth()


def _pixel(pose: Pose2D, xy: tuple[float, float]) -> tuple[int, int]:
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    dx, dy = xy[0] - pose.x, xy[1] - pose.y
    base = [c * dx + s * dy, -s * dx + c * dy, 0.0]
    uv = INFO.project(MOUNT.base_to_optical([base]))[0]
    return round(float(uv[0])), round(float(uv[1]))


def _frame(pose: Pose2D, spots: list[tuple[float, float]]) -> npt.NDArray[np.uint8]:
    img = np.full((INFO.height, INFO.width, 3), 90, np.uint8)
    for xy in spots:
        centre = _pixel(pose, xy)
        cv2.circle(img, centre, 4, (40, 30, 250), -1)
        cv2.circle(img, centre, 1, (255, 255, 255), -1)
    return img


def _run(
    poses: list[Pose2D], pointer: list[tuple[float, float]] | None, glint: bool
) -> list[tuple[bool, bool]]:
    """Per frame: (the pointer was chosen, the glint was among the kept candidates)."""
    filt = FixedPointFilter()
    out = []
    for k, pose in enumerate(poses):
        spots = ([pointer[k]] if pointer else []) + ([GLINT] if glint else [])
        found = DETECTOR.candidates(_frame(pose, spots), DEPTH, INFO, mount=MOUNT)
        kept = filt.filter(
            found, k * PERIOD_S, depth=DEPTH, camera_info=INFO, mount=MOUNT, pose=pose
        )
        glint_px = _pixel(pose, GLINT)
        is_glint = [math.hypot(d.u - glint_px[0], d.v - glint_px[1]) < 3 for d in kept]
        chosen_pointer = False
        if pointer and kept:
            px = _pixel(pose, pointer[k])
            chosen_pointer = any(math.hypot(d.u - px[0], d.v - px[1]) < 3 for d in kept)
        out.append((chosen_pointer, any(is_glint)))
    return out


def _driving(n: int) -> list[Pose2D]:
    return [Pose2D(0.03 * k, 0.0, 0.0) for k in range(n)]  # 0.3 m/s at 10 Hz


def _held_pointer(n: int, seed: int, still: bool = False) -> list[tuple[float, float]]:
    """A hand-held spot: tremor of ~1.5 cm (std) around a point that drifts (or not)."""
    rng = np.random.default_rng(seed)
    return [
        (
            1.9 + (0.0 if still else 0.01 * k) + float(rng.normal(0, 0.015)),
            -0.3 + float(rng.normal(0, 0.015)),
        )
        for k in range(n)
    ]


def test_a_glint_fixed_to_the_floor_is_refused_while_the_robot_drives() -> None:
    result = _run(_driving(40), None, glint=True)
    kept = [g for _, g in result]
    assert all(kept[:9])  # too early to tell
    assert not any(kept[15:])  # after >= 10 frames, >= 1 s and >= 0.25 m of driving


def test_the_held_pointer_is_never_dropped_next_to_a_glint() -> None:
    for seed, still in ((1, False), (2, True), (3, True)):
        result = _run(_driving(40), _held_pointer(40, seed, still), glint=True)
        assert all(p for p, _ in result), (seed, still)
        assert not any(g for _, g in result[15:])


def test_nothing_is_refused_while_the_robot_stands_still() -> None:
    poses = [Pose2D(0.0, 0.0, 0.0)] * 30
    assert all(g for _, g in _run(poses, None, glint=True))


def test_turning_in_place_reveals_a_fixed_point_too() -> None:
    poses = [Pose2D(0.0, 0.0, -0.03 * k) for k in range(30)]  # 0.3 rad/s, glint stays in view
    kept = [g for _, g in _run(poses, None, glint=True)]
    assert kept[0] and not any(kept[20:])


def test_disabled_keeps_everything_and_bad_configs_are_refused() -> None:
    filt = FixedPointFilter(TemporalConfig(enabled=False))
    found = DETECTOR.candidates(_frame(Pose2D(0, 0, 0), [GLINT]), DEPTH, INFO, mount=MOUNT)
    for k in range(30):
        pose = Pose2D(0.05 * k, 0, 0)
        kept = filt.filter(found, k * 0.1, depth=DEPTH, camera_info=INFO, mount=MOUNT, pose=pose)
        assert kept == found
    with pytest.raises(ConfigError, match="min_frames"):
        TemporalConfig(min_frames=1)
    with pytest.raises(ConfigError, match="max_step_m must exceed"):
        TemporalConfig(max_step_m=0.01)
    with pytest.raises(ConfigError, match="still_radius_m"):
        TemporalConfig(still_radius_m=-1.0)


def test_location_is_the_last_filter_calls_locate_spot_and_only_its() -> None:
    """What the teaching session reuses instead of locating its chosen spot again."""
    from virtual_borders.detection.depth import locate_spot

    filt = FixedPointFilter()
    pose = Pose2D(0.2, 0.1, 0.05)
    found = DETECTOR.candidates(_frame(pose, [(1.9, -0.3)]), DEPTH, INFO, mount=MOUNT)
    assert found
    filt.filter(found, 0.0, depth=DEPTH, camera_info=INFO, mount=MOUNT, pose=pose)
    for det in found:
        expected = locate_spot(det, DEPTH, INFO, MOUNT, pose)
        got = filt.location(det)
        assert expected is not None and got is not None
        assert np.array_equal(got.map, expected.map) and np.array_equal(got.base, expected.base)
    lost = Pose2D(float("nan"), 0.0, 0.0)  # a frame whose pose is lost locates nothing
    filt.filter(found, 0.1, depth=DEPTH, camera_info=INFO, mount=MOUNT, pose=lost)
    assert all(filt.location(det) is None for det in found)
    off = FixedPointFilter(TemporalConfig(enabled=False))
    off.filter(found, 0.0, depth=DEPTH, camera_info=INFO, mount=MOUNT, pose=pose)
    assert all(off.location(det) is None for det in found)
