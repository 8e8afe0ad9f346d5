"""The sim node against the teach node in-process, with a scripted stand-in for the simulator:
frames flow out, commands flow back, the person sees the LED state and presses buttons
through the services."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import Beep, LedColor, TeachingState
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros.sim_node import SimNode, SimNodeConfig, mount_arguments
from virtual_borders.ros.teach_node import TeachNode
from virtual_borders.teaching.protocols import SensorFrame

from .conftest import Graph

pytestmark = pytest.mark.ros


PRIOR = OccupancyGrid(np.zeros((40, 40), np.int8), 0.05)


@dataclass
class ScriptedSim:
    """Robot + Feedback like ``Simulation``: 15 Hz, presses ``next`` once it sees Start."""

    clock_s: float = 0.0
    done: bool = False
    true_pose: Pose2D = field(default_factory=lambda: Pose2D(1.0, 1.0))
    estimated_pose: Pose2D = field(default_factory=lambda: Pose2D(1.0, 1.0))
    commands: list[VelocityCommand] = field(default_factory=list)
    states: list[TeachingState] = field(default_factory=list)
    beeps: list[Beep] = field(default_factory=list)
    _pressed: bool = False

    def sense(self) -> SensorFrame:
        info = kinect_camera_info(160, 120)
        bgr = np.full((120, 160, 3), 60, np.uint8)
        depth = np.full((120, 160), 1200, np.uint16)
        return SensorFrame(self.clock_s, bgr, depth, info, CameraMount(), Pose2D(1.0, 1.0))

    def drive(self, command: VelocityCommand) -> None:
        self.commands.append(command)
        self.clock_s = round(self.clock_s + 1 / 15, 9)

    def button_events(self) -> list[Event]:
        if self.states and not self._pressed:
            self._pressed = True
            return [Event.NEXT]
        return []

    def show_state(self, state: TeachingState, led: LedColor) -> None:
        self.states.append(state)

    def beep(self, pattern: Beep) -> None:
        self.beeps.append(pattern)


def test_sim_node_drives_the_teach_node_and_presses_its_buttons(graph: Graph) -> None:
    sim = ScriptedSim()
    teach = graph.add(TeachNode(context=graph.context))
    node = graph.add(SimNode(SimNodeConfig(scenario="scripted"), PRIOR, sim, context=graph.context))
    assert graph.spin_until(lambda: TeachingState.RECORD in sim.states, 10.0)
    assert sim.states[0] is TeachingState.START
    assert graph.spin_until(lambda: Beep.START_RECORD in sim.beeps, 2.0)
    assert teach.session is not None
    assert teach.session.state is TeachingState.RECORD
    assert graph.spin_until(lambda: teach.active, 2.0)  # the simulated operator activated it
    assert graph.spin_until(lambda: sim.clock_s > 1.0, 5.0)
    assert len(sim.commands) >= 15
    assert all(c.is_stop for c in sim.commands)  # no spot in the frames: the robot stays put
    assert not node.finished


def test_sim_node_config_and_mount_arguments() -> None:
    with pytest.raises(ConfigError, match="speed"):
        SimNodeConfig(speed=0.0)
    with pytest.raises(ConfigError, match="positive"):
        SimNodeConfig(cmd_timeout_s=0.0)
    with pytest.raises(ConfigError, match="--ideal"):
        SimNodeConfig(speed=2.0)
    assert SimNodeConfig(speed=2.0, realistic=False).speed == 2.0
    args = mount_arguments(CameraMount(z_m=0.4, pitch_rad=0.5))
    assert "-p mount.z_m:=0.4" in args
    assert "-p mount.pitch_rad:=0.5" in args
    assert len(args) == 6
