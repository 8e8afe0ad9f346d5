"""How a person shows the robot a target it cannot see yet: nearer, or by turning it first.

A target the robot sees is shown as it is. One in the direction of its view but too far, or
beyond a wall or sunlit floor, is shown nearer on the same bearing. Otherwise the robot has to
turn: a dot near it at the side of its view (inside the follower's stop distance) turns it on
the spot. The person turns it the shorter way round if a dot on floor is at hand all the way
round, else the longer way; when neither is (a wall on one side, sunlit floor on the other),
they first lead it straight on, out into the open, to turn it there. Map-frame metres, radians.
"""

from __future__ import annotations

import math

import numpy as np

from virtual_borders.frames import Pose2D
from virtual_borders.sim.person.view import Floor, polar, relative

__all__ = ["can_turn", "toward"]

XY = tuple[float, float]
#: (bearing rad, reach m) of the dots that turn the robot, in the order a person tries them:
#: 0.7 m out at 0.4 rad it turns and creeps forward (just past its stop distance); where a
#: wall leaves no floor for that, nearer and wider, inside the stop distance, it turns on
#: the spot.
_TURN_DOTS = ((0.4, 0.7), (0.4, 0.6), (0.55, 0.55), (0.45, 0.5), (0.35, 0.5), (0.25, 0.45))
#: A dot at least this far away makes the robot drive (its stop distance 0.6 m, and some).
_DRIVES_M = 0.8


def toward(
    floor: Floor, robot: Pose2D, target: XY, turn_sign: float = 0.0
) -> tuple[XY | None, float]:
    """The dot that brings the robot towards ``target``, and the way it turns it (+1 left,
    -1 right, 0 straight on); ``turn_sign`` keeps a turn already begun while it still works.
    (None, 0) when the robot sees no floor at all."""
    reach, bearing = relative(target, robot)
    view = floor.view
    if abs(bearing) <= view.half_angle_rad(min(reach, view.max_reach_m)):
        if floor.sees(robot, target):
            return target, 0.0
        xy = floor.along_ray(robot, bearing, reach)
        if xy is not None and (reach < _DRIVES_M or math.dist(xy, (robot.x, robot.y)) >= _DRIVES_M):
            return xy, 0.0
        # so near that the robot would not move (sunlit floor or a wall in the way): lead
        # it round, by the nearest direction in view with a dot far enough to drive to
        detour = _detour_spot(floor, robot, bearing)
        if detour is not None:
            return detour, 0.0
        if xy is not None:
            return xy, 0.0
    short = 1.0 if bearing >= 0 else -1.0
    # the turn ends once the target is in view
    span = {
        short: max(abs(bearing) - view.far_half_angle_rad, 0.0),
        -short: 2.0 * math.pi - abs(bearing) - view.far_half_angle_rad,
    }
    order = (turn_sign, -turn_sign) if turn_sign else (short, -short)
    for sign in order:
        if can_turn(floor, robot, sign, span[sign]):
            spot = _turning_spot(floor, robot, sign)
            if spot is not None:
                return spot, sign
    return _drive_out_spot(floor, robot, short), 0.0


def can_turn(floor: Floor, robot: Pose2D, sign: float, span_rad: float) -> bool:
    """Whether the robot can be turned on the spot by ``span_rad`` (rad) in direction
    ``sign`` with a dot on usable floor at the side of its view all the way round."""
    steps = max(int(span_rad / 0.15), 1)
    heads = robot.yaw + sign * np.linspace(0.0, span_rad, steps + 1)
    dots = np.array(_TURN_DOTS)
    angle = heads[:, None] + sign * dots[None, :, 0]
    xs = robot.x + dots[None, :, 1] * np.cos(angle)
    ys = robot.y + dots[None, :, 1] * np.sin(angle)
    ok = floor.usable(np.stack([xs.ravel(), ys.ravel()], axis=1)).reshape(xs.shape)
    return bool(np.all(np.any(ok, axis=1)))


def _turning_spot(floor: Floor, robot: Pose2D, sign: float) -> XY | None:
    """A dot near the robot at the ``sign`` side of its view (see ``_TURN_DOTS``)."""
    for b, r in _TURN_DOTS:
        xy = polar(robot, sign * b, r)
        if floor.sees(robot, xy):
            return xy
    return None


def _detour_spot(floor: Floor, robot: Pose2D, bearing_rad: float) -> XY | None:
    """The dot in view at least ``_DRIVES_M`` away on usable floor whose bearing is nearest
    ``bearing_rad`` (the farther the better); None if there is none."""
    view = floor.view
    best: tuple[float, XY] | None = None
    for k in range(-9, 10):
        b = 0.05 * k
        for r in (1.6, 1.4, 1.2, 1.0, _DRIVES_M):
            if not view.contains(r, b):
                continue
            xy = polar(robot, b, r)
            if floor.sees(robot, xy, 0.1):
                cost = abs(b - bearing_rad) - 0.1 * r
                if best is None or cost < best[0]:
                    best = (cost, xy)
                break
    return None if best is None else best[1]


def _drive_out_spot(floor: Floor, robot: Pose2D, side: float) -> XY | None:
    """A far dot about straight ahead on usable floor, to lead the robot out into the open
    before turning it (a little towards ``side`` if there is a choice); None if none."""
    best: tuple[float, XY] | None = None
    for b in (0.0, 0.1, -0.1, 0.2, -0.2, 0.3, -0.3):
        for r in (1.4, 1.2, 1.0, 0.8):
            xy = polar(robot, b, r)
            if floor.sees(robot, xy, 0.1):
                cost = -r + 0.3 * abs(b - 0.2 * side)
                if best is None or cost < best[0]:
                    best = (cost, xy)
                break
    return None if best is None else best[1]
