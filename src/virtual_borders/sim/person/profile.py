"""How one simulated person handles the pointer: :class:`PersonProfile` (expert, novice and a
drawn population). Every length is in metres, every time in seconds, angles in radians."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from virtual_borders.errors import ConfigError
from virtual_borders.interaction.events import BlinkCodeConfig
from virtual_borders.sim.person.tuning import PersonTuning

if TYPE_CHECKING:
    from virtual_borders.sim.person.belief import Beliefs

__all__ = ["NovicePopulation", "PersonProfile"]

#: No drawn participant believes the robot sees more than this wider on each side (rad):
#: a view of half a turn either way is no view at all.
_ANGLE_EXCESS_MAX_RAD = 1.0


@dataclass(frozen=True, slots=True)
class NovicePopulation:
    """How first-time users differ around :meth:`PersonProfile.novice`: the log-normal spread
    (sigma of the log, no unit) of each drawn value and the limits a participant stays in.

    Attributes:
        default_sigma: spread of a value without its own (none today).
        lead_sigma: people lead by about the same distance (the robot's view sets it) ...
        lead_min_m, lead_max_m: ... and nobody leads by less than this or more than this (m).
        tremor_sigma: hands differ a lot (a factor of about 1.5 either way).
        bias_std_m: std of the constant aim offset, either side (m).
        walking_sigma: walking speed differs less.
        rate_sigma: how often people hesitate, lose the dot or make mistakes differs most
            (a factor of about 2).
        jitter_sigma: blink timing differs by a factor of about 1.5 ...
        jitter_max_s: ... but nobody jitters by more than this (s), or the codes would
            never be understood and the participant would have stopped.
        reaction_sigma: reaction time and patience differ by about a third.
        mistake_max: no participant makes a mistake more often than every other time.
        belief_sigma: how wrong first-time users are about the robot's view and stop
            distance differs a lot (a factor of about 1.6 either way) ...
        stop_short_max_m: ... but nobody believes it drives nearer the dot than the true stop
            distance less this (m; the true one is ``tuning.watch.learnt_stop_distance_m``).
        learning_sigma: people learn at different speeds (a factor of about 1.5) ...
        learning_max: ... but no lesson removes more than this fraction of a wrong belief.
    """

    default_sigma: float = 0.35
    lead_sigma: float = 0.15
    lead_min_m: float = 0.8
    lead_max_m: float = 1.5
    tremor_sigma: float = 0.4
    bias_std_m: float = 0.04
    walking_sigma: float = 0.2
    rate_sigma: float = 0.6
    jitter_sigma: float = 0.4
    jitter_max_s: float = 0.08
    reaction_sigma: float = 0.3
    mistake_max: float = 0.5
    belief_sigma: float = 0.5
    stop_short_max_m: float = 0.5
    learning_sigma: float = 0.4
    learning_max: float = 0.9


@dataclass(frozen=True, slots=True)
class PersonProfile:
    """How one person handles the pointer. Defaults are the paper's trained expert.

    Attributes:
        lead_m: how far ahead of the robot's closest border point the person aims (m).
        tremor_rad: std of the hand's angular jitter (rad); on the floor it is multiplied by
            the hand-to-spot distance. ``tremor_time_s``: its correlation time (s).
        bias_m: constant aim offset to the left of the direction of travel (m, signed).
        standoff_m: distance the person keeps from the aim point, on the allowed side (m).
        hand_height_m: height of the pointer above the floor (m).
        walking_speed_mps: the person's top walking speed (m/s).
        hesitation_rate_hz, hesitation_duration_s: while recording, how often (events per
            second) the person stops advancing the aim point, and for how long (s).
        spot_loss_rate_hz, spot_loss_duration_s: how often the spot is lost by accident
            (pointer off, or off the floor) while recording, and for how long (s, longer than
            a blink pulse).
        blink_jitter_s: std of each blink pulse's and gap's duration around nominal (s).
        reaction_time_s: delay between the LED changing and the person acting on it (s).
        repeat_after_s: how long the person waits for the LED to change before repeating
            a code (s).
        settle_s: how long the robot must stand still at a target before the person makes
            the code (s).
        start_tolerance_m, end_tolerance_m: how close to the border's first / last point the
            robot must be (m).
        corner_tolerance_m: at a corner (a turn of more than
            ``tuning.guide.corner_turn_rad``) the person keeps aiming straight on until the
            robot is this close to it (m), so it is not cut.
        keep_off_dwell_s: how long the spot is held on the keep-off point (s).
        sweep_rate_radps: angular speed of the keep-off sweep around the robot (rad/s).
        max_wait_s: the person gives up waiting for the robot and makes the code anyway (s).
        stuck_after_s: when the robot has ignored the spot (neither driven nor turned) this
            long although it should move, the person tries something else (s): first a spot
            nearer the robot and the middle of its view, then nearer still, then they accept
            "close enough" (skip ahead along the border, make the code, or take any keep-off
            point that is on the right side).
        code_retries: after this many repeats of a code the LED still has not changed, the
            person makes the code on a fresh spot in the middle of the robot's view.
        miscount_rate: probability that a code has a wrong number of pulses (not understood).
        early_next_rate: probability per border of starting to record too early.
        notice_mistake_s: time until an early start is noticed and undone (s).
        sun_margin_m: a sunlit patch of floor washes the dot out (the person sees that too):
            the person keeps the dot at least this far outside it (m).
        believed_reach_excess_m: how much farther than it does the person believes the
            robot sees the dot (m; 0: they know its view, as a trained user does) ...
        believed_angle_excess_rad: ... and how much wider (rad, on each half angle);
        believed_stop_short_m: how much nearer the dot than it does they believe the robot
            stops (m; less than ``tuning.watch.learnt_stop_distance_m``).
        learning_rate: the fraction of each wrong belief that one lesson (the robot stopped
            or ignored a dot they expected it to follow) removes (0..1): see
            :mod:`~virtual_borders.sim.person.belief`.
        uses_buttons: press the robot's buttons instead of making blink codes.
        blink: the blink code timing (shared with the decoder).
        tuning: the habits every person shares (thresholds with their reasons:
            :mod:`~virtual_borders.sim.person.tuning`).
    """

    lead_m: float = 1.0
    tremor_rad: float = 0.004
    tremor_time_s: float = 0.25
    bias_m: float = 0.0
    standoff_m: float = 1.3
    hand_height_m: float = 1.2
    walking_speed_mps: float = 0.8
    hesitation_rate_hz: float = 0.0
    hesitation_duration_s: float = 1.5
    spot_loss_rate_hz: float = 0.0
    spot_loss_duration_s: float = 1.2
    blink_jitter_s: float = 0.0
    reaction_time_s: float = 0.4
    repeat_after_s: float = 3.0
    settle_s: float = 0.8
    start_tolerance_m: float = 0.2
    end_tolerance_m: float = 0.2
    corner_tolerance_m: float = 0.12
    keep_off_dwell_s: float = 2.0
    sweep_rate_radps: float = 0.8
    max_wait_s: float = 25.0
    stuck_after_s: float = 3.0
    code_retries: int = 2
    miscount_rate: float = 0.0
    early_next_rate: float = 0.0
    notice_mistake_s: float = 2.0
    sun_margin_m: float = 0.08
    believed_reach_excess_m: float = 0.0
    believed_angle_excess_rad: float = 0.0
    believed_stop_short_m: float = 0.0
    learning_rate: float = 0.0
    uses_buttons: bool = False
    blink: BlinkCodeConfig = field(default_factory=BlinkCodeConfig)
    tuning: PersonTuning = field(default_factory=PersonTuning)

    def __post_init__(self) -> None:
        rates = (self.miscount_rate, self.early_next_rate, self.learning_rate)
        nonneg = (
            self.tremor_rad,
            self.hesitation_rate_hz,
            self.spot_loss_rate_hz,
            self.blink_jitter_s,
            self.reaction_time_s,
            self.sun_margin_m,
            self.believed_reach_excess_m,
            self.believed_angle_excess_rad,
            self.believed_stop_short_m,
        )
        positive = (
            self.lead_m,
            self.tremor_time_s,
            self.walking_speed_mps,
            self.repeat_after_s,
            self.start_tolerance_m,
            self.end_tolerance_m,
            self.corner_tolerance_m,
            self.sweep_rate_radps,
            self.max_wait_s,
            self.stuck_after_s,
        )
        if not all(0.0 <= r <= 1.0 for r in rates):
            raise ConfigError("PersonProfile: mistake and learning rates are probabilities in 0..1")
        if not all(math.isfinite(v) and v >= 0 for v in nonneg):
            raise ConfigError(
                "PersonProfile: tremor, rates, jitter, reaction, margins and belief excesses "
                "must be >= 0"
            )
        if not all(math.isfinite(v) and v > 0 for v in positive):
            raise ConfigError("PersonProfile: lead, speeds, tolerances and waits must be > 0")
        if self.code_retries < 0:
            raise ConfigError("PersonProfile: code_retries must be >= 0")
        if self.believed_stop_short_m >= self.tuning.watch.learnt_stop_distance_m:
            raise ConfigError(
                "PersonProfile: believed_stop_short_m must be less than the stop distance "
                f"{self.tuning.watch.learnt_stop_distance_m} m"
            )
        if self.believed_angle_excess_rad >= math.pi / 2:
            raise ConfigError("PersonProfile: believed_angle_excess_rad must be below pi/2")
        if self.spot_loss_duration_s <= self.blink.off_max_s:
            raise ConfigError("spot_loss_duration_s must exceed the blink code's off_max_s")

    def beliefs(self) -> Beliefs:
        """This person's beliefs about the robot, before any lesson (around the default
        view and the learnt stop distance)."""
        from virtual_borders.sim.person.belief import Beliefs
        from virtual_borders.sim.person.view import RobotView

        return Beliefs(
            self.believed_reach_excess_m,
            self.believed_angle_excess_rad,
            self.believed_stop_short_m,
            self.learning_rate,
            true_view=RobotView(),
            true_stop_m=self.tuning.watch.learnt_stop_distance_m,
        )

    @classmethod
    def expert(cls) -> PersonProfile:
        """The paper's trained single user: steady, quick, no mistakes."""
        return cls()

    @classmethod
    def novice(cls) -> PersonProfile:
        """A typical first-time user of the multiple-user experiment. The beliefs and the
        learning rate are the ones ``vborders evaluate fit-novice`` fitted to the paper's
        first-time users (docs/evaluation/fit-novice/fit.json, fit seed 1, checked on the
        experiment's seed 0: see the README); the rest was set by hand."""
        return cls(
            lead_m=1.1,
            tremor_rad=0.012,
            bias_m=0.03,
            walking_speed_mps=0.6,
            hesitation_rate_hz=0.05,
            spot_loss_rate_hz=0.02,
            blink_jitter_s=0.05,
            reaction_time_s=1.0,
            repeat_after_s=4.0,
            settle_s=1.5,
            start_tolerance_m=0.3,
            end_tolerance_m=0.3,
            corner_tolerance_m=0.25,
            keep_off_dwell_s=3.0,
            sweep_rate_radps=0.5,
            stuck_after_s=5.0,
            code_retries=3,
            miscount_rate=0.1,
            early_next_rate=0.15,
            believed_reach_excess_m=1.0,
            believed_angle_excess_rad=0.5,
            believed_stop_short_m=0.35,
            learning_rate=0.08,
        )

    @classmethod
    def sample(
        cls,
        rng: np.random.Generator,
        population: NovicePopulation | None = None,
        *,
        base: PersonProfile | None = None,
    ) -> PersonProfile:
        """A first-time user drawn around ``base`` (default :meth:`novice`; log-normal spreads,
        random bias side; rates and jitter vary by a factor of about 2): see
        :class:`NovicePopulation`."""
        base, n = base or cls.novice(), population or NovicePopulation()

        def spread(value: float, sigma: float = n.default_sigma) -> float:
            return float(value * math.exp(sigma * rng.standard_normal()))

        # keyword arguments are evaluated in order: the draws from rng keep this order
        return replace(
            base,
            lead_m=min(max(spread(base.lead_m, n.lead_sigma), n.lead_min_m), n.lead_max_m),
            tremor_rad=spread(base.tremor_rad, n.tremor_sigma),
            bias_m=float(rng.normal(0.0, n.bias_std_m)),
            walking_speed_mps=spread(base.walking_speed_mps, n.walking_sigma),
            hesitation_rate_hz=spread(base.hesitation_rate_hz, n.rate_sigma),
            spot_loss_rate_hz=spread(base.spot_loss_rate_hz, n.rate_sigma),
            blink_jitter_s=min(spread(base.blink_jitter_s, n.jitter_sigma), n.jitter_max_s),
            reaction_time_s=spread(base.reaction_time_s, n.reaction_sigma),
            stuck_after_s=spread(base.stuck_after_s, n.reaction_sigma),
            miscount_rate=min(spread(base.miscount_rate, n.rate_sigma), n.mistake_max),
            early_next_rate=min(spread(base.early_next_rate, n.rate_sigma), n.mistake_max),
            believed_reach_excess_m=spread(base.believed_reach_excess_m, n.belief_sigma),
            believed_angle_excess_rad=min(
                spread(base.believed_angle_excess_rad, n.belief_sigma), _ANGLE_EXCESS_MAX_RAD
            ),
            believed_stop_short_m=min(
                spread(base.believed_stop_short_m, n.belief_sigma), n.stop_short_max_m
            ),
            learning_rate=min(spread(base.learning_rate, n.learning_sigma), n.learning_max),
        )

    @classmethod
    def novice_population(cls, rng: np.random.Generator) -> PersonProfile:
        """Alias of :meth:`sample`: one participant of the multiple-user experiment."""
        return cls.sample(rng)
