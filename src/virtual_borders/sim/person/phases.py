"""The simulated person's plan as a state machine: an enum of phases and one validated table.

The person's phases (:class:`PersonPhase`) and what moves them on (:class:`Cue`: something the
person has seen happen). :data:`PERSON_TABLE`, one row per line (``guard`` decides between
rows of one (phase, cue)):

===============  ==============  ==============  ===============  ======================
phase            cue             guard           target           actions
===============  ==============  ==============  ===============  ======================
lead_behind      behind_reached  always          lead_onto_start  -
lead_onto_start  record_shown    always          record           BEGIN_RECORD
record           keep_off_shown  always          keep_off         BEGIN_KEEP_OFF
record           start_shown     always          lead_behind      FORGET_EARLY_START
keep_off         committed       more_borders    lead_behind      NEXT_BORDER
keep_off         committed       last_border     done             FINISH
===============  ==============  ==============  ===============  ======================

``lead_behind`` and ``lead_onto_start`` are the two halves of the approach in Start (first a
point a little behind the border's start, then onto the start, see
:mod:`~virtual_borders.sim.person.guide`). ``*_shown`` and ``committed`` are the LED answering
the code the person made: green after ``next`` in Start, red after ``next`` in Record, blue
after ``previous`` in Record (an early start undone) and blue after ``next`` in Keep Off.

A table is validated when a :class:`PersonMachine` is built (:func:`validate_person_table`):
every row well-typed and with a known guard; for every (phase, cue) that has rows, exactly one
row applies whether or not the border is the last one; every phase reachable from the
initial phase; every phase but the final ones (``done``) has a way out and none of those has
one; from every phase a final phase can be reached. A violation is a
:class:`~virtual_borders.errors.StateMachineError` naming the rows or phases concerned.
"""

from __future__ import annotations

import enum
import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from virtual_borders.errors import StateMachineError
from virtual_borders.tables import check_ends, check_one_row_each, check_row, unreachable

__all__ = [
    "FINAL_PHASES",
    "PERSON_TABLE",
    "Cue",
    "PersonMachine",
    "PersonPhase",
    "PhaseAction",
    "PhaseGuard",
    "PhaseTransition",
    "validate_person_table",
]


class PersonPhase(enum.Enum):
    """What the person is doing."""

    LEAD_BEHIND = "lead_behind"  # Start: leading the robot to a point behind the border's start
    LEAD_ONTO_START = "lead_onto_start"  # Start: onto the start, lined up; then ``next``
    RECORD = "record"  # leading it along the border; ``next`` at its end
    KEEP_OFF = "keep_off"  # sweeping the dot to the keep-off point; ``next`` there
    DONE = "done"  # every border taught

    @property
    def in_start(self) -> bool:
        """The person is bringing the robot to a border's start (the LED shows Start)."""
        return self in (PersonPhase.LEAD_BEHIND, PersonPhase.LEAD_ONTO_START)


class Cue(enum.Enum):
    """What the person has seen that moves the plan on."""

    BEHIND_REACHED = "behind_reached"  # the robot got to the point behind the start (or won't)
    RECORD_SHOWN = "record_shown"  # the LED answered ``next`` in Start: recording
    KEEP_OFF_SHOWN = "keep_off_shown"  # the LED answered ``next`` in Record: Keep Off
    START_SHOWN = "start_shown"  # the LED answered ``previous`` in Record: back in Start
    COMMITTED = "committed"  # the LED answered ``next`` in Keep Off: the border is taught


class PhaseAction(enum.Enum):
    """What the person does when a transition fires."""

    BEGIN_RECORD = "begin_record"  # lead from the border's start; plan to notice an early start
    BEGIN_KEEP_OFF = "begin_keep_off"  # start the sweep towards the keep-off point
    FORGET_EARLY_START = "forget_early_start"  # the early start is undone: approach properly
    NEXT_BORDER = "next_border"  # on to the next border (drawing whether to start early)
    FINISH = "finish"  # the last border is taught


class PhaseGuard(enum.Enum):
    """A condition on whether the border being taught is the last one."""

    ALWAYS = "always"
    MORE_BORDERS = "more_borders"
    LAST_BORDER = "last_border"

    def holds(self, last_border: bool) -> bool:
        """True when this condition holds for ``last_border``."""
        if self is PhaseGuard.ALWAYS:
            return True
        return last_border is (self is PhaseGuard.LAST_BORDER)


@dataclass(frozen=True, slots=True)
class PhaseTransition:
    """One row: in ``source`` on ``cue`` when ``guard`` holds, do ``actions``, go to ``target``."""

    source: PersonPhase
    cue: Cue
    target: PersonPhase
    actions: tuple[PhaseAction, ...] = ()
    guard: PhaseGuard = PhaseGuard.ALWAYS

    def describe(self) -> str:
        acts = ", ".join(a.name for a in self.actions) or "-"
        return (
            f"{self.source.value} --{self.cue.value} [{self.guard.value}]--> "
            f"{self.target.value} ({acts})"
        )


_P, _C, _A, _G = PersonPhase, Cue, PhaseAction, PhaseGuard

PERSON_TABLE: tuple[PhaseTransition, ...] = (
    PhaseTransition(_P.LEAD_BEHIND, _C.BEHIND_REACHED, _P.LEAD_ONTO_START),
    PhaseTransition(_P.LEAD_ONTO_START, _C.RECORD_SHOWN, _P.RECORD, (_A.BEGIN_RECORD,)),
    PhaseTransition(_P.RECORD, _C.KEEP_OFF_SHOWN, _P.KEEP_OFF, (_A.BEGIN_KEEP_OFF,)),
    PhaseTransition(_P.RECORD, _C.START_SHOWN, _P.LEAD_BEHIND, (_A.FORGET_EARLY_START,)),
    PhaseTransition(_P.KEEP_OFF, _C.COMMITTED, _P.LEAD_BEHIND, (_A.NEXT_BORDER,), _G.MORE_BORDERS),
    PhaseTransition(_P.KEEP_OFF, _C.COMMITTED, _P.DONE, (_A.FINISH,), _G.LAST_BORDER),
)  # fmt: skip

#: Phases in which the plan ends: no way out, and every other phase leads to one.
FINAL_PHASES: frozenset[PersonPhase] = frozenset({PersonPhase.DONE})


def _check_row(index: int, row: object) -> PhaseTransition:
    return check_row(
        "person table",
        index,
        row,
        PhaseTransition,
        {"source": PersonPhase, "target": PersonPhase, "cue": Cue, "guard": PhaseGuard},
        tuple_fields={"actions": PhaseAction},
    )


def _check_coverage(rows: Sequence[PhaseTransition]) -> None:
    cases = (
        (
            f"({phase.value}, {cue.value}) with last_border={last}",
            [t for t in matching_rows if t.guard.holds(last)],
        )
        for phase, cue in itertools.product(PersonPhase, Cue)
        if (matching_rows := [t for t in rows if t.source is phase and t.cue is cue])
        for last in (False, True)
    )
    check_one_row_each(cases, PhaseTransition.describe, "person table")


def _check_graph(
    rows: Sequence[PhaseTransition], initial: PersonPhase, final: frozenset[PersonPhase]
) -> None:
    missing = [p.value for p in unreachable(rows, PersonPhase, initial)]
    if missing:
        raise StateMachineError(
            f"person phases unreachable from {initial.value}: {', '.join(missing)}"
        )
    check_ends(rows, PersonPhase, final, "person phase")


def validate_person_table(
    table: Iterable[object],
    initial: PersonPhase = PersonPhase.LEAD_BEHIND,
    final: frozenset[PersonPhase] = FINAL_PHASES,
) -> tuple[PhaseTransition, ...]:
    """Check ``table`` (see the module docstring) and return it as a tuple of rows.

    Raises:
        StateMachineError: naming the offending row(s) or phase(s).
    """
    if not isinstance(initial, PersonPhase) or not all(isinstance(p, PersonPhase) for p in final):
        raise StateMachineError("initial and final phases must be PersonPhase members")
    if not final:
        raise StateMachineError("the person table needs at least one final phase")
    rows = tuple(_check_row(i, row) for i, row in enumerate(table))
    _check_coverage(rows)
    _check_graph(rows, initial, final)
    return rows


class PersonMachine:
    """The person's current phase, moved on only through the validated table."""

    def __init__(
        self,
        table: Iterable[PhaseTransition] = PERSON_TABLE,
        initial: PersonPhase = PersonPhase.LEAD_BEHIND,
        final: frozenset[PersonPhase] = FINAL_PHASES,
    ) -> None:
        self._table = validate_person_table(table, initial, final)
        self._final = final
        self.phase = initial
        self.history: list[PhaseTransition] = []

    @property
    def table(self) -> tuple[PhaseTransition, ...]:
        """The validated table."""
        return self._table

    @property
    def done(self) -> bool:
        """The plan has ended (a final phase)."""
        return self.phase in self._final

    def fire(self, cue: Cue, last_border: bool = False) -> PhaseTransition:
        """Take the row for ``cue`` in the current phase and return it (its actions are the
        caller's to carry out). A cue the phase has no row for is a StateMachineError."""
        for row in self._table:
            if row.source is self.phase and row.cue is cue and row.guard.holds(last_border):
                self.phase = row.target
                self.history.append(row)
                return row
        raise StateMachineError(
            f"the person has no transition for {cue.value} in {self.phase.value}"
        )
