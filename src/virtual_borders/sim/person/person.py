"""The simulated person: teaches the ground-truth borders with a laser pointer.

The plan per border follows the paper's protocol (the details are in the modules named); its
phases and the one table that moves between them are :mod:`~virtual_borders.sim.person.phases`.
In Start the person leads the robot to a point behind the border's first point and then onto
it, and makes ``next`` (:mod:`~virtual_borders.sim.person.guide`); in Record they lead it along
the border and make ``next`` at its end; in Keep Off they sweep the dot to the border's
keep-off point, hold it there and make ``next``, which commits the border
(:mod:`~virtual_borders.sim.person.keep_off`). A code is a blink code or a button press;
whenever the LED has not changed ``repeat_after_s`` after a code, it is repeated, and after
``code_retries`` repeats on a fresh dot in the middle of the robot's view
(:mod:`~virtual_borders.sim.person.codes`). Mistakes (novices): a code with a wrong pulse
count, and starting to record too early, noticed after ``notice_mistake_s`` and undone with
``previous``. After the last border the person is ``done``.

The person sees what a human sees: the robot's true pose and motion, its LED colour, the
room (walls, sunlit floor); never the robot's internal state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import TeachingState
from virtual_borders.sim.path import Polyline
from virtual_borders.sim.person.codes import Code, CodeMaker
from virtual_borders.sim.person.guide import BorderGuide
from virtual_borders.sim.person.hand import Hand
from virtual_borders.sim.person.keep_off import KeepOffGuide
from virtual_borders.sim.person.phases import (
    Cue,
    PersonMachine,
    PersonPhase,
    PhaseAction,
    PhaseTransition,
)
from virtual_borders.sim.person.profile import PersonProfile
from virtual_borders.sim.person.view import Floor, polar
from virtual_borders.sim.person.watch import Patience, RobotWatch
from virtual_borders.sim.scenario import GroundTruthBorder, Scenario

__all__ = ["PersonAction", "SimulatedPerson"]

XY = tuple[float, float]


@dataclass(frozen=True, slots=True)
class PersonAction:
    """What the person does this instant: where the dot is (map metres; None = pointer
    off or dot lost) and which buttons they pressed since the last update."""

    spot_xy: XY | None
    buttons: tuple[Event, ...] = ()


def _cue_for(code: Code) -> Cue:
    """What the LED answering ``code`` tells the person."""
    if code.expect is TeachingState.RECORD:
        return Cue.RECORD_SHOWN
    if code.expect is TeachingState.KEEP_OFF:
        return Cue.KEEP_OFF_SHOWN
    return Cue.START_SHOWN if code.event is Event.PREVIOUS else Cue.COMMITTED


class SimulatedPerson:
    """Teaches ``borders`` (names or indices of ``scenario.ground_truth``; default all) in
    order, following the plan of the module docstring. Call :meth:`update` every frame.

    :attr:`phase` is a :class:`~virtual_borders.sim.person.phases.PersonPhase`, moved on only
    through the validated table of :attr:`machine`.
    """

    def __init__(
        self,
        scenario: Scenario,
        profile: PersonProfile | None = None,
        rng: np.random.Generator | None = None,
        borders: tuple[str | int, ...] | list[str | int] | None = None,
    ) -> None:
        self.scenario = scenario
        self.profile = profile or PersonProfile.expert()
        self.rng = rng or np.random.default_rng(0)
        self.borders = _select(scenario, borders)
        self.border_index = 0
        self.machine = PersonMachine()
        tuning = self.profile.tuning
        #: what the person believes of the robot's view and stop distance (learnt on)
        self.beliefs = self.profile.beliefs()
        self.floor = Floor(
            scenario, self.profile.sun_margin_m, tuning=tuning.floor, beliefs=self.beliefs
        )
        self.watch = RobotWatch(self.profile.settle_s, tuning.watch)
        self.patience = Patience(self.profile, self.beliefs)
        self.hand = Hand(self.profile, self.rng)
        self.coder = CodeMaker(self.profile, self.rng)
        self.guide = BorderGuide(self.profile, self.floor, self.patience, self.rng)
        self.keep_off = KeepOffGuide(self.profile, self.floor, self.patience)
        self._last_t: float | None = None
        self._robot: Pose2D | None = None
        self._shown: XY | None = None
        self._held_aim: XY | None = None
        self._phase_since = 0.0
        self._early_undo_s: float | None = None
        self._begin_border()

    # -- what others see -----------------------------------------------------------------
    @property
    def phase(self) -> PersonPhase:
        """What the person is doing now."""
        return self.machine.phase

    @property
    def done(self) -> bool:
        """Every border has been taught."""
        return self.machine.done

    @property
    def held_spot(self) -> XY | None:
        """Where the person last aimed (map metres, before hand tremor), or None."""
        return self._held_aim

    @property
    def border(self) -> GroundTruthBorder:
        """The border being taught (the last one once done)."""
        return self.borders[min(self.border_index, len(self.borders) - 1)]

    @property
    def path(self) -> Polyline:
        """The border being taught as a polyline (map metres)."""
        return self.guide.path

    @property
    def codes(self) -> list[tuple[float, Event, int]]:
        """Every code started: (time s, event, pulses or 0 for a button)."""
        return self.coder.codes

    @property
    def position_xy(self) -> XY | None:
        """Where the person stands (map metres), None before the first update."""
        return self.hand.position_xy

    @property
    def _code(self) -> Code | None:
        """The code being made or waited on (None when none is)."""
        return self.coder.active

    def start_in(self, phase: PersonPhase) -> None:
        """Begin the current border in ``phase`` rather than in Start, as if the LED had
        shown it already (for tests and demonstrations of one phase)."""
        if phase is PersonPhase.DONE:
            raise ConfigError("a person cannot start done")
        self.machine.phase = phase

    # -- set-up and acknowledgements -----------------------------------------------------
    def _begin_border(self) -> None:
        self.guide.begin(self.border, bool(self.rng.random() < self.profile.early_next_rate))

    def _acknowledged(self, now_s: float, code: Code) -> None:
        """The LED shows what ``code`` asked for: take the table's transition and do its
        actions."""
        self._phase_since = now_s
        self.guide.release()
        self.patience.reset(now_s)
        last = self.border_index + 1 >= len(self.borders)
        row = self.machine.fire(_cue_for(code), last_border=last)
        for action in row.actions:
            self._do(action, now_s, row)

    def _do(self, action: PhaseAction, now_s: float, row: PhaseTransition) -> None:
        if action is PhaseAction.BEGIN_RECORD:
            if self.guide.early and self._early_undo_s is None:
                self._early_undo_s = now_s + self.profile.notice_mistake_s
            self.guide.begin_record()
        elif action is PhaseAction.BEGIN_KEEP_OFF:
            self.keep_off.begin(self.border, self.guide.path)
        elif action is PhaseAction.FORGET_EARLY_START:
            self.guide.early = False
        elif action is PhaseAction.NEXT_BORDER:
            self.border_index += 1
            self._begin_border()
        else:  # FINISH
            self.border_index += 1

    # -- one frame -----------------------------------------------------------------------
    def update(
        self, now_s: float, robot_true_pose: Pose2D, state: TeachingState | None
    ) -> PersonAction:
        """What the person does at time ``now_s`` (s), seeing the robot at its true pose and
        its LED showing ``state`` (None: no LED yet, taken as Start)."""
        shown = state or TeachingState.START
        dt = 0.0 if self._last_t is None else max(now_s - self._last_t, 0.0)
        self._last_t = now_s
        if self.done:
            return PersonAction(None)
        robot = robot_true_pose
        still = self.watch.update(now_s, robot)
        self._robot = robot
        buttons: tuple[Event, ...] = ()
        pointer_on = True
        aim: XY | None
        if self.coder.active is not None:
            pointer_on, buttons = self._run_code(now_s, shown)
            aim = self._held_aim
        else:
            aim = self._plan(now_s, robot, still, dt)
        if aim is not None:
            self._held_aim = aim
            self.hand.walk(aim, self.guide.path, self.border.keep_off, dt)
        if self.done or aim is None or not pointer_on:
            return PersonAction(None, buttons)
        return PersonAction(self.hand.shake(aim, dt), buttons)

    def _run_code(self, now_s: float, shown: TeachingState) -> tuple[bool, tuple[Event, ...]]:
        step = self.coder.step(now_s, shown)
        if step.acknowledged is not None:
            self._acknowledged(now_s, step.acknowledged)
        elif step.repeated and self._robot is not None:
            code = self.coder.active
            if code is not None and code.repeats >= self.profile.code_retries:
                # not understood again and again: perhaps the robot cannot see the dot there
                self._held_aim = self._fresh_spot(self._robot, code.repeats)
        return step.pointer_on, step.buttons

    def _plan(self, now_s: float, robot: Pose2D, still: bool, dt: float) -> XY | None:
        """The phase's dot for this frame (None: lost), starting a code where it asks."""
        event: Event | None = None
        aim: XY | None
        expect = TeachingState.START
        phase = self.phase
        if phase.in_start:
            aim, event = self._approach(now_s, robot, still)
            expect = TeachingState.RECORD
        elif phase is PersonPhase.RECORD:
            aim, event = self._record(now_s, robot, still, dt)
            expect = TeachingState.KEEP_OFF if event is Event.NEXT else TeachingState.START
        else:
            if self.keep_off.border is not self.border:
                self.keep_off.begin(self.border, self.guide.path)
            aim, ready = self.keep_off.step(now_s, robot, dt, self.watch.still_since_s)
            event = Event.NEXT if ready else None
        if event is not None:
            self.coder.start(now_s, event, expect)
            return aim if aim is not None else self._held_aim
        if aim is not None:
            turn_only = self.phase is PersonPhase.KEEP_OFF
            self.patience.update(
                now_s,
                robot,
                aim,
                shown=self._shown,
                still_since_s=self.watch.still_since_s,
                turn_only=turn_only,
            )
            if not turn_only:
                aim = self.guide.adapt(aim, robot)
            self._shown = aim
        return aim

    def _approach(self, now_s: float, robot: Pose2D, still: bool) -> tuple[XY, Event | None]:
        """Start: behind the border's start first, then onto it (the same frame once the
        robot is behind it)."""
        if self.phase is PersonPhase.LEAD_BEHIND:
            behind = self.guide.lead_behind(now_s, robot, still, self._phase_since)
            if behind is not None:
                return self.guide.show(behind, robot), None
            self.machine.fire(Cue.BEHIND_REACHED)
        target, event = self.guide.lead_onto_start(now_s, robot, still, self._phase_since)
        return self.guide.show(target, robot), event

    def _record(
        self, now_s: float, robot: Pose2D, still: bool, dt: float
    ) -> tuple[XY | None, Event | None]:
        if self._early_undo_s is not None and now_s >= self._early_undo_s:
            self._early_undo_s = None
            return self._held_aim, Event.PREVIOUS
        target, event = self.guide.record(
            now_s,
            robot,
            still,
            still_since_s=self.watch.still_since_s,
            dt=dt,
            held=self._held_aim,
        )
        if target is None:
            return None, None
        return self.guide.show(target, robot), event

    def _fresh_spot(self, robot: Pose2D, attempt: int) -> XY:
        """A dot in the middle of the robot's view for a code (in Keep Off on the keep-off
        side); each attempt tries another one."""
        t = self.profile.tuning.code
        options = []
        for reach in t.fresh_reaches_m:
            for offset in t.fresh_bearings_rad:
                xy = polar(robot, offset, reach)
                if not self.floor.sees(robot, xy, t.fresh_margin_m):
                    continue
                if self.phase is PersonPhase.KEEP_OFF and not self.keep_off.on_side(xy):
                    continue
                options.append(xy)
        if not options:
            return self._held_aim or (robot.x, robot.y)
        return options[attempt % len(options)]


def _select(
    scenario: Scenario, borders: tuple[str | int, ...] | list[str | int] | None
) -> list[GroundTruthBorder]:
    """The ground-truth borders named (or indexed) by ``borders``; all of them for None."""
    gt = scenario.ground_truth
    if borders is None:
        return list(gt)
    names = {b.name: b for b in gt}
    out = []
    for item in borders:
        if isinstance(item, int) and 0 <= item < len(gt):
            out.append(gt[item])
        elif isinstance(item, str) and item in names:
            out.append(names[item])
        else:
            raise ConfigError(f"unknown border {item!r}; known: {sorted(names)}")
    if not out:
        raise ConfigError("no border to teach")
    return out
