"""Leading the robot along one border: the approach in Start, the recording, the finish.

**Approach** (Start). A person knows the robot stops short of the dot by about its stop
distance: they first lead it to a point a little behind the border's first point, on the
border's extension, then point ahead along the first edge so that it drives onto the start and
lines up; once it stands within ``start_tolerance_m`` of it they make ``next``.

**Record.** They aim at the border point ``lead_m`` ahead of the robot's closest point (with
a personal lateral ``bias_m``, hesitations and the odd lost dot), all the way round a
polygon. At a corner they keep aiming straight on until the robot is within
``corner_tolerance_m`` of it, so it does not cut it. Past the end they keep the dot on the
border's continuation until the robot has reached the end, then make ``next``.

**Showing a target.** Every target goes through :meth:`BorderGuide.show`: off sunlit floor,
then where the robot sees it (:meth:`~virtual_borders.sim.person.view.Floor.toward`: nearer
on the same bearing, or a dot at the side of its view so that it turns on the spot first),
then adapted to a robot that has ignored the dot (nearer and more central, and away from the
dots it ignored before). Map-frame metres, radians, seconds.
"""

from __future__ import annotations

import math

import numpy as np

from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.interaction.events import Event
from virtual_borders.sim.path import Polyline
from virtual_borders.sim.person.leading import toward
from virtual_borders.sim.person.profile import PersonProfile
from virtual_borders.sim.person.view import Floor, polar, relative
from virtual_borders.sim.person.watch import LEARNT_STOP_DISTANCE_M, Patience
from virtual_borders.sim.scenario import GroundTruthBorder

__all__ = ["BorderGuide"]

XY = tuple[float, float]

#: Where a person first leads the robot: this far behind a border's start, on its extension (m).
_APPROACH_BACK_M = 0.5
#: A robot this near a border's start that gets no nearer is close enough to start there (m).
_CLOSE_ENOUGH_M = 0.6


def find_corners(path: Polyline, min_turn_rad: float = 0.45) -> list[float]:
    """Arc lengths (m) of the path's inner vertices that turn by more than ``min_turn_rad``."""
    pts = path.points
    out = []
    for i in range(1, len(pts) - 1):
        a, b = pts[i] - pts[i - 1], pts[i + 1] - pts[i]
        turn = abs(wrap_angle(math.atan2(b[1], b[0]) - math.atan2(a[1], a[0])))
        if turn > min_turn_rad:
            out.append(float(path.cumulative[i]))
    return out


class BorderGuide:
    """Leads the robot along one border at a time (see the module docstring)."""

    def __init__(
        self,
        profile: PersonProfile,
        floor: Floor,
        patience: Patience,
        rng: np.random.Generator,
    ) -> None:
        self.profile = profile
        self.floor = floor
        self.patience = patience
        self.rng = rng
        self.border: GroundTruthBorder | None = None
        self.path = Polyline([[0.0, 0.0], [1.0, 0.0]])
        self.progress_m = 0.0
        self.approach_stage = 0
        self.early = False
        self._corners: list[float] = []
        self._corners_done: set[int] = set()
        self._corner_active, self._corner_since = -1, 0.0
        self._finishing, self._finishing_since = False, 0.0
        self._hold_until = self._lost_until = -1.0
        self._skip_anchor: XY | None = None
        self._skipped_m = 0.0
        self._turn_sign = 0.0

    # -- set-up --------------------------------------------------------------------------
    def begin(self, border: GroundTruthBorder, early: bool = False) -> None:
        """Start on ``border`` (in Start); ``early``: the person will start recording too
        early (a novice's mistake)."""
        self.border = border
        self.path = Polyline(border.path())
        self._corners = find_corners(self.path)
        self.approach_stage = 0
        self.early = early
        self.begin_record()

    def begin_record(self) -> None:
        """The LED turned green: record from the border's start."""
        self.progress_m = 0.0
        self._corners_done = set()
        self._corner_active = -1
        self._finishing = False
        self._hold_until = -1.0

    def hold(self, until_s: float) -> None:
        """Keep the dot where it is until ``until_s`` (s): while a code is made."""
        self._hold_until = until_s

    # -- showing a target ----------------------------------------------------------------
    def show(self, target: XY, robot: Pose2D) -> XY:
        """The dot the robot can follow towards ``target`` (before patience adapts it)."""
        target = self.floor.out_of_sun(target)
        spot, sign = toward(self.floor, robot, target, self._turn_sign)
        self._turn_sign = sign
        return target if spot is None else spot

    def adapt(self, aim: XY, robot: Pose2D) -> XY:
        """``aim`` adapted to a robot that has ignored the dot: nearer the robot and the
        middle of its view (patience level 1), nearer still (level 2); and away from the
        dots it ignored before."""
        level = self.patience.level
        if level > 0:
            reach, bearing = relative(aim, robot)
            reach = min(reach, 0.95 if level == 1 else 0.85)
            bearing = max(-0.3, min(0.3, bearing)) * (1.0 if level == 1 else 0.5)
            xy = polar(robot, bearing, reach)
            if self.floor.sees(robot, xy, 0.05):
                aim = xy
        return self._avoid_blind(aim, robot)

    def _avoid_blind(self, aim: XY, robot: Pose2D) -> XY:
        """``aim``, or the nearest point to it that the robot sees, away from the dots it
        ignored before (a person learns where the robot cannot see the dot)."""
        if not self.patience.blind or not self.patience.is_blind(aim):
            return aim
        best: tuple[float, XY] | None = None
        for r in (0.3, 0.45, 0.6, 0.8):
            for k in range(12):
                a = k * math.pi / 6.0
                xy = (aim[0] + r * math.cos(a), aim[1] + r * math.sin(a))
                if not self.floor.sees(robot, xy, 0.05) or self.patience.is_blind(xy):
                    continue
                cost = r + 0.3 * abs(relative(xy, robot)[1])
                if best is None or cost < best[0]:
                    best = (cost, xy)
            if best is not None:
                return best[1]
        return aim

    # -- Start: the approach -------------------------------------------------------------
    def approach(
        self, now_s: float, robot: Pose2D, still: bool, phase_since_s: float
    ) -> tuple[XY, Event | None]:
        """The target in Start, and ``next`` once the robot stands on the border's start."""
        p = self.profile
        start = self.path.point_at(0.0)
        tx, ty = self.path.tangent_at(0.0)
        here = (robot.x, robot.y)
        if self.approach_stage == 0:
            back = _APPROACH_BACK_M
            # the robot must fit there: keep a robot radius and a margin from obstacles
            while (
                back > 0
                and self.floor.clearance_at(start[0] - back * tx, start[1] - back * ty) < 0.25
            ):
                back -= 0.05
            behind = (start[0] - back * tx, start[1] - back * ty)
            gap = math.dist(here, behind)
            stuck = still and now_s - phase_since_s > p.settle_s
            if back > 0 and gap > 0.3 and not stuck and self.patience.level < 3:
                return self._beyond(behind, here, LEARNT_STOP_DISTANCE_M + 0.1), None
            self.approach_stage = 1
        aim = self._beyond(start, (start[0] - tx, start[1] - ty), LEARNT_STOP_DISTANCE_M + 0.15)
        close = math.dist(here, start) < p.start_tolerance_m
        early = self.early and math.dist(here, start) < 1.2
        # close enough when it will not get nearer, or after max_wait_s; never far off the
        # start (it would record from elsewhere) unless the person has waited ever so long
        near = math.dist(here, start) < _CLOSE_ENOUGH_M
        waited = now_s - phase_since_s > p.max_wait_s
        given_up = self.patience.level >= 3 and still
        ready = early or (still and close) or (near and (waited or given_up))
        ready = ready or now_s - phase_since_s > 3.0 * p.max_wait_s
        return aim, Event.NEXT if ready else None

    def _beyond(self, target: XY, origin: XY, extra_m: float) -> XY:
        """A point ``extra_m`` beyond ``target`` on the line from ``origin``, pulled back out
        of obstacles (the dot must land on the floor)."""
        d = max(math.dist(origin, target), 1e-9)
        ux, uy = (target[0] - origin[0]) / d, (target[1] - origin[1]) / d
        extra = extra_m
        while (
            extra > 0
            and self.floor.clearance_at(target[0] + ux * extra, target[1] + uy * extra) < 0.03
        ):
            extra -= 0.05
        return target[0] + ux * max(extra, 0.0), target[1] + uy * max(extra, 0.0)

    # -- Record --------------------------------------------------------------------------
    def record(
        self,
        now_s: float,
        robot: Pose2D,
        still: bool,
        *,
        still_since_s: float,
        dt: float,
        held: XY | None,
    ) -> tuple[XY | None, Event | None]:
        """The target while recording (None: the dot is lost), and ``next`` at the end."""
        p, path = self.profile, self.path
        here = (robot.x, robot.y)
        lo, hi = self.progress_m - 0.2, self.progress_m + max(p.lead_m, 0.5) + 0.3
        self.progress_m = max(self.progress_m, path.project(here, lo, hi))
        if self.patience.level >= 3:
            self._skip_ahead(robot)
        s_aim = self.progress_m + p.lead_m
        # at corners the border folds back towards the robot: look further along it until
        # the aim point is lead_m away, or the robot would stop short of it and stay there
        cap = min(self.progress_m + 2.0 * p.lead_m, path.length_m)
        while s_aim < cap and math.dist(path.point_at(s_aim), here) < p.lead_m:
            s_aim += 0.05
        far_from_end = path.length_m - self.progress_m > 1.0
        if far_from_end and self.rng.random() < p.hesitation_rate_hz * dt:
            self._hold_until = now_s + p.hesitation_duration_s
        if far_from_end and self.rng.random() < p.spot_loss_rate_hz * dt:
            self._lost_until = now_s + p.spot_loss_duration_s
        corner = None
        if not self._finishing:
            corner = self._corner_aim(now_s, robot, s_aim, still, still_since_s)
        event = None
        if now_s < self._hold_until and held is not None:
            aim = held
        elif corner is not None:
            aim = corner
        elif s_aim < path.length_m:
            aim = self._biased(s_aim)
        else:
            aim, event = self._finish(now_s, s_aim, still)
        if now_s < self._lost_until:
            return None, None
        return aim, event

    def _skip_ahead(self, robot: Pose2D) -> None:
        """The robot will not go where the person points: close enough, they give up the
        corner they were making it reach, or skip 0.3 m of the border."""
        here = (robot.x, robot.y)
        if self._skip_anchor is None or math.dist(self._skip_anchor, here) > 0.3:
            self._skip_anchor, self._skipped_m = here, 0.0
        if self._corner_active >= 0 and self._corner_active not in self._corners_done:
            self._corners_done.add(self._corner_active)
        elif self._skipped_m < 0.9:  # not past what the robot can still be led back to
            self.progress_m = min(self.progress_m + 0.3, self.path.length_m)
            self._skipped_m += 0.3
        self.patience.level = 1

    def _finish(self, now_s: float, s_aim: float, still: bool) -> tuple[XY, Event | None]:
        """Past the end: keep the dot on the border's continuation, so the robot drives on
        to the end, and say "next" once the robot has got there (or after ``max_wait_s``)."""
        p, path = self.profile, self.path
        if not self._finishing:
            self._finishing, self._finishing_since = True, now_s
        end = path.point_at(path.length_m)
        tx, ty = path.tangent_at(path.length_m)
        beyond = max(s_aim - path.length_m, 0.0)
        aim = self._beyond(end, (end[0] - tx, end[1] - ty), beyond)
        # A wall right behind the end leaves no floor to point at: the robot stops short,
        # and the person accepts that (the border is extended to the wall anyway).
        blocked = math.dist(aim, end) < beyond - 1e-6 and still
        reached = self.progress_m >= path.length_m - p.end_tolerance_m or blocked
        timeout = now_s - self._finishing_since > p.max_wait_s
        if reached or timeout:
            self._hold_until = now_s + 1e9
            return aim, Event.NEXT
        return aim, None

    def _corner_aim(
        self, now_s: float, robot: Pose2D, s_aim: float, still: bool, still_since_s: float
    ) -> XY | None:
        """Past a corner the robot would cut it: until it stands within
        ``corner_tolerance_m`` of the corner (or has stopped: a wall is in the way), aim
        straight on along the incoming edge."""
        here = (robot.x, robot.y)
        lead = self.profile.lead_m
        for k, s_v in enumerate(self._corners):
            if k in self._corners_done or s_v <= self.progress_m - 0.3 or s_v >= s_aim:
                continue
            vertex = self.path.point_at(s_v)
            tx, ty = self.path.tangent_at(s_v - 1e-6)
            stalled = still and k == self._corner_active and still_since_s > self._corner_since
            # a robot beside the edge never comes within the tolerance: once it is level
            # with the corner, it is there
            level = (here[0] - vertex[0]) * tx + (here[1] - vertex[1]) * ty >= 0.0
            if math.dist(here, vertex) <= self.profile.corner_tolerance_m or stalled or level:
                self._corners_done.add(k)
                continue
            if k != self._corner_active:
                self._corner_active, self._corner_since = k, now_s
            extra = 0.05
            while (
                extra < 2.0 * lead
                and self.floor.clearance_at(
                    vertex[0] + tx * (extra + 0.05), vertex[1] + ty * (extra + 0.05)
                )
                >= 0.05
            ):
                if math.dist(here, (vertex[0] + tx * extra, vertex[1] + ty * extra)) >= lead:
                    break
                extra += 0.05
            return vertex[0] + tx * extra, vertex[1] + ty * extra
        return None

    def _biased(self, s: float) -> XY:
        """The border point at arc length ``s`` (m), shifted by the person's bias."""
        x, y = self.path.point_at(s)
        tx, ty = self.path.tangent_at(s)
        b = self.profile.bias_m
        return x - ty * b, y + tx * b
