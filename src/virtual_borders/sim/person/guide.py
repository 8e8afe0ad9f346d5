"""Leading the robot along one border: the approach in Start, the recording, the finish.

**Approach** (Start). A person knows the robot stops short of the dot by about its stop
distance: they first lead it to a point a little behind the border's first point, on the
border's extension, then point ahead along the first edge so that it drives onto the start and
lines up; once it stands within ``start_tolerance_m`` of it they make ``next``.

**Record.** They aim at the border point ``lead_m`` ahead of the robot's closest point (less
as much nearer as they believe the robot stops: :mod:`~virtual_borders.sim.person.belief`;
with a personal lateral ``bias_m``, hesitations and the odd lost dot), all the way round a
polygon. At a corner they keep aiming straight on until the robot is within
``corner_tolerance_m`` of it, so it does not cut it. Past the end they keep the dot on the
border's continuation until the robot has reached the end, then make ``next``.

**Showing a target.** Every target goes through :meth:`BorderGuide.show`: off sunlit floor,
then where the robot sees it (:meth:`~virtual_borders.sim.person.view.Floor.toward`: nearer
on the same bearing, or a dot at the side of its view so that it turns on the spot first),
then adapted to a robot that has ignored the dot (nearer and more central, and away from the
dots it ignored before). Map-frame metres, radians, seconds; every threshold is a field of
:class:`~virtual_borders.sim.person.tuning.GuideTuning` (``profile.tuning.guide``).

The approach's two halves are the person's phases ``LEAD_BEHIND`` (:meth:`BorderGuide.lead_behind`)
and ``LEAD_ONTO_START`` (:meth:`BorderGuide.lead_onto_start`) of
:mod:`~virtual_borders.sim.person.phases`.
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
from virtual_borders.sim.person.watch import Patience, PatienceLevel
from virtual_borders.sim.scenario import GroundTruthBorder

__all__ = ["BorderGuide", "find_corners"]

XY = tuple[float, float]
#: Rounding allowances (m), far below any tolerance: a direction from a zero-length offset;
#: the tangent just before a vertex; a dot pulled back by less than this was not pulled back.
_EPS_M = 1e-9
_BEFORE_VERTEX_M = 1e-6
_PULLED_BACK_M = 1e-6


def find_corners(path: Polyline, min_turn_rad: float) -> list[float]:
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
        self.tuning = profile.tuning.guide
        self.floor = floor
        self.patience = patience
        self.rng = rng
        self.border: GroundTruthBorder | None = None
        self.path = Polyline([[0.0, 0.0], [1.0, 0.0]])
        self.progress_m = 0.0
        self.early = False
        self._corners: list[float] = []
        self._corners_done: set[int] = set()
        #: the corner the person is making the robot reach (index into _corners), since when
        self._corner_active: int | None = None
        self._corner_since = 0.0
        self._finishing, self._finishing_since = False, 0.0
        #: the dot is held still until then (s; None: not held) ...
        self._hold_until: float | None = None
        #: ... and lost (pointer off the floor) until then (s; None: not lost)
        self._lost_until: float | None = None
        self._skip_anchor: XY | None = None
        self._skipped_m = 0.0
        self._turn_sign = 0.0

    # -- set-up --------------------------------------------------------------------------
    def begin(self, border: GroundTruthBorder, early: bool = False) -> None:
        """Start on ``border`` (in Start); ``early``: the person will start recording too
        early (a novice's mistake)."""
        self.border = border
        self.path = Polyline(border.path())
        self._corners = find_corners(self.path, self.tuning.corner_turn_rad)
        self.early = early
        self.begin_record()

    def begin_record(self) -> None:
        """The LED turned green: record from the border's start."""
        self.progress_m = 0.0
        self._corners_done = set()
        self._corner_active = None
        self._finishing = False
        self._hold_until = None

    @property
    def hold_until_s(self) -> float | None:
        """Until when the dot is held still (s; None: it is not held)."""
        return self._hold_until

    @property
    def lead_m(self) -> float:
        """How far ahead the person aims while recording (m): their ``lead_m``, less as much
        as they believe the robot stops nearer the dot than it does (they keep the dot as far
        beyond where they think it stops as a trained user does beyond where it stops; none
        less once they know it). The robot's speed grows with how far beyond its true stop
        distance the dot is, so a person who believes it stops nearer leads it slowly."""
        return self.profile.lead_m - self.patience.beliefs.stop_short_m

    def release(self) -> None:
        """Stop holding the dot still (a code has been answered)."""
        self._hold_until = None

    # -- showing a target ----------------------------------------------------------------
    def show(self, target: XY, robot: Pose2D) -> XY:
        """The dot the robot can follow towards ``target`` (before patience adapts it)."""
        target = self.floor.out_of_sun(target)
        spot, sign = toward(self.floor, robot, target, self._turn_sign, self.profile.tuning.lead)
        self._turn_sign = sign
        return target if spot is None else spot

    def adapt(self, aim: XY, robot: Pose2D) -> XY:
        """``aim`` adapted to a robot that has ignored the dot: nearer the robot and the
        middle of its view (patience ``NEARER``), nearer still (less patience); and away from
        the dots it ignored before."""
        level, t = self.patience.level, self.tuning
        if level is not PatienceLevel.FULL:
            first = level is PatienceLevel.NEARER
            reach, bearing = relative(aim, robot)
            reach = min(reach, t.nearer_reach_m if first else t.nearest_reach_m)
            edge = t.central_bearing_rad
            bearing = max(-edge, min(edge, bearing)) * (1.0 if first else t.nearest_bearing_factor)
            xy = polar(robot, bearing, reach)
            if self.floor.sees(robot, xy, t.view_margin_m):
                aim = xy
        return self._avoid_blind(aim, robot)

    def _avoid_blind(self, aim: XY, robot: Pose2D) -> XY:
        """``aim``, or the nearest point to it that the robot sees, away from the dots it
        ignored before (a person learns where the robot cannot see the dot)."""
        if not self.patience.blind or not self.patience.is_blind(aim):
            return aim
        t = self.tuning
        best: tuple[float, XY] | None = None
        for r in t.blind_detour_radii_m:
            for k in range(t.blind_detour_directions):
                a = k * (2.0 * math.pi) / t.blind_detour_directions
                xy = (aim[0] + r * math.cos(a), aim[1] + r * math.sin(a))
                if not self.floor.sees(robot, xy, t.view_margin_m) or self.patience.is_blind(xy):
                    continue
                cost = r + t.blind_bearing_cost_m_per_rad * abs(relative(xy, robot)[1])
                if best is None or cost < best[0]:
                    best = (cost, xy)
            if best is not None:
                return best[1]
        return aim

    # -- Start: the approach -------------------------------------------------------------
    def lead_behind(
        self, now_s: float, robot: Pose2D, still: bool, phase_since_s: float
    ) -> XY | None:
        """Phase ``LEAD_BEHIND``: the target a little behind the border's start, on its
        extension, where the robot fits; None once it is there (or cannot get there: no room
        behind the start, it stopped, or the person has lost patience)."""
        p, t = self.profile, self.tuning
        start = self.path.point_at(0.0)
        tx, ty = self.path.tangent_at(0.0)
        back = t.approach_back_m
        # the robot must fit there: keep a robot radius and a margin from obstacles
        while (
            back > 0
            and self.floor.clearance_at(start[0] - back * tx, start[1] - back * ty)
            < t.robot_fit_clearance_m
        ):
            back -= t.approach_back_step_m
        behind = (start[0] - back * tx, start[1] - back * ty)
        here = (robot.x, robot.y)
        gap = math.dist(here, behind)
        stuck = still and now_s - phase_since_s > p.settle_s
        giving_up = self.patience.level is PatienceLevel.GIVING_UP
        if back > 0 and gap > t.behind_reached_m and not stuck and not giving_up:
            stop = self.patience.beliefs.stop_distance_m
            return self._beyond(behind, here, stop + t.behind_overshoot_m)
        return None

    def lead_onto_start(
        self, now_s: float, robot: Pose2D, still: bool, phase_since_s: float
    ) -> tuple[XY, Event | None]:
        """Phase ``LEAD_ONTO_START``: the target past the start along the first edge, and
        ``next`` once the robot stands on the border's start."""
        p, t = self.profile, self.tuning
        start = self.path.point_at(0.0)
        tx, ty = self.path.tangent_at(0.0)
        here = (robot.x, robot.y)
        stop = self.patience.beliefs.stop_distance_m
        aim = self._beyond(start, (start[0] - tx, start[1] - ty), stop + t.start_overshoot_m)
        close = math.dist(here, start) < p.start_tolerance_m
        early = self.early and math.dist(here, start) < t.early_within_m
        # close enough when it will not get nearer, or after max_wait_s; never far off the
        # start (it would record from elsewhere) unless the person has waited ever so long
        near = math.dist(here, start) < t.close_enough_m
        waited = now_s - phase_since_s > p.max_wait_s
        given_up = self.patience.level is PatienceLevel.GIVING_UP and still
        ready = early or (still and close) or (near and (waited or given_up))
        ready = ready or now_s - phase_since_s > t.give_up_waits * p.max_wait_s
        return aim, Event.NEXT if ready else None

    def _beyond(self, target: XY, origin: XY, extra_m: float) -> XY:
        """A point ``extra_m`` beyond ``target`` on the line from ``origin``, pulled back out
        of obstacles (the dot must land on the floor)."""
        t = self.tuning
        d = max(math.dist(origin, target), _EPS_M)
        ux, uy = (target[0] - origin[0]) / d, (target[1] - origin[1]) / d
        extra = extra_m
        while (
            extra > 0
            and self.floor.clearance_at(target[0] + ux * extra, target[1] + uy * extra)
            < t.floor_clearance_m
        ):
            extra -= t.beyond_step_m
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
        p, t, path = self.profile, self.tuning, self.path
        here = (robot.x, robot.y)
        lead = self.lead_m
        lo = self.progress_m - t.record_window_back_m
        hi = self.progress_m + max(lead, t.record_window_min_lead_m) + t.record_window_ahead_m
        self.progress_m = max(self.progress_m, path.project(here, lo, hi))
        if self.patience.level is PatienceLevel.GIVING_UP:
            self._skip_ahead(robot)
        s_aim = self.progress_m + lead
        # at corners the border folds back towards the robot: look further along it until
        # the aim point is the lead away, or the robot would stop short of it and stay there
        cap = min(self.progress_m + t.aim_search_leads * lead, path.length_m)
        while s_aim < cap and math.dist(path.point_at(s_aim), here) < lead:
            s_aim += t.aim_search_step_m
        far_from_end = path.length_m - self.progress_m > t.no_mistakes_near_end_m
        # a hesitation that starts while one is under way does not extend it (the draw is
        # made all the same, so the random stream does not depend on it)
        if (
            far_from_end
            and self.rng.random() < p.hesitation_rate_hz * dt
            and not self._holding(now_s)
        ):
            self._hold_until = now_s + p.hesitation_duration_s
        if far_from_end and self.rng.random() < p.spot_loss_rate_hz * dt:
            self._lost_until = now_s + p.spot_loss_duration_s
        corner = None
        if not self._finishing:
            corner = self._corner_aim(now_s, robot, s_aim, still, still_since_s)
        event = None
        if self._holding(now_s) and held is not None:
            aim = held
        elif corner is not None:
            aim = corner
        elif s_aim < path.length_m:
            aim = self._biased(s_aim)
        else:
            aim, event = self._finish(now_s, s_aim, still)
        if self._lost_until is not None and now_s < self._lost_until:
            return None, None
        return aim, event

    def _holding(self, now_s: float) -> bool:
        return self._hold_until is not None and now_s < self._hold_until

    def _skip_ahead(self, robot: Pose2D) -> None:
        """The robot will not go where the person points: close enough, they give up the
        corner they were making it reach, or skip ``skip_step_m`` of the border."""
        t = self.tuning
        here = (robot.x, robot.y)
        if self._skip_anchor is None or math.dist(self._skip_anchor, here) > t.skip_anchor_m:
            self._skip_anchor, self._skipped_m = here, 0.0
        active = self._corner_active
        if active is not None and active not in self._corners_done:
            self._corners_done.add(active)
        elif self._skipped_m < t.skip_max_m:  # not past what the robot can be led back to
            self.progress_m = min(self.progress_m + t.skip_step_m, self.path.length_m)
            self._skipped_m += t.skip_step_m
        self.patience.calm_to(PatienceLevel.NEARER)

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
        blocked = math.dist(aim, end) < beyond - _PULLED_BACK_M and still
        reached = self.progress_m >= path.length_m - p.end_tolerance_m or blocked
        timeout = now_s - self._finishing_since > p.max_wait_s
        if reached or timeout:
            self._hold_until = math.inf  # held there until the LED answers the code
            return aim, Event.NEXT
        return aim, None

    def _corner_aim(
        self, now_s: float, robot: Pose2D, s_aim: float, still: bool, still_since_s: float
    ) -> XY | None:
        """Past a corner the robot would cut it: until it stands within
        ``corner_tolerance_m`` of the corner (or has stopped: a wall is in the way), aim
        straight on along the incoming edge."""
        t = self.tuning
        here = (robot.x, robot.y)
        lead = self.lead_m
        for k, s_v in enumerate(self._corners):
            passed = s_v <= self.progress_m - t.corner_behind_m
            if k in self._corners_done or passed or s_v >= s_aim:
                continue
            vertex = self.path.point_at(s_v)
            tx, ty = self.path.tangent_at(s_v - _BEFORE_VERTEX_M)
            stalled = still and k == self._corner_active and still_since_s > self._corner_since
            # a robot beside the edge never comes within the tolerance: once it is level
            # with the corner, it is there
            level = (here[0] - vertex[0]) * tx + (here[1] - vertex[1]) * ty >= 0.0
            if math.dist(here, vertex) <= self.profile.corner_tolerance_m or stalled or level:
                self._corners_done.add(k)
                continue
            if k != self._corner_active:
                self._corner_active, self._corner_since = k, now_s
            step = t.corner_step_m
            extra = step
            while (
                extra < t.corner_search_leads * lead
                and self.floor.clearance_at(
                    vertex[0] + tx * (extra + step), vertex[1] + ty * (extra + step)
                )
                >= t.corner_clearance_m
            ):
                if math.dist(here, (vertex[0] + tx * extra, vertex[1] + ty * extra)) >= lead:
                    break
                extra += step
            return vertex[0] + tx * extra, vertex[1] + ty * extra
        return None

    def _biased(self, s: float) -> XY:
        """The border point at arc length ``s`` (m), shifted by the person's bias."""
        x, y = self.path.point_at(s)
        tx, ty = self.path.tangent_at(s)
        b = self.profile.bias_m
        return x - ty * b, y + tx * b
