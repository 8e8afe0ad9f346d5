"""Every threshold of the simulated person, named, with its unit and the reason for it.

:class:`~virtual_borders.sim.person.profile.PersonProfile` says how one person handles the
pointer (tremor, speed, patience, mistakes: what differs between people). The values here are
the person's habits and what they have learnt of the robot, the same for every person: how
far behind a border's start they first lead the robot, which dots they try when it ignores
one, how near the keep-off side a dot must be. They were chosen while building the simulator
against the default robot, camera and detector, and the evaluation's figures rest on them;
each field says why it has its value. They live in ``PersonProfile.tuning``, so a sweep can
vary any of them (``profile.tuning.guide.corner_turn_rad``). Map-frame metres, radians,
seconds; a ``*_steps`` or ``*_count`` field is a number of candidates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from virtual_borders.errors import ConfigError

__all__ = [
    "CodeTuning",
    "FloorTuning",
    "GuideTuning",
    "KeepOffTuning",
    "LeadTuning",
    "PersonTuning",
    "WatchTuning",
]


@dataclass(frozen=True, slots=True)
class WatchTuning:
    """How the person reads the robot's motion (:mod:`~virtual_borders.sim.person.watch`).

    Attributes:
        still_move_m: a robot that moved less than this stands still (m): odometry creep.
        still_turn_rad: ... and turned less than this (rad).
        learnt_stop_distance_m: how far short of the dot a person expects the robot to stop
            (m): the follower's default stop distance, learnt from practice.
        expects_turn_rad: a dot further off the robot's heading than this should turn it
            (rad): the follower's heading dead band, and some.
        expects_drive_margin_m: a dot farther than the stop distance plus this should make it
            drive (m): nearer, a still robot is right to stay.
        blind_radius_m: a dot within this of one the robot ignored is avoided (m): about the
            size of a sunlit tile or a shiny patch.
        blind_memory: how many ignored dots the person remembers (the most recent).
        forgive_stuck_periods: while the robot responds again, patience comes back one level
            every this many ``stuck_after_s`` (twice as slowly as it was lost).
    """

    still_move_m: float = 0.02
    still_turn_rad: float = 0.03
    learnt_stop_distance_m: float = 0.6
    expects_turn_rad: float = 0.15
    expects_drive_margin_m: float = 0.15
    blind_radius_m: float = 0.3
    blind_memory: int = 200
    forgive_stuck_periods: float = 2.0


@dataclass(frozen=True, slots=True)
class FloorTuning:
    """How the person judges floor to point at (:class:`~virtual_borders.sim.person.view.Floor`).

    Attributes:
        dot_margin_m: a dot this clear of an obstacle lands on the floor (m): the dot's
            radius plus the tremor of an expert.
        sun_step_out_m: a dot moved out of a sunlit patch goes this far past its margin (m).
        sun_tries: how many times the person moves the dot out of overlapping patches.
        line_step_m: the sight line from the camera is checked every this far (m): finer
            than a wall's thickness in every shipped map.
        ray_step_m: a dot too far on its bearing is brought nearer in steps of this (m).
    """

    dot_margin_m: float = 0.03
    sun_step_out_m: float = 0.01
    sun_tries: int = 3
    line_step_m: float = 0.05
    ray_step_m: float = 0.05


@dataclass(frozen=True, slots=True)
class LeadTuning:
    """How the person turns the robot towards a target it does not see yet
    (:mod:`~virtual_borders.sim.person.leading`).

    Attributes:
        turn_dots: (bearing rad, reach m) of the dots that turn the robot, in the order a
            person tries them: 0.7 m out at 0.4 rad it turns and creeps forward (just past
            its stop distance); where a wall leaves no floor for that, nearer and wider,
            inside the stop distance, it turns on the spot.
        drives_m: a dot at least this far away makes the robot drive (m): its stop distance
            0.6 m, and some.
        turn_check_step_rad: a turn on the spot is checked for floor every this much (rad).
        detour_bearing_step_rad, detour_bearing_steps: a detour dot is looked for at bearings
            ``k * step`` for ``|k| <= steps`` (rad): the robot's far view, in 3 degree steps.
        detour_reaches_m: reaches tried for a detour dot, farthest first, before
            ``drives_m`` (m).
        detour_margin_m: a detour dot, or one leading the robot out into the open, keeps this
            clear of obstacles (m): the robot drives towards it, so more than
            ``FloorTuning.dot_margin_m``.
        detour_reach_bonus_rad_per_m: a farther detour dot is preferred by this much bearing
            per metre (rad/m): it leads the robot out of the corner.
        drive_out_bearings_rad: bearings tried for a dot leading the robot out into the open,
            straight on first (rad).
        drive_out_reaches_m: reaches tried for it, farthest first (m).
        drive_out_side_rad: that dot leans this much towards the way the robot will turn (rad).
        drive_out_bearing_cost_m_per_rad: how much reach a person gives up for a dot nearer
            straight on (m/rad).
    """

    turn_dots: tuple[tuple[float, float], ...] = (
        (0.4, 0.7),
        (0.4, 0.6),
        (0.55, 0.55),
        (0.45, 0.5),
        (0.35, 0.5),
        (0.25, 0.45),
    )
    drives_m: float = 0.8
    turn_check_step_rad: float = 0.15
    detour_bearing_step_rad: float = 0.05
    detour_bearing_steps: int = 9
    detour_reaches_m: tuple[float, ...] = (1.6, 1.4, 1.2, 1.0)
    detour_margin_m: float = 0.1
    detour_reach_bonus_rad_per_m: float = 0.1
    drive_out_bearings_rad: tuple[float, ...] = (0.0, 0.1, -0.1, 0.2, -0.2, 0.3, -0.3)
    drive_out_reaches_m: tuple[float, ...] = (1.4, 1.2, 1.0, 0.8)
    drive_out_side_rad: float = 0.2
    drive_out_bearing_cost_m_per_rad: float = 0.3


@dataclass(frozen=True, slots=True)
class GuideTuning:
    """Leading the robot to a border's start and along it (:mod:`.guide`).

    Attributes:
        corner_turn_rad: a vertex turning by more than this is a corner the person makes the
            robot reach before turning it (rad): gentler bends it may round.
        approach_back_m: the person first leads the robot this far behind the border's start,
            on its extension (m), so that it drives onto the start lined up with the border.
        approach_back_step_m: that point is moved nearer the start in steps of this while the
            robot would not fit there (m).
        robot_fit_clearance_m: the robot fits where this much floor is clear around a point
            (m): its radius 0.2 m and a margin.
        behind_reached_m: the robot within this of the point behind the start has got there (m).
        behind_overshoot_m: the dot is held this far beyond the robot's stop distance past the
            point behind the start (m), so it stops on it.
        start_overshoot_m: ... and this far past the start itself (m).
        early_within_m: a novice's early ``next`` comes once the robot is this near the start (m).
        close_enough_m: a robot this near the start that gets no nearer is close enough to
            start recording there (m).
        give_up_waits: after this many ``max_wait_s`` in Start the person makes ``next``
            wherever the robot is (a run never hangs on an unreachable start).
        nearer_reach_m: a person who has lost patience once shows the dot at most this far
            from the robot (m): well inside its view.
        nearest_reach_m: ... and after losing it twice, at most this far (m).
        central_bearing_rad: ... within this bearing of the robot's heading (rad), the middle
            of its view,
        nearest_bearing_factor: ... and, after losing patience twice, that bearing times this.
        view_margin_m: a dot adapted to a stuck robot keeps this clear of obstacles (m):
            more than ``FloorTuning.dot_margin_m``, as the robot must see it for sure.
        blind_detour_radii_m: a dot near one the robot ignored moves by one of these (m),
            the least that leaves the ignored dot's ``WatchTuning.blind_radius_m``.
        blind_detour_directions: ... in this many directions round it.
        blind_bearing_cost_m_per_rad: such a dot nearer the middle of the view is preferred by
            this much displacement per radian of bearing (m/rad).
        floor_clearance_m: a dot pointed past a target (beyond the start, or the end) keeps
            this clear of obstacles (m): the dot's radius.
        beyond_step_m: that dot is pulled back out of an obstacle in steps of this (m).
        record_window_back_m: the robot's progress along the border is looked for from this
            far behind the last progress (m): it may fall back a little at a corner ...
        record_window_min_lead_m: ... to the larger of ``lead_m`` and this ...
        record_window_ahead_m: ... plus this, ahead of it (m): never a later part of the border
            that folds back past the robot.
        aim_search_leads: at a corner the aim point moves on along the border, at most this
            many ``lead_m`` ahead of the progress, until it is ``lead_m`` from the robot.
        aim_search_step_m: ... in steps of this (m).
        no_mistakes_near_end_m: no hesitation and no lost dot this near the border's end (m):
            the person concentrates on the finish.
        skip_anchor_m: a person skipping ahead counts the skipped length afresh once the
            robot has moved this far (m).
        skip_step_m: each time the person gives up, they skip this much of the border (m).
        skip_max_m: ... at most this much in total from one place (m): beyond it the robot
            could not be led back.
        corner_behind_m: a corner this far behind the progress has been passed (m).
        corner_step_m: straight on past a corner the dot is looked for from this far past it,
            in steps of this, checking the floor one step further on (m).
        corner_clearance_m: that dot keeps this clear of obstacles (m).
        corner_search_leads: ... and at most this many ``lead_m`` past the corner.
    """

    corner_turn_rad: float = 0.45
    approach_back_m: float = 0.5
    approach_back_step_m: float = 0.05
    robot_fit_clearance_m: float = 0.25
    behind_reached_m: float = 0.3
    behind_overshoot_m: float = 0.1
    start_overshoot_m: float = 0.15
    early_within_m: float = 1.2
    close_enough_m: float = 0.6
    give_up_waits: float = 3.0
    nearer_reach_m: float = 0.95
    nearest_reach_m: float = 0.85
    central_bearing_rad: float = 0.3
    nearest_bearing_factor: float = 0.5
    view_margin_m: float = 0.05
    blind_detour_radii_m: tuple[float, ...] = (0.3, 0.45, 0.6, 0.8)
    blind_detour_directions: int = 12
    blind_bearing_cost_m_per_rad: float = 0.3
    floor_clearance_m: float = 0.03
    beyond_step_m: float = 0.05
    record_window_back_m: float = 0.2
    record_window_min_lead_m: float = 0.5
    record_window_ahead_m: float = 0.3
    aim_search_leads: float = 2.0
    aim_search_step_m: float = 0.05
    no_mistakes_near_end_m: float = 1.0
    skip_anchor_m: float = 0.3
    skip_step_m: float = 0.3
    skip_max_m: float = 0.9
    corner_behind_m: float = 0.3
    corner_step_m: float = 0.05
    corner_clearance_m: float = 0.05
    corner_search_leads: float = 2.0


@dataclass(frozen=True, slots=True)
class KeepOffTuning:
    """Showing the side to keep off (:mod:`~virtual_borders.sim.person.keep_off`).

    Attributes:
        inset_m: a dot for the keep-off side lies at least this far inside it, clear of the
            taught line (m): the robot's pose error and the tremor together.
        near_margin_m: the keep-off target is at least the robot's nearest view plus this
            from it (m), else a dot that far in the same direction is shown.
        deep_bearing_step_rad, deep_bearing_steps: a dot deep inside the keep-off side is
            looked for at bearings ``k * step``, ``|k| <= steps`` (rad) ...
        deep_reach_step_m, deep_reach_steps: ... and at the nearest view plus ``j * step``,
            ``j < steps`` (m).
        sweep_start_reach_m: the sweep starts this far in front of the robot (m): the middle
            of its view.
        sweep_max_reach_m: the sweep's dot is never farther than this from the robot (m):
            the far edge of its view, and some.
        arrived_rad: the sweep has arrived when its bearing is within this of the target's
            (rad) ...
        arrived_m: ... and its reach within this (m).
        direction_step_rad: the way round is checked for walls every this much (rad) ...
        direction_reach_m: ... with a dot this far out (m), where the sweep's dots are ...
        direction_margin_m: ... this clear of obstacles (m).
        just_past_rad: a sweep this little short of a full turn has just passed the target (rad).
        view_edge_margin_rad: the sweep stays this far inside the edge of the robot's far view
            (rad), so that the robot keeps the dot while it turns after it.
        reach_rate_mps: the sweep's reach changes by at most this per second (m/s).
        floor_directions: a dot on a wall is moved to one of this many directions on each
            side of the heading, within the view.
        side_bearing_step_rad, side_bearing_steps: a dot on the keep-off side is looked for
            at bearings ``k * step``, ``|k| <= steps`` (rad) ...
        side_min_reach_m, side_reach_step_m, side_reach_steps: ... at reaches
            ``min + j * step``, ``j < steps`` (m) ...
        side_preferred_reach_m: ... preferring this reach (m), the middle of the view ...
        side_reach_cost_rad_per_m: ... by this much bearing per metre away from it (rad/m).
        side_margin_m: that dot keeps this clear of obstacles (m).
    """

    inset_m: float = 0.15
    near_margin_m: float = 0.05
    deep_bearing_step_rad: float = 0.05
    deep_bearing_steps: int = 8
    deep_reach_step_m: float = 0.1
    deep_reach_steps: int = 8
    sweep_start_reach_m: float = 1.0
    sweep_max_reach_m: float = 2.0
    arrived_rad: float = 0.02
    arrived_m: float = 0.02
    direction_step_rad: float = 0.1
    direction_reach_m: float = 0.9
    direction_margin_m: float = 0.05
    just_past_rad: float = 0.1
    view_edge_margin_rad: float = 0.05
    reach_rate_mps: float = 0.5
    floor_directions: int = 4
    side_bearing_step_rad: float = 0.05
    side_bearing_steps: int = 8
    side_min_reach_m: float = 0.5
    side_reach_step_m: float = 0.1
    side_reach_steps: int = 11
    side_preferred_reach_m: float = 1.0
    side_reach_cost_rad_per_m: float = 0.5
    side_margin_m: float = 0.05


@dataclass(frozen=True, slots=True)
class CodeTuning:
    """Making codes (:mod:`~virtual_borders.sim.person.codes`) and the dot they are made on.

    Attributes:
        lead_in_extra_s: the dot is held this much longer than the decoder's lead-in (s), so
            a code is never cut short by the person's timing.
        jitter_margin_s: a jittered pulse or gap stays this far inside the decoder's limits
            (s): a person who has practised the code stays within them.
        wrong_counts: a miscounted code has the right count plus one of these (the first that
            means nothing to the decoder) ...
        wrong_fallback: ... or, if each of them means something, plus this.
        fresh_reaches_m: reaches tried for a fresh dot in the middle of the robot's view after
            ``code_retries`` repeats (m) ...
        fresh_bearings_rad: ... and bearings (rad); each retry takes the next one that works.
        fresh_margin_m: that dot keeps this clear of obstacles (m).
    """

    lead_in_extra_s: float = 0.1
    jitter_margin_s: float = 0.03
    wrong_counts: tuple[int, ...] = (-1, 2)
    wrong_fallback: int = 3
    fresh_reaches_m: tuple[float, ...] = (1.0, 0.85, 1.2, 0.7, 0.55)
    fresh_bearings_rad: tuple[float, ...] = (0.0, 0.2, -0.2, 0.35, -0.35)
    fresh_margin_m: float = 0.05


@dataclass(frozen=True, slots=True)
class PersonTuning:
    """All of the person's habits, one group per module (see the module docstring)."""

    watch: WatchTuning = field(default_factory=WatchTuning)
    floor: FloorTuning = field(default_factory=FloorTuning)
    lead: LeadTuning = field(default_factory=LeadTuning)
    guide: GuideTuning = field(default_factory=GuideTuning)
    keep_off: KeepOffTuning = field(default_factory=KeepOffTuning)
    code: CodeTuning = field(default_factory=CodeTuning)

    def __post_init__(self) -> None:
        steps = (
            self.floor.sun_tries,
            self.lead.detour_bearing_steps,
            self.guide.blind_detour_directions,
            self.keep_off.deep_reach_steps,
            self.keep_off.side_reach_steps,
            self.keep_off.floor_directions,
            self.watch.blind_memory,
        )
        if min(steps) < 1:
            raise ConfigError("PersonTuning: counts of candidates must be at least 1")
        lengths = (
            self.floor.line_step_m,
            self.floor.ray_step_m,
            self.guide.approach_back_step_m,
            self.guide.beyond_step_m,
            self.guide.aim_search_step_m,
            self.guide.corner_step_m,
            self.lead.turn_check_step_rad,
            self.keep_off.direction_step_rad,
            self.keep_off.reach_rate_mps,
        )
        if min(lengths) <= 0:
            raise ConfigError("PersonTuning: step sizes and rates must be > 0")
        if not self.lead.turn_dots or not self.code.fresh_reaches_m:
            raise ConfigError("PersonTuning: the lists of candidate dots must not be empty")
