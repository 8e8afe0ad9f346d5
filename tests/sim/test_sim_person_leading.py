"""Leading the robot to a target it cannot see yet (person/leading.py), with the real
follower turning the robot after every dot shown."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from tests.sim.helpers import room
from virtual_borders.control import FollowerConfig, SpotFollower
from virtual_borders.control.follower import FollowMode
from virtual_borders.frames import Pose2D
from virtual_borders.sim.person.leading import toward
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
