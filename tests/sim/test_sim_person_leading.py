"""Leading the robot to a target it cannot see yet (person/leading.py), with the real
follower turning the robot after every dot shown."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.control import FollowerConfig, SpotFollower
from virtual_borders.control.follower import FollowMode
from virtual_borders.frames import Pose2D
from virtual_borders.sim.person.leading import can_turn, toward
from virtual_borders.sim.person.tuning import FloorTuning, LeadTuning
from virtual_borders.sim.person.view import Floor, relative
from virtual_borders.sim.scenario import Lighting, SunPatch

DT = 1.0 / 15.0


def _lead(
    floor: Floor, pose: Pose2D, target: tuple[float, float], seconds: float
) -> tuple[Pose2D, list[tuple[float, float] | None], list[float]]:
    """Show ``toward`` dots to a robot driven by the spot follower for ``seconds``: the
    final pose, every dot shown and every turn sign."""
    follower = SpotFollower(FollowerConfig())
    dots: list[tuple[float, float] | None] = []
    signs: list[float] = []
    sign = 0.0
    for k in range(round(seconds / DT)):
        dot, sign = toward(floor, pose, target, sign)
        dots.append(dot)
        signs.append(sign)
        base = None
        if dot is not None:
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            dx, dy = dot[0] - pose.x, dot[1] - pose.y
            base = (c * dx + s * dy, -s * dx + c * dy)
        cmd = follower.update(base, k * DT, FollowMode.FOLLOW)
        yaw = pose.yaw + cmd.angular_radps * DT
        pose = Pose2D(
            pose.x + cmd.linear_mps * DT * math.cos(yaw),
            pose.y + cmd.linear_mps * DT * math.sin(yaw),
            yaw,
        )
    return pose, dots, signs


def test_a_robot_facing_a_wall_is_turned_round_on_floor_it_sees() -> None:
    # lab-06 from start 3: the robot stands 0.6 m from the left wall, facing it, and the
    # border's start lies behind it; the dot used to go behind the wall and the robot never
    # turned. Now every dot is on the floor in its view and it faces the target in 6 s.
    floor = Floor(room())
    start = Pose2D(0.59, 1.34, -2.70)
    target = (1.4, 1.8)
    pose, dots, _ = _lead(floor, start, target, 6.0)
    for dot in dots:
        assert dot is not None
    assert all(floor.clearance_at(*d) >= 0.03 for d in dots if d is not None)
    assert abs(relative(target, pose)[1]) < 0.2
    assert math.dist((pose.x, pose.y), (start.x, start.y)) < 0.8  # no run into the wall


def test_a_robot_is_turned_the_long_way_round_when_the_short_way_is_sunlit() -> None:
    # sunlit floor (x, y in 1..2 m) on the robot's right, the target behind it on the
    # right: the person turns it to the left, the long way round, never into the sun
    sunny = replace(
        room(),
        lighting=Lighting(
            0.9, (SunPatch(np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]), 1.8),)
        ),
    )
    floor = Floor(sunny)
    start = Pose2D(1.5, 2.3, 0.0)
    target = (0.6, 2.0)
    pose, dots, signs = _lead(floor, start, target, 10.0)
    assert signs[0] == 1.0  # left: the short way (right) has only sunlit floor at hand
    assert not any(floor.sunlit([d])[0] for d in dots if d is not None)
    assert abs(relative(target, pose)[1]) < 0.3


def _can_turn_by_arrays(
    floor: Floor, robot: Pose2D, sign: float, span_rad: float, tuning: LeadTuning
) -> bool:
    """``can_turn`` as it was written with arrays (every heading and dot at once)."""
    steps = max(int(span_rad / tuning.turn_check_step_rad), 1)
    heads = robot.yaw + sign * np.linspace(0.0, span_rad, steps + 1)
    dots = np.array(tuning.turn_dots)
    angle = heads[:, None] + sign * dots[None, :, 0]
    xs = robot.x + dots[None, :, 1] * np.cos(angle)
    ys = robot.y + dots[None, :, 1] * np.sin(angle)
    ok = floor.usable(np.stack([xs.ravel(), ys.ravel()], axis=1)).reshape(xs.shape)
    return bool(np.all(np.any(ok, axis=1)))


@pytest.mark.parametrize("name", ["lab-01", "lab-10", "carpet"])
def test_the_scalar_turn_check_is_the_array_one(name: str) -> None:
    from virtual_borders.sim.scenario import load_scenario

    scenario = load_scenario(name)
    floor = Floor(scenario, tuning=FloorTuning(dot_margin_m=0.05))
    grid = scenario.prior
    rng = np.random.default_rng(5)
    lo = np.array([grid.origin.x, grid.origin.y])
    hi = lo + np.array([grid.width, grid.height]) * grid.resolution
    outcomes = set()
    for k in range(300):
        x, y = rng.uniform(lo, hi)
        robot = Pose2D(float(x), float(y), float(rng.uniform(-4, 4)))
        sign = 1.0 if k % 2 else -1.0
        span = 0.0 if k % 17 == 0 else float(rng.uniform(0.0, 2 * math.pi))
        tuning = LeadTuning() if k % 3 else LeadTuning(turn_check_step_rad=0.05)
        want = _can_turn_by_arrays(floor, robot, sign, span, tuning)
        assert can_turn(floor, robot, sign, span, tuning) is want
        outcomes.add(want)
    assert outcomes == {True, False}
