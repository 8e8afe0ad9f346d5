"""The simulated person who teaches borders with a laser pointer (see :mod:`.person`).

Modules: :mod:`.profile` (how a person handles the pointer), :mod:`.view` (what they see of
the room and know of the robot's view), :mod:`.watch` (what they make of the robot's motion),
:mod:`.hand` (standing and tremor), :mod:`.codes` (blink codes and buttons),
:mod:`.guide` (approach, recording, corners and finish along a border), :mod:`.keep_off`
(showing the side to keep off) and :mod:`.person` (the whole plan).
"""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.sim.person.person import PersonAction, SimulatedPerson
    from virtual_borders.sim.person.profile import PersonProfile

__all__ = ["PersonAction", "PersonProfile", "SimulatedPerson"]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "person": (
        "PersonAction",
        "SimulatedPerson",
    ),
    "profile": ("PersonProfile",),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
