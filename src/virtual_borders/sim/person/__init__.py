"""The simulated person who teaches borders with a laser pointer (see :mod:`.person`).

Modules: :mod:`.profile` (how a person handles the pointer), :mod:`.tuning` (the habits every
person shares: each threshold named, with its unit and reason), :mod:`.phases` (the plan as a
state machine: phases and one validated table), :mod:`.view` (what they see of the room and
know of the robot's view), :mod:`.belief` (what they believe of that view and of the
robot's stop distance, and how they learn), :mod:`.watch` (what they make of the robot's
motion, and their patience), :mod:`.hand` (standing and tremor), :mod:`.codes` (blink codes
and buttons),
:mod:`.guide` (approach, recording, corners and finish along a border), :mod:`.keep_off`
(showing the side to keep off) and :mod:`.person` (the whole plan).
"""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.sim.person.person import PersonAction, SimulatedPerson
    from virtual_borders.sim.person.phases import (
        PERSON_TABLE,
        Cue,
        PersonPhase,
        validate_person_table,
    )
    from virtual_borders.sim.person.profile import NovicePopulation, PersonProfile
    from virtual_borders.sim.person.tuning import PersonTuning
    from virtual_borders.sim.person.watch import PatienceLevel

__all__ = [
    "PERSON_TABLE",
    "Cue",
    "NovicePopulation",
    "PatienceLevel",
    "PersonAction",
    "PersonPhase",
    "PersonProfile",
    "PersonTuning",
    "SimulatedPerson",
    "validate_person_table",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "person": ("PersonAction", "SimulatedPerson"),
    "phases": ("PERSON_TABLE", "Cue", "PersonPhase", "validate_person_table"),
    "profile": ("NovicePopulation", "PersonProfile"),
    "tuning": ("PersonTuning",),
    "watch": ("PatienceLevel",),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
