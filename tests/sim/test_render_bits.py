"""The simulator's speed-ups keep every bit: each shortcut against the computation it replaces.

- the sparse table of wall-distance minima gives each row's scan minimum, for every range;
- the floor's texture coordinates with the row's x hoisted equal the per-pixel ones;
- the camera's map position and the ray march's start in scalar arithmetic equal
  ``Pose2D``'s array arithmetic; a frame from a grid rotated against the map (the cast's own
  cosines) still renders;
- the robot's localisation error in scalar arithmetic equals the numpy formulation, draw for
  draw.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.control.command import VelocityCommand
from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.sim.render import CameraConfig, ReferenceRenderer, RgbdRenderer
from virtual_borders.sim.render.kernels import floor
from virtual_borders.sim.robot import DiffDriveRobot, RobotConfig
from virtual_borders.sim.world import World


def test_range_min_equals_the_scan() -> None:
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 64, 640):
        dist = rng.uniform(0.0, 5.0, n).astype(np.float32)
        dist[rng.random(n) < 0.2] = np.float32(1e6)  # bins with no wall
        table = floor._min_table(dist)
        for _ in range(300):
            lo = int(rng.integers(0, n))
            hi = int(rng.integers(lo, n))
            assert floor._range_min(table, lo, hi) == dist[lo : hi + 1].min()


def test_range_min_single_bins_and_whole_range() -> None:
    dist = np.array([3.0, 1.0, 2.0, 0.5, 4.0], dtype=np.float32)
    table = floor._min_table(dist)
    assert [float(floor._range_min(table, i, i)) for i in range(5)] == [3.0, 1.0, 2.0, 0.5, 4.0]
    assert floor._range_min(table, 0, 4) == np.float32(0.5)
    assert floor._range_min(table, 0, 2) == np.float32(1.0)
    assert floor._range_min(table, 4, 4) == np.float32(4.0)


def test_hoisted_row_coordinates_are_the_per_pixel_ones() -> None:
    fast = RgbdRenderer(room(), CameraConfig())
    assert fast._row_x  # the default camera has no roll: each floor row at one x
    thp = fast._pairs.shape[0] // fast._pairs_width
    w = fast.info.width
    for yaw in (0.0, 0.3, -2.1, math.pi / 2):
        pose = Pose2D(1.3, 0.7, yaw)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        to_map = np.array([[c, -s, pose.x], [s, c, pose.y], [0.0, 0.0, 1.0]])
        affine = (fast._tex_affine @ to_map).astype(np.float32).ravel()
        for v in (0, 100, 240, 479):
            out = [
                (np.empty(w, np.float32), np.empty(w, np.float32), np.empty(w, np.int32))
                for _ in range(2)
            ]
            fx, fy = fast._floor_x[v], fast._floor_y[v]
            floor._row_coords(fx, fy, affine, fast._pairs_width, thp, *out[0])
            floor._row_coords_x(fx[0], fy, affine, fast._pairs_width, thp, *out[1])
            for a, b in zip(out[0], out[1], strict=True):
                assert a.tobytes() == b.tobytes()


def test_camera_pose_in_scalars_is_transform_points() -> None:
    world = World(room())
    rng = np.random.default_rng(5)
    for _ in range(200):
        x, y, yaw = rng.uniform(-3.0, 3.0, 3)
        pose = Pose2D(float(x), float(y), float(yaw))
        mount_x, mount_y = rng.uniform(-0.3, 0.3, 2)
        ((x, y),) = pose.transform_points([[mount_x, mount_y]])
        assert world.camera_pose(pose, float(mount_x), float(mount_y)) == (float(x), float(y))


def test_cast_start_in_scalars_is_inverse_transform_points() -> None:
    """``_cast`` puts the ray origin into grid cells as ``inverse_transform_points`` does: the
    same distances as :meth:`World.cast`'s array path, on a grid rotated against the map."""
    scene = room()
    o = scene.prior.origin
    rotated = replace(scene, prior=OccupancyGrid(scene.prior.cells, 0.025, Pose2D(o.x, o.y, 0.2)))
    fast = RgbdRenderer(rotated, CameraConfig())
    grid = fast.world.scenario.prior
    angles = np.linspace(-math.pi, math.pi, 97)
    for origin in ((1.0, 1.0), (0.4, 1.9), (2.2, 0.6)):
        lx, ly = grid.origin.inverse_transform_points([origin])[0] / grid.resolution
        got = fast.cast(origin, angles)
        ang = angles - grid.origin.yaw
        out = np.empty(angles.shape)
        fast._k.cast_rays(
            float(lx + fast.world.pad),
            float(ly + fast.world.pad),
            np.cos(ang),
            np.sin(ang),
            1.0 / grid.resolution,
            fast.world.config.max_range_m,
            fast._occupied,
            fast._safe,
            fast._padded_width,
            out,
        )
        assert got.tobytes() == out.tobytes()
        assert np.isfinite(got).mean() > 0.9  # a closed room: the rays meet its walls


def test_rotated_grid_frame_matches_the_reference() -> None:
    """The fast renderer on a grid with a yaw (its own cosines for the cast) draws what the
    reference draws (the tolerances of test_sim_render_fast)."""
    scene = room()
    o = scene.prior.origin
    rotated = replace(scene, prior=OccupancyGrid(scene.prior.cells, 0.025, Pose2D(o.x, o.y, 0.1)))
    config = CameraConfig.ideal()
    fast = RgbdRenderer(rotated, config)
    ref = ReferenceRenderer(fast.world, config)
    pose = Pose2D(1.2, 1.0, 0.4)
    a, da = fast.render(pose, None, np.random.default_rng(0))
    b, db = ref.render(pose, None, np.random.default_rng(0))
    assert np.abs(a.astype(int) - b.astype(int)).mean() <= 0.01
    both = (da > 0) & (db > 0)
    assert np.abs(da[both].astype(int) - db[both].astype(int)).max() <= 1


class _NumpyError:
    """The robot's localisation error as numpy arithmetic (the formulation it replaced)."""

    def __init__(self, c: RobotConfig, rng: np.random.Generator) -> None:
        self.c, self.rng = c, rng
        self.drift = np.array(
            [c.drift_std_m, c.drift_std_m, c.drift_std_rad]
        ) * rng.standard_normal(3)

    def estimate(self, p: Pose2D) -> Pose2D:
        c = self.c
        jitter = np.array([c.noise_std_m, c.noise_std_m, c.noise_std_rad])
        if not (jitter.any() or self.drift.any()):
            return p
        err = self.drift + jitter * self.rng.standard_normal(3)
        return Pose2D(p.x + float(err[0]), p.y + float(err[1]), wrap_angle(p.yaw + float(err[2])))

    def update(self, dt_s: float) -> None:
        c = self.c
        decay = math.exp(-dt_s / c.drift_time_s)
        std = np.array([c.drift_std_m, c.drift_std_m, c.drift_std_rad])
        shock = std * math.sqrt(1.0 - decay * decay) * self.rng.standard_normal(3)
        self.drift = self.drift * decay + shock


def _bits(p: Pose2D) -> bytes:
    return np.array([p.x, p.y, p.yaw]).tobytes()


@pytest.mark.parametrize(
    "config",
    [
        RobotConfig(),
        RobotConfig(noise_std_m=0.0, noise_std_rad=0.0),
        RobotConfig.perfect_localisation(),
    ],
)
def test_localisation_error_in_scalars_is_the_numpy_one(config: RobotConfig) -> None:
    robot = DiffDriveRobot(Pose2D(0.0, 0.0, 0.0), None, config, np.random.default_rng(11))
    model = _NumpyError(config, np.random.default_rng(11))
    assert _bits(robot.estimated_pose) == _bits(model.estimate(robot.true_pose))
    for _ in range(300):
        robot.step(VelocityCommand(0.2, 0.4), 1.0 / 15.0)
        model.update(1.0 / 15.0)
        assert _bits(robot.estimated_pose) == _bits(model.estimate(robot.true_pose))
