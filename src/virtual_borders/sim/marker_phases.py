"""What the simulated marker person does with the card: an enum of phases, one validated table.

The marker person (:class:`~virtual_borders.sim.marker_sim.MarkerSimulation`) is the pointer
person of :mod:`virtual_borders.sim.person` (their plan, hand and codes) holding cards instead
of a pointer. What they do with the card is a small machine of its own:
:class:`CardPhase`, moved on by :class:`CardCue` (what happened to the person's plan since the
last frame) through :data:`CARD_TABLE`:

=========  ==========  =========  ==================================================
phase      cue         target     meaning
=========  ==========  =========  ==================================================
hidden     dot_back    follow     the pointer person would show a dot again: card up
hidden     code_begun  turning    a code: turn the card to its event side
follow     dot_lost    hidden     the pointer person would have lost the dot: card down
follow     code_begun  turning    a code: turn the card to its event side
turning    turned      event      turned (after ``swap_s``): the event card is shown
turning    code_begun  turning    the code made again: the turn starts over
turning    code_ended  follow     the code is over before the turn was done
event      code_begun  turning    the code made again: turned away and back
event      code_ended  follow     the LED answered: back to the follow side
=========  ==========  =========  ==================================================

A cue a phase has no row for changes nothing. The table is validated when a
:class:`CardMachine` is built (:mod:`virtual_borders.tables`): rows well-typed, at most one
row per (phase, cue), every phase reachable from ``hidden`` and every phase leading back to
it (the card is handled as long as the run lasts). A violation is a StateMachineError.
"""

from __future__ import annotations

import enum
import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from virtual_borders.errors import StateMachineError
from virtual_borders.tables import check_one_row_each, check_row, reachable, unreachable

__all__ = [
    "CARD_TABLE",
    "CardCue",
    "CardMachine",
    "CardPhase",
    "CardTransition",
    "validate_card_table",
]


class CardPhase(enum.Enum):
    """What the person does with the card."""

    HIDDEN = "hidden"  # no card in view: where the pointer person has no dot
    FOLLOW = "follow"  # the follow card over the floor point the robot should go to
    TURNING = "turning"  # turning the card to its event side: out of view
    EVENT = "event"  # the next / previous card shown until the LED answers


class CardCue(enum.Enum):
    """What happened to the person's plan since the last frame."""

    DOT_BACK = "dot_back"  # the pointer person would show a dot again
    DOT_LOST = "dot_lost"  # the pointer person would have no dot
    CODE_BEGUN = "code_begun"  # the person began a code (or made it again)
    TURNED = "turned"  # the card has been turned for ``swap_s``
    CODE_ENDED = "code_ended"  # the code is over (the LED answered, or the person gave up)


@dataclass(frozen=True, slots=True)
class CardTransition:
    """One row: in ``source`` on ``cue`` go to ``target``."""

    source: CardPhase
    cue: CardCue
    target: CardPhase

    def describe(self) -> str:
        return f"{self.source.value} --{self.cue.value}--> {self.target.value}"


_P, _C, _T = CardPhase, CardCue, CardTransition

CARD_TABLE: tuple[CardTransition, ...] = (
    _T(_P.HIDDEN, _C.DOT_BACK, _P.FOLLOW),
    _T(_P.HIDDEN, _C.CODE_BEGUN, _P.TURNING),
    _T(_P.FOLLOW, _C.DOT_LOST, _P.HIDDEN),
    _T(_P.FOLLOW, _C.CODE_BEGUN, _P.TURNING),
    _T(_P.TURNING, _C.TURNED, _P.EVENT),
    _T(_P.TURNING, _C.CODE_BEGUN, _P.TURNING),
    _T(_P.TURNING, _C.CODE_ENDED, _P.FOLLOW),
    _T(_P.EVENT, _C.CODE_BEGUN, _P.TURNING),
    _T(_P.EVENT, _C.CODE_ENDED, _P.FOLLOW),
)


def validate_card_table(
    table: Iterable[object], initial: CardPhase = CardPhase.HIDDEN
) -> tuple[CardTransition, ...]:
    """Check ``table`` (see the module docstring) and return it as a tuple of rows.

    Raises:
        StateMachineError: naming the offending row(s) or phase(s).
    """
    fields = {"source": CardPhase, "cue": CardCue, "target": CardPhase}
    rows = tuple(
        check_row("card table", i, row, CardTransition, fields) for i, row in enumerate(table)
    )
    cases = (
        (f"({phase.value}, {cue.value})", matching)
        for phase, cue in itertools.product(CardPhase, CardCue)
        if (matching := [t for t in rows if t.source is phase and t.cue is cue])
    )
    check_one_row_each(cases, CardTransition.describe, "card table")
    missing = [p.value for p in unreachable(rows, CardPhase, initial)]
    if missing:
        raise StateMachineError(
            f"card phases unreachable from {initial.value}: {', '.join(missing)}"
        )
    stuck = [p.value for p in CardPhase if initial not in reachable(rows, p)]
    if stuck:
        raise StateMachineError(
            f"card phases that never lead back to {initial.value}: {', '.join(stuck)}"
        )
    return rows


class CardMachine:
    """The card's current phase, moved on only through the validated table."""

    def __init__(
        self,
        table: Sequence[CardTransition] = CARD_TABLE,
        initial: CardPhase = CardPhase.HIDDEN,
    ) -> None:
        self._table = validate_card_table(table, initial)
        self.phase = initial

    def fire(self, cue: CardCue) -> CardPhase:
        """Take the row for ``cue`` in the current phase (none: stay); the new phase."""
        for row in self._table:
            if row.source is self.phase and row.cue is cue:
                self.phase = row.target
                break
        return self.phase
