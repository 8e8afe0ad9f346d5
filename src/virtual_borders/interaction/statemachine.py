"""The teaching state machine of the paper, defined by one transition table.

States (:class:`~virtual_borders.interaction.feedback.TeachingState`): **Start** (the robot
follows the spot so the person can bring it to where a border begins), **Record** (it follows
and records its path), **Keep Off** (it only turns towards the spot; the last spot seen, L*,
marks the side to keep off). Events: ``next`` and ``previous`` from blink codes or buttons.

:data:`DEFAULT_TABLE` (one row per line, ``guard`` decides between rows of a (state, event)):

==========  ========  ==========================  ==========  ==================  ===============
state       event     guard                       target      actions             beep
==========  ========  ==========================  ==========  ==================  ===============
Start       next      always                      Record      START_RECORDING     START_RECORD
Start       previous  has_borders                 Start       UNDO_BORDER         UNDO
Start       previous  not has_borders             Start       REJECT              ERROR
Record      next      recording_is_border         Keep Off    FREEZE_RECORDING    RECORD_KEEP_OFF
Record      next      not recording_is_border     Record      REJECT              ERROR
Record      previous  always                      Start       DISCARD_RECORDING   BACK
Keep Off    next      has_keep_off_spot           Start       COMMIT_BORDER       COMMIT
Keep Off    next      not has_keep_off_spot       Keep Off    REJECT              ERROR
Keep Off    previous  always                      Record      RESUME_RECORDING    BACK
==========  ========  ==========================  ==========  ==================  ===============

A table is validated when a :class:`TeachingStateMachine` is built (:func:`validate_table`):
every row well-typed; for every (state, event) and every one of the 8 combinations of
:class:`Guards` exactly one row applies (complete, non-overlapping); ``REJECT`` rows stay in
their state, beep ``ERROR`` and carry no other action, and every ``ERROR`` beep is a
``REJECT``; every state is reachable from the initial state. Any violation is a
:class:`~virtual_borders.errors.StateMachineError` naming the rows concerned.

The machine only decides; the teaching run evaluates the guards before each event and carries
out the actions of the transition that :meth:`TeachingStateMachine.handle` returns.
"""

from __future__ import annotations

import enum
import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields

from virtual_borders.control.follower import FollowMode
from virtual_borders.errors import StateMachineError
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import STATE_LED, Beep, Feedback, LedColor, TeachingState
from virtual_borders.tables import check_one_row_each, check_row, unreachable

__all__ = [
    "DEFAULT_TABLE",
    "STATE_FOLLOW_MODE",
    "Action",
    "Guard",
    "Guards",
    "TeachingStateMachine",
    "Transition",
    "all_guards",
    "format_table",
    "validate_table",
]


class Action(enum.Enum):
    """What the teaching run does when a transition fires."""

    START_RECORDING = "start_recording"  # clear the pose history and start recording poses
    DISCARD_RECORDING = "discard_recording"  # drop the pose history
    RESUME_RECORDING = "resume_recording"  # keep the history and record again (forget L*)
    FREEZE_RECORDING = "freeze_recording"  # stop recording; watch for the keep-off spot L*
    COMMIT_BORDER = "commit_border"  # history + L* -> a border in the layer; publish the map
    UNDO_BORDER = "undo_border"  # remove the last committed border; publish the map
    REJECT = "reject"  # nothing happens; the error beep tells the person


@dataclass(frozen=True, slots=True)
class Guards:
    """The facts the teaching run knows when an event arrives.

    Attributes:
        recording_is_border: the pose history so far can become a border (long enough).
        has_keep_off_spot: a spot L* has been seen since entering Keep Off.
        has_borders: the border layer holds at least one committed border.
    """

    recording_is_border: bool = False
    has_keep_off_spot: bool = False
    has_borders: bool = False


class Guard(enum.Enum):
    """A condition on :class:`Guards`: one field and the value it must have (or always)."""

    ALWAYS = ("", True)
    RECORDING_IS_BORDER = ("recording_is_border", True)
    RECORDING_NOT_BORDER = ("recording_is_border", False)
    HAS_KEEP_OFF_SPOT = ("has_keep_off_spot", True)
    NO_KEEP_OFF_SPOT = ("has_keep_off_spot", False)
    HAS_BORDERS = ("has_borders", True)
    NO_BORDERS = ("has_borders", False)

    def holds(self, guards: Guards) -> bool:
        """True when ``guards`` satisfies this condition."""
        name, wanted = self.value
        return not name or bool(getattr(guards, name)) is wanted

    def describe(self) -> str:
        name, wanted = self.value
        return "always" if not name else (name if wanted else f"not {name}")


@dataclass(frozen=True, slots=True)
class Transition:
    """One row of the table: in ``source`` on ``event`` when ``guard`` holds, go to
    ``target``, let the teaching run do ``actions`` in order, and sound ``beep``."""

    source: TeachingState
    event: Event
    target: TeachingState
    actions: tuple[Action, ...]
    beep: Beep
    guard: Guard = Guard.ALWAYS

    def describe(self) -> str:
        acts = ", ".join(a.name for a in self.actions) or "-"
        return (
            f"{self.source.value} --{self.event.value} [{self.guard.describe()}]--> "
            f"{self.target.value} ({acts}; beep {self.beep.name})"
        )


_S, _R, _K = TeachingState.START, TeachingState.RECORD, TeachingState.KEEP_OFF
_N, _P = Event.NEXT, Event.PREVIOUS
_A, _B, _G = Action, Beep, Guard

DEFAULT_TABLE: tuple[Transition, ...] = (
    Transition(_S, _N, _R, (_A.START_RECORDING,), _B.START_RECORD),
    Transition(_S, _P, _S, (_A.UNDO_BORDER,), _B.UNDO, _G.HAS_BORDERS),
    Transition(_S, _P, _S, (_A.REJECT,), _B.ERROR, _G.NO_BORDERS),
    Transition(_R, _N, _K, (_A.FREEZE_RECORDING,), _B.RECORD_KEEP_OFF, _G.RECORDING_IS_BORDER),
    Transition(_R, _N, _R, (_A.REJECT,), _B.ERROR, _G.RECORDING_NOT_BORDER),
    Transition(_R, _P, _S, (_A.DISCARD_RECORDING,), _B.BACK),
    Transition(_K, _N, _S, (_A.COMMIT_BORDER,), _B.COMMIT, _G.HAS_KEEP_OFF_SPOT),
    Transition(_K, _N, _K, (_A.REJECT,), _B.ERROR, _G.NO_KEEP_OFF_SPOT),
    Transition(_K, _P, _R, (_A.RESUME_RECORDING,), _B.BACK),
)  # fmt: skip

#: How the follower moves in each state (the paper: follow in Start and Record, turn in Keep Off).
STATE_FOLLOW_MODE: dict[TeachingState, FollowMode] = {
    TeachingState.START: FollowMode.FOLLOW,
    TeachingState.RECORD: FollowMode.FOLLOW,
    TeachingState.KEEP_OFF: FollowMode.ROTATE,
}


def all_guards() -> list[Guards]:
    """Every combination of :class:`Guards` values (8 with three fields)."""
    names = [f.name for f in fields(Guards)]
    return [
        Guards(**dict(zip(names, values, strict=True)))
        for values in itertools.product((False, True), repeat=len(names))
    ]


def _check_row(index: int, row: object) -> Transition:
    row = check_row(
        "",
        index,
        row,
        Transition,
        {"source": TeachingState, "target": TeachingState, "event": Event, "guard": Guard,
         "beep": Beep},
        tuple_fields={"actions": Action},
    )  # fmt: skip
    rejects = Action.REJECT in row.actions
    if rejects and (row.actions != (Action.REJECT,) or row.target is not row.source):
        raise StateMachineError(f"row {index}: REJECT must be alone and stay: {row.describe()}")
    if rejects != (row.beep is Beep.ERROR):
        raise StateMachineError(f"row {index}: REJECT goes with beep ERROR: {row.describe()}")
    if not row.actions:
        raise StateMachineError(f"row {index} has no action: {row.describe()}")
    return row


def _check_coverage(table: Sequence[Transition]) -> None:
    cases = (
        (
            f"({state.value}, {event.value}) with {guards}",
            [t for t in table if t.source is state and t.event is event and t.guard.holds(guards)],
        )
        for state, event in itertools.product(TeachingState, Event)
        for guards in all_guards()
    )
    check_one_row_each(cases, Transition.describe)


def _check_reachable(table: Sequence[Transition], initial: TeachingState) -> None:
    missing = [s.value for s in unreachable(table, TeachingState, initial)]
    if missing:
        raise StateMachineError(f"states unreachable from {initial.value}: {', '.join(missing)}")


def validate_table(
    table: Iterable[object], initial: TeachingState = TeachingState.START
) -> tuple[Transition, ...]:
    """Check ``table`` (see the module docstring) and return it as a tuple of rows.

    Raises:
        StateMachineError: naming the offending row(s), (state, event) and guard values.
    """
    if not isinstance(initial, TeachingState):
        raise StateMachineError(f"initial state must be a TeachingState, got {initial!r}")
    rows = tuple(_check_row(i, row) for i, row in enumerate(table))
    _check_coverage(rows)
    _check_reachable(rows, initial)
    return rows


def format_table(table: Sequence[Transition] = DEFAULT_TABLE) -> str:
    """The table as a Markdown table, for documentation and ``--help`` texts."""
    lines = [
        "| state | event | guard | target | actions | beep |",
        "|---|---|---|---|---|---|",
    ]
    for t in table:
        acts = ", ".join(a.name for a in t.actions)
        lines.append(
            f"| {t.source.value} | {t.event.value} | {t.guard.describe()} | {t.target.value} "
            f"| {acts} | {t.beep.name} |"
        )
    return "\n".join(lines)


class TeachingStateMachine:
    """The teaching process as a table-driven machine that drives a :class:`Feedback`.

    Building it validates ``table`` and shows the initial state's LED. Each :meth:`handle`
    picks the one row for (state, event, guards), beeps its pattern, shows the new LED when the
    state changes, and returns the row so the caller can carry out its actions.
    """

    def __init__(
        self,
        feedback: Feedback,
        table: Iterable[Transition] = DEFAULT_TABLE,
        initial: TeachingState = TeachingState.START,
        leds: Mapping[TeachingState, LedColor] = STATE_LED,
    ) -> None:
        self._table = validate_table(table, initial)
        missing = [s.value for s in TeachingState if s not in leds]
        if missing:
            raise StateMachineError(f"no LED colour for states: {', '.join(missing)}")
        self._leds = dict(leds)
        self._index: dict[tuple[TeachingState, Event], tuple[Transition, ...]] = {
            (s, e): tuple(t for t in self._table if t.source is s and t.event is e)
            for s, e in itertools.product(TeachingState, Event)
        }
        self._feedback = feedback
        self._state = initial
        self._history: list[Transition] = []
        feedback.show_state(initial, self._leds[initial])

    @property
    def state(self) -> TeachingState:
        """The current state."""
        return self._state

    @property
    def led(self) -> LedColor:
        """The LED colour of the current state."""
        return self._leds[self._state]

    @property
    def follow_mode(self) -> FollowMode:
        """How the follower should move in the current state (:data:`STATE_FOLLOW_MODE`)."""
        return STATE_FOLLOW_MODE[self._state]

    @property
    def table(self) -> tuple[Transition, ...]:
        """The validated transition table."""
        return self._table

    @property
    def history(self) -> tuple[Transition, ...]:
        """Every transition taken so far, oldest first."""
        return tuple(self._history)

    def transition_for(self, event: Event, guards: Guards) -> Transition:
        """The row that :meth:`handle` would take now, without taking it."""
        if not isinstance(event, Event):
            raise StateMachineError(f"event must be an Event, got {event!r}")
        if not isinstance(guards, Guards):
            raise StateMachineError(f"guards must be Guards, got {guards!r}")
        rows = self._index[(self._state, event)]
        return next(t for t in rows if t.guard.holds(guards))

    def handle(self, event: Event, guards: Guards | None = None) -> Transition:
        """Take the transition for ``event`` under ``guards`` (default: all False).

        Tells the feedback: the beep of the row, then the LED if the state changed.
        """
        row = self.transition_for(event, guards if guards is not None else Guards())
        self._history.append(row)
        self._feedback.beep(row.beep)
        if row.target is not self._state:
            self._state = row.target
            self._feedback.show_state(row.target, self._leds[row.target])
        return row
