"""The simulated person's state machine: the table is validated when built; the tuning."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.errors import ConfigError, StateMachineError
from virtual_borders.evaluation.experiments import set_parameter
from virtual_borders.evaluation.runs import RunSpec
from virtual_borders.sim.person import PERSON_TABLE, Cue, PersonPhase, SimulatedPerson
from virtual_borders.sim.person.phases import (
    PersonMachine,
    PhaseAction,
    PhaseGuard,
    PhaseTransition,
    validate_person_table,
)
from virtual_borders.sim.person.tuning import PersonTuning, WatchTuning

_P, _C = PersonPhase, Cue


def _without(source: PersonPhase, cue: Cue) -> list[PhaseTransition]:
    return [t for t in PERSON_TABLE if not (t.source is source and t.cue is cue)]


def test_the_default_table_is_valid_and_every_phase_is_in_it() -> None:
    rows = validate_person_table(PERSON_TABLE)
    assert rows == PERSON_TABLE
    assert {t.source for t in rows} | {t.target for t in rows} == set(PersonPhase)


def test_a_whole_border_walks_the_table_to_done() -> None:
    machine = PersonMachine()
    machine.fire(_C.BEHIND_REACHED)
    assert machine.fire(_C.RECORD_SHOWN).actions == (PhaseAction.BEGIN_RECORD,)
    machine.fire(_C.START_SHOWN)  # an early start undone
    assert machine.phase is _P.LEAD_BEHIND
    for cue in (_C.BEHIND_REACHED, _C.RECORD_SHOWN, _C.KEEP_OFF_SHOWN):
        machine.fire(cue)
    assert machine.fire(_C.COMMITTED, last_border=False).target is _P.LEAD_BEHIND
    for cue in (_C.BEHIND_REACHED, _C.RECORD_SHOWN, _C.KEEP_OFF_SHOWN):
        machine.fire(cue)
    assert machine.fire(_C.COMMITTED, last_border=True).actions == (PhaseAction.FINISH,)
    assert machine.done and len(machine.history) == 11


def test_a_cue_the_phase_has_no_row_for_is_an_error() -> None:
    with pytest.raises(StateMachineError, match="committed in lead_behind"):
        PersonMachine().fire(_C.COMMITTED)


def test_an_unreachable_phase_is_rejected() -> None:
    table = _without(_P.RECORD, _C.KEEP_OFF_SHOWN)
    with pytest.raises(StateMachineError, match="unreachable from lead_behind: keep_off"):
        validate_person_table(table)


def test_a_phase_without_a_way_out_is_rejected() -> None:
    # keep_off can be reached but never left: the person would hang there
    table = [t for t in PERSON_TABLE if t.source is not _P.KEEP_OFF]
    table.append(PhaseTransition(_P.KEEP_OFF, _C.COMMITTED, _P.KEEP_OFF))
    table.append(PhaseTransition(_P.LEAD_BEHIND, _C.COMMITTED, _P.DONE))
    with pytest.raises(StateMachineError, match="no way out: keep_off"):
        validate_person_table(table)


def test_a_loop_that_never_ends_is_rejected() -> None:
    # every phase is reached and has a way out, but record and keep_off only lead to each
    # other: a person who starts recording is never done
    table = [
        PhaseTransition(_P.LEAD_BEHIND, _C.BEHIND_REACHED, _P.LEAD_ONTO_START),
        PhaseTransition(_P.LEAD_BEHIND, _C.COMMITTED, _P.DONE),
        PhaseTransition(_P.LEAD_ONTO_START, _C.RECORD_SHOWN, _P.RECORD),
        PhaseTransition(_P.RECORD, _C.KEEP_OFF_SHOWN, _P.KEEP_OFF),
        PhaseTransition(_P.KEEP_OFF, _C.COMMITTED, _P.RECORD),
    ]
    with pytest.raises(
        StateMachineError, match="never lead to the end: lead_onto_start, record, keep_off"
    ):
        validate_person_table(table)


def test_overlapping_rows_are_rejected() -> None:
    extra = PhaseTransition(_P.RECORD, _C.START_SHOWN, _P.KEEP_OFF, guard=PhaseGuard.LAST_BORDER)
    with pytest.raises(StateMachineError, match=r"overlapping rows for \(record, start_shown\)"):
        validate_person_table([*PERSON_TABLE, extra])


def test_a_final_phase_with_a_way_out_is_rejected() -> None:
    table = [*PERSON_TABLE, PhaseTransition(_P.DONE, _C.BEHIND_REACHED, _P.LEAD_ONTO_START)]
    with pytest.raises(StateMachineError, match="final person phases with a way out: done"):
        validate_person_table(table)


def test_guards_must_cover_both_cases_once() -> None:
    table = [t for t in PERSON_TABLE if t.guard is not PhaseGuard.LAST_BORDER]
    with pytest.raises(StateMachineError, match=r"no row for \(keep_off, committed\)"):
        validate_person_table(table)


def test_rows_of_the_wrong_type_are_rejected() -> None:
    with pytest.raises(StateMachineError, match="row 0 is not a PhaseTransition"):
        validate_person_table([("lead_behind", "behind_reached", "record")])
    bad = PhaseTransition(_P.RECORD, _C.START_SHOWN, "lead_behind")  # type: ignore[arg-type]
    with pytest.raises(StateMachineError, match="wrong type"):
        validate_person_table([*PERSON_TABLE, bad])


def test_the_person_starts_behind_the_start_and_leads_onto_it_in_one_frame() -> None:
    from virtual_borders.frames import Pose2D
    from virtual_borders.interaction.feedback import TeachingState

    person = SimulatedPerson(room(), rng=np.random.default_rng(0))
    phases = [person.phase]
    assert not person.done
    # standing on the square's first vertex: no point behind it leads anywhere nearer
    person.update(0.0, Pose2D(1.0, 1.0, 0.0), TeachingState.START)
    person.update(2.0, Pose2D(1.0, 1.0, 0.0), TeachingState.START)
    phases.append(person.phase)
    assert phases == [_P.LEAD_BEHIND, _P.LEAD_ONTO_START]
    assert [t.cue for t in person.machine.history] == [_C.BEHIND_REACHED]
    with pytest.raises(ConfigError):
        person.start_in(_P.DONE)


def test_every_habit_is_a_named_parameter_a_sweep_can_set() -> None:
    spec = set_parameter(RunSpec("carpet"), "profile.tuning.guide.corner_turn_rad", 0.6)
    assert spec.profile.tuning.guide.corner_turn_rad == 0.6
    assert spec.profile.tuning.keep_off == RunSpec("carpet").profile.tuning.keep_off
    with pytest.raises(ConfigError, match="at least 1"):
        replace(PersonTuning(), watch=WatchTuning(blind_memory=0))
