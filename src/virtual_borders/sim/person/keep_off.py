"""Keep Off: the person shows the robot which side of the border to keep off.

The robot only turns in Keep Off, so the person sweeps the dot round it from in front of it
to the border's keep-off point (the way round that has floor, no faster than the robot turns
after it), holds it there for ``keep_off_dwell_s`` and then makes ``next``. When the robot
stops turning short of the point (a wall leaves no floor to lead it round), any dot in its view
on the keep-off side will do; with none, the person sweeps the other way. After
``max_wait_s`` they make the code on the last such dot they showed (if the robot still sees
it), else where they are. Map-frame metres, radians, seconds; the thresholds are
:class:`~virtual_borders.sim.person.tuning.KeepOffTuning` (``profile.tuning.keep_off``).
"""

from __future__ import annotations

import math

import numpy as np

from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.sim.path import Polyline
from virtual_borders.sim.person.profile import PersonProfile
from virtual_borders.sim.person.view import Floor, polar
from virtual_borders.sim.person.watch import Patience
from virtual_borders.sim.scenario import GroundTruthBorder

__all__ = ["KeepOffGuide", "on_keep_off_side"]


def on_keep_off_side(border: GroundTruthBorder, path: Polyline, xy: tuple[float, float]) -> bool:
    """Whether ``xy`` is on the border's keep-off side (inside a polygon; on the keep-off
    point's side of the nearest segment of a separating curve)."""
    pts = border.points
    if border.closed:
        inside = False
        for i in range(len(pts)):
            (x1, y1), (x2, y2) = pts[i - 1], pts[i]
            if (y1 > xy[1]) != (y2 > xy[1]):
                cross_x = x1 + (xy[1] - y1) * (x2 - x1) / (y2 - y1)
                inside ^= bool(xy[0] < cross_x)
        return inside
    s_near = path.project(xy)
    k = int(np.searchsorted(path.cumulative, s_near, side="right")) - 1
    k = min(max(k, 0), len(pts) - 2)
    (ax, ay), (bx, by) = pts[k], pts[k + 1]
    kx, ky = border.keep_off

    def side(px: float, py: float) -> float:
        return float((bx - ax) * (py - ay) - (by - ay) * (px - ax))

    return bool(side(*xy) * side(kx, ky) > 0)


class KeepOffGuide:
    """The keep-off sweep for one border; :meth:`step` every frame while in Keep Off."""

    def __init__(self, profile: PersonProfile, floor: Floor, patience: Patience) -> None:
        self.profile = profile
        self.tuning = profile.tuning.keep_off
        self.floor = floor
        self.patience = patience
        self.border: GroundTruthBorder | None = None
        self.path: Polyline | None = None
        self._sweep: tuple[float, float] | None = None  # map angle (rad), distance (m)
        self._sign = 1.0
        self._since = self._mark = 0.0
        self._fixed: tuple[float, float] | None = None  # the settled-for keep-off dot
        self._good: tuple[float, float] | None = None  # the last dot shown there in view
        self._reached_s: float | None = None

    def begin(self, border: GroundTruthBorder, path: Polyline) -> None:
        """Keep Off has begun for ``border`` (the LED turned red)."""
        self.border, self.path = border, path
        self._sweep, self._reached_s = None, None

    def on_side(self, xy: tuple[float, float]) -> bool:
        """Whether ``xy`` is on the keep-off side of the current border."""
        assert self.border is not None and self.path is not None
        return on_keep_off_side(self.border, self.path, xy)

    def _target(self, robot: Pose2D) -> tuple[float, float]:
        """Where the dot should end up: the keep-off point (out of the sun if it lies in a
        sunlit patch); if that is nearer the robot than it sees, a dot as near as it sees in
        the same direction, or elsewhere in its view, well inside the keep-off side."""
        assert self.border is not None
        ko = (float(self.border.keep_off[0]), float(self.border.keep_off[1]))
        moved = self.floor.out_of_sun(ko)
        target = moved if self.on_side(moved) else ko
        near = self.floor.view.min_reach_m + self.tuning.near_margin_m
        if math.dist(target, (robot.x, robot.y)) >= near:
            return target
        bearing = math.atan2(target[1] - robot.y, target[0] - robot.x) - robot.yaw
        ahead = polar(robot, bearing, near)
        if self._inside_by(ahead) >= self.tuning.inset_m:
            return ahead
        return self._deep_spot(robot, target) or ahead

    def _inside_by(self, xy: tuple[float, float]) -> float:
        """How far (m) ``xy`` lies inside the keep-off side (negative: outside it)."""
        assert self.path is not None
        s = self.path.project(xy)
        depth = math.dist(xy, self.path.point_at(s))
        return depth if self.on_side(xy) else -depth

    def _deep_spot(self, robot: Pose2D, target: tuple[float, float]) -> tuple[float, float] | None:
        """The dot in the robot's view at least ``inset_m`` inside the keep-off side that
        is nearest ``target``; None if there is none."""
        t = self.tuning
        best: tuple[float, tuple[float, float]] | None = None
        for k in range(-t.deep_bearing_steps, t.deep_bearing_steps + 1):
            for j in range(t.deep_reach_steps):
                reach = self.floor.view.min_reach_m + t.deep_reach_step_m * j
                xy = polar(robot, t.deep_bearing_step_rad * k, reach)
                if self._inside_by(xy) < t.inset_m or not self.floor.sees(robot, xy):
                    continue
                cost = math.dist(xy, target)
                if best is None or cost < best[0]:
                    best = (cost, xy)
        return None if best is None else best[1]

    def step(
        self, now_s: float, robot: Pose2D, dt: float, still_since_s: float
    ) -> tuple[tuple[float, float], bool]:
        """The dot to show at ``now_s``, and whether to make ``next`` now."""
        p, t = self.profile, self.tuning
        kx, ky = self._target(robot)
        bearing = math.atan2(ky - robot.y, kx - robot.x)
        reach = min(math.dist((robot.x, robot.y), (kx, ky)), t.sweep_max_reach_m)
        if self._sweep is None:
            self._sweep = (robot.yaw, t.sweep_start_reach_m)
            self._sign = self._direction(robot, bearing)
            self._since = self._mark = now_s
            self._fixed, self._good = None, None
        if self._fixed is not None:
            spot, there = self._fixed, True
        else:
            spot = self._sweep_spot(robot, bearing, reach, dt)
            angle, dist = self._sweep
            aligned = abs(wrap_angle(bearing - angle)) < t.arrived_rad
            there = aligned and abs(reach - dist) < t.arrived_m
        if self.floor.sees(robot, spot) and self.on_side(spot):
            self._good = spot
        if not there and now_s - max(still_since_s, self._mark) >= p.stuck_after_s:
            # the robot has stopped turning after the dot: settle for the keep-off side
            self._mark = now_s
            self._fixed = self.side_spot(robot)
            if self._fixed is None:
                self._sign = -self._sign
            else:
                spot, there = self._fixed, True
        if not there and now_s - self._since >= p.max_wait_s:
            good = self._good
            self._fixed = good if good is not None and self.floor.sees(robot, good) else spot
            spot, there = self._fixed, True
        if not there:
            return spot, False
        if self._reached_s is None:
            self._reached_s = now_s
        return spot, now_s - self._reached_s >= p.keep_off_dwell_s

    def _direction(self, robot: Pose2D, bearing: float) -> float:
        """+1 (counter-clockwise) or -1: the way round from the robot's heading to
        ``bearing`` (rad, map) with the least wall in the way of a dot ``direction_reach_m``
        out (ties: the shorter way)."""
        t = self.tuning
        r = t.direction_reach_m
        best: tuple[int, float, float] | None = None
        for sign in (1.0, -1.0):
            span = (sign * (bearing - robot.yaw)) % (2.0 * math.pi)
            steps = max(int(span / t.direction_step_rad), 1)
            angles = robot.yaw + sign * span * np.arange(steps + 1) / steps
            pts = np.stack([robot.x + r * np.cos(angles), robot.y + r * np.sin(angles)], 1)
            blocked = int(np.count_nonzero(~self.floor.usable(pts, t.direction_margin_m)))
            if best is None or (blocked, span) < best[:2]:
                best = (blocked, span, sign)
        assert best is not None
        return best[2]

    def _sweep_spot(
        self, robot: Pose2D, bearing: float, reach: float, dt: float
    ) -> tuple[float, float]:
        """The sweep's next dot towards ``bearing`` (rad, map) and ``reach`` (m): never
        further round than the robot's view, on the floor."""
        assert self._sweep is not None
        t = self.tuning
        angle, dist = self._sweep
        left = (self._sign * (bearing - angle)) % (2.0 * math.pi)
        if left > 2.0 * math.pi - t.just_past_rad:  # just past it
            left = 0.0
        angle += self._sign * min(left, self.profile.sweep_rate_radps * dt)
        # never sweep faster than the robot turns after the dot: keep it in the camera's view
        limit = self.floor.view.far_half_angle_rad - t.view_edge_margin_rad
        angle = robot.yaw + max(-limit, min(limit, wrap_angle(angle - robot.yaw)))
        rate = t.reach_rate_mps
        dist += max(-rate * dt, min(rate * dt, reach - dist))
        angle, dist = self._on_floor(robot, angle, dist)
        self._sweep = (angle, dist)
        return robot.x + dist * math.cos(angle), robot.y + dist * math.sin(angle)

    def _on_floor(self, robot: Pose2D, angle: float, dist: float) -> tuple[float, float]:
        """(angle rad map, reach m) of a dot the robot sees: ``angle`` with a shorter reach,
        or (by a wall) the nearest direction in view that has floor."""
        view, n = self.floor.view, self.tuning.floor_directions
        span = view.far_half_angle_rad - self.tuning.view_edge_margin_rad
        offsets = sorted(
            (k * span / float(n) for k in range(-n, n + 1)),
            key=lambda o: abs(wrap_angle(angle - (robot.yaw + o))),
        )
        for candidate in (angle, *(robot.yaw + o for o in offsets)):
            xy = self.floor.along_ray(robot, wrap_angle(candidate - robot.yaw), dist)
            if xy is not None:
                return candidate, math.dist(xy, (robot.x, robot.y))
        return angle, dist

    def side_spot(self, robot: Pose2D) -> tuple[float, float] | None:
        """The dot in the robot's view on the keep-off side nearest the middle of the view
        (and about ``side_preferred_reach_m`` out), away from dots it ignored before; None if
        there is none."""
        t = self.tuning
        best: tuple[float, tuple[float, float]] | None = None
        for k in range(-t.side_bearing_steps, t.side_bearing_steps + 1):
            offset = t.side_bearing_step_rad * k
            for j in range(t.side_reach_steps):
                reach = t.side_min_reach_m + t.side_reach_step_m * j
                xy = polar(robot, offset, reach)
                if not self.floor.sees(robot, xy, t.side_margin_m) or not self.on_side(xy):
                    continue
                if self.patience.is_blind(xy):
                    continue
                far = abs(reach - t.side_preferred_reach_m)
                cost = abs(offset) + t.side_reach_cost_rad_per_m * far
                if best is None or cost < best[0]:
                    best = (cost, xy)
        return None if best is None else best[1]
