"""The built-in simulator: a world from a map, a differential-drive robot, an RGB-D camera
that renders the floor, walls and the laser spot, and a person with a laser pointer.

``Simulation(load_scenario("carpet"))`` is a teaching ``Robot`` and a ``Feedback`` sink;
see :mod:`virtual_borders.sim.simulation`.
"""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.sim.person import PersonAction, PersonProfile, SimulatedPerson
    from virtual_borders.sim.render import (
        CameraConfig,
        ReferenceRenderer,
        RgbdRenderer,
        default_mount,
        warm_up_renderer,
    )
    from virtual_borders.sim.robot import DiffDriveRobot, RobotConfig
    from virtual_borders.sim.scenario import (
        Distractor,
        FloorRegion,
        GroundTruthBorder,
        Lighting,
        Scenario,
        SunPatch,
        load_scenario,
        scenario_names,
    )
    from virtual_borders.sim.simulation import Simulation
    from virtual_borders.sim.topview import depth_false_color, top_view
    from virtual_borders.sim.world import World, WorldConfig

__all__ = [
    "CameraConfig",
    "DiffDriveRobot",
    "Distractor",
    "FloorRegion",
    "GroundTruthBorder",
    "Lighting",
    "PersonAction",
    "PersonProfile",
    "ReferenceRenderer",
    "RgbdRenderer",
    "RobotConfig",
    "Scenario",
    "SimulatedPerson",
    "Simulation",
    "SunPatch",
    "World",
    "WorldConfig",
    "default_mount",
    "depth_false_color",
    "load_scenario",
    "scenario_names",
    "top_view",
    "warm_up_renderer",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "person": (
        "PersonAction",
        "PersonProfile",
        "SimulatedPerson",
    ),
    "render": (
        "CameraConfig",
        "ReferenceRenderer",
        "RgbdRenderer",
        "default_mount",
        "warm_up_renderer",
    ),
    "robot": (
        "DiffDriveRobot",
        "RobotConfig",
    ),
    "scenario": (
        "Distractor",
        "FloorRegion",
        "GroundTruthBorder",
        "Lighting",
        "Scenario",
        "SunPatch",
        "load_scenario",
        "scenario_names",
    ),
    "simulation": ("Simulation",),
    "topview": (
        "depth_false_color",
        "top_view",
    ),
    "world": (
        "World",
        "WorldConfig",
    ),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
