"""The marker person's card phases: the table, its validation and the machine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.errors import StateMachineError
from virtual_borders.sim.marker_phases import (
    CARD_TABLE,
    CardCue,
    CardMachine,
    CardPhase,
    CardTransition,
    validate_card_table,
)
from virtual_borders.sim.marker_sim import CardHandling, CardPopulation

P, C, T = CardPhase, CardCue, CardTransition


def test_a_code_turns_the_card_shows_the_event_and_comes_back() -> None:
    machine = CardMachine()
    assert machine.phase is P.HIDDEN
    steps = [
        (C.DOT_BACK, P.FOLLOW),
        (C.TURNED, P.FOLLOW),  # no row: nothing changes
        (C.CODE_BEGUN, P.TURNING),
        (C.DOT_LOST, P.TURNING),  # the dot does not matter while a code is made
        (C.TURNED, P.EVENT),
        (C.CODE_BEGUN, P.TURNING),  # made again: turned away and back
        (C.TURNED, P.EVENT),
        (C.CODE_ENDED, P.FOLLOW),
        (C.DOT_LOST, P.HIDDEN),
    ]
    for cue, phase in steps:
        assert machine.fire(cue) is phase, cue


def test_the_table_is_valid_and_every_phase_is_in_it() -> None:
    rows = validate_card_table(CARD_TABLE)
    assert rows == CARD_TABLE
    assert {r.source for r in rows} == set(CardPhase)


def test_overlapping_rows_are_refused() -> None:
    table = (*CARD_TABLE, T(P.EVENT, C.CODE_ENDED, P.HIDDEN))
    with pytest.raises(StateMachineError, match=r"card table: overlapping rows for \(event"):
        validate_card_table(table)


def test_an_unreachable_phase_is_refused() -> None:
    table = tuple(r for r in CARD_TABLE if r.target is not P.EVENT)
    with pytest.raises(StateMachineError, match="card phases unreachable from hidden: event"):
        validate_card_table(table)


def test_a_phase_that_never_leads_back_is_refused() -> None:
    table = tuple(r for r in CARD_TABLE if r.source is not P.EVENT)
    with pytest.raises(StateMachineError, match="never lead back to hidden: event"):
        validate_card_table(table)


def test_rows_of_the_wrong_type_are_refused() -> None:
    with pytest.raises(StateMachineError, match="card table row 0 is not a CardTransition"):
        validate_card_table(["hidden"])
    bad = T(P.HIDDEN, "dot_back", P.FOLLOW)  # type: ignore[arg-type]
    with pytest.raises(StateMachineError, match="card table row 1 has a field of the wrong type"):
        validate_card_table((CARD_TABLE[0], bad))


def test_sampled_card_handling_follows_the_population_fields() -> None:
    pop = CardPopulation(tilt_sigma=0.1, occlusion_sigma=0.2, occlusion_max=0.21)
    drawn = CardHandling.sample(np.random.default_rng(3), pop)
    z = np.random.default_rng(3).standard_normal(4)
    base = CardHandling.novice()
    assert drawn.tilt_jitter_rad == pytest.approx(base.tilt_jitter_rad * math.exp(0.1 * z[0]))
    occlusion = min(base.max_occlusion * math.exp(0.2 * z[1]), 0.21)
    assert drawn.max_occlusion == pytest.approx(occlusion)
    assert drawn.swap_s == pytest.approx(base.swap_s * math.exp(pop.swap_sigma * z[2]))
    assert drawn.lift_rate_hz == pytest.approx(base.lift_rate_hz * math.exp(pop.lift_sigma * z[3]))
