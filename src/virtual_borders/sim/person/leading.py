"""How a person shows the robot a target it cannot see yet: nearer, or by turning it first.

A target the robot sees is shown as it is. One in the direction of its view but too far, or
beyond a wall or sunlit floor, is shown nearer on the same bearing. Otherwise the robot has to
turn: a dot near it at the side of its view (inside the follower's stop distance) turns it on
the spot. The person turns it the shorter way round if a dot on floor is at hand all the way
round, else the longer way; when neither is (a wall on one side, sunlit floor on the other),
they first lead it straight on, out into the open, to turn it there. Map-frame metres, radians;
the candidate dots and thresholds are :class:`~virtual_borders.sim.person.tuning.LeadTuning`.
"""

from __future__ import annotations

import math

from virtual_borders.frames import Pose2D
from virtual_borders.sim.person.tuning import LeadTuning
from virtual_borders.sim.person.view import Floor, polar, relative

__all__ = ["can_turn", "toward"]

XY = tuple[float, float]
_DEFAULT = LeadTuning()


def toward(
    floor: Floor,
    robot: Pose2D,
    target: XY,
    turn_sign: float = 0.0,
    tuning: LeadTuning = _DEFAULT,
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
        drives = tuning.drives_m
        if xy is not None and (reach < drives or math.dist(xy, (robot.x, robot.y)) >= drives):
            return xy, 0.0
        # so near that the robot would not move (sunlit floor or a wall in the way): lead
        # it round, by the nearest direction in view with a dot far enough to drive to
        detour = _detour_spot(floor, robot, bearing, tuning)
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
        if can_turn(floor, robot, sign, span[sign], tuning):
            spot = _turning_spot(floor, robot, sign, tuning)
            if spot is not None:
                return spot, sign
    return _drive_out_spot(floor, robot, short, tuning), 0.0


def can_turn(
    floor: Floor, robot: Pose2D, sign: float, span_rad: float, tuning: LeadTuning = _DEFAULT
) -> bool:
    """Whether the robot can be turned on the spot by ``span_rad`` (rad) in direction
    ``sign`` with a dot on usable floor at the side of its view all the way round.

    The headings are ``np.linspace(0, span_rad, steps + 1)``'s (``k * (span_rad / steps)``,
    the last exactly ``span_rad``); each heading's dots are tried in order in scalar
    arithmetic (the operations of the array version, ``tests/sim/test_sim_person_leading.py``
    holds it to it), and the answer is known at the first heading with none usable."""
    steps = max(int(span_rad / tuning.turn_check_step_rad), 1)
    step = span_rad / steps
    x, y, yaw = robot.x, robot.y, robot.yaw
    dots = [(sign * b, r) for b, r in tuning.turn_dots]
    usable_at = floor.usable_at
    for k in range(steps + 1):
        head = yaw + sign * (span_rad if k == steps else k * step)
        for b, r in dots:
            angle = head + b
            if usable_at((x + r * math.cos(angle), y + r * math.sin(angle))):
                break
        else:
            return False
    return True


def _turning_spot(floor: Floor, robot: Pose2D, sign: float, tuning: LeadTuning) -> XY | None:
    """A dot near the robot at the ``sign`` side of its view (``tuning.turn_dots``)."""
    for b, r in tuning.turn_dots:
        xy = polar(robot, sign * b, r)
        if floor.sees(robot, xy):
            return xy
    return None


def _detour_spot(floor: Floor, robot: Pose2D, bearing_rad: float, tuning: LeadTuning) -> XY | None:
    """The dot in view at least ``drives_m`` away on usable floor whose bearing is nearest
    ``bearing_rad`` (the farther the better); None if there is none."""
    view, t = floor.view, tuning
    best: tuple[float, XY] | None = None
    for k in range(-t.detour_bearing_steps, t.detour_bearing_steps + 1):
        b = t.detour_bearing_step_rad * k
        for r in (*t.detour_reaches_m, t.drives_m):
            if not view.contains(r, b):
                continue
            xy = polar(robot, b, r)
            if floor.sees(robot, xy, t.detour_margin_m):
                cost = abs(b - bearing_rad) - t.detour_reach_bonus_rad_per_m * r
                if best is None or cost < best[0]:
                    best = (cost, xy)
                break
    return None if best is None else best[1]


def _drive_out_spot(floor: Floor, robot: Pose2D, side: float, tuning: LeadTuning) -> XY | None:
    """A far dot about straight ahead on usable floor, to lead the robot out into the open
    before turning it (a little towards ``side`` if there is a choice); None if none."""
    t = tuning
    best: tuple[float, XY] | None = None
    for b in t.drive_out_bearings_rad:
        for r in t.drive_out_reaches_m:
            xy = polar(robot, b, r)
            if floor.sees(robot, xy, t.detour_margin_m):
                off = abs(b - t.drive_out_side_rad * side)
                cost = -r + t.drive_out_bearing_cost_m_per_rad * off
                if best is None or cost < best[0]:
                    best = (cost, xy)
                break
    return None if best is None else best[1]
