"""The whole simulated teaching session: world, robot, camera and person on one clock.

:class:`Simulation` is a :class:`~virtual_borders.teaching.protocols.Robot` (``sense``,
``drive``, ``button_events``) and a :class:`~virtual_borders.interaction.feedback.Feedback`
(``show_state``, ``beep``), so the teaching loop drives it like a real robot::

    while not sim.done:
        frame = sim.sense()
        sim.drive(controller(frame))

Each :meth:`drive` applies the command for one frame period (``1 / frame_rate_hz`` s, 15 Hz
by default, about what the paper's Kinect pipeline ran at), advances the clock and lets the
person react to the robot's true pose and the LED colour last shown. Robot, camera noise and
person each draw from their own generator spawned from ``seed``, so a run is reproducible.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import Beep, LedColor, TeachingState
from virtual_borders.sim.memo import IdentityMemo
from virtual_borders.sim.person import PersonProfile, SimulatedPerson
from virtual_borders.sim.render import CameraConfig, RgbdRenderer
from virtual_borders.sim.robot import DiffDriveRobot, RobotConfig
from virtual_borders.sim.scenario import Scenario
from virtual_borders.sim.world import World
from virtual_borders.teaching.protocols import SensorFrame

__all__ = ["Simulation"]

_WORLDS: IdentityMemo[World] = IdentityMemo(9)
#: renderer_for's templates (renderers that never render), by world and camera config
_RENDERERS: IdentityMemo[RgbdRenderer] = IdentityMemo(4)


def world_for(scenario: Scenario) -> World:
    """The :class:`World` of ``scenario``, built once per scenario object (textures cost)."""
    return _WORLDS.get((scenario,), lambda: World(scenario))


def renderer_for(world: World, camera: CameraConfig | None = None) -> RgbdRenderer:
    """A fresh :class:`RgbdRenderer` of ``world`` and ``camera`` (None: the default camera).

    The renderer's tables (every pixel's ray, the noise banks, the packed texture) depend on
    the world and the camera only and cost about a tenth of a second: they are made once per
    world and camera object, in a template that never renders, and each call returns a
    shallow copy of it. A copy shares the template's arrays, which rendering only reads; what
    a renderer changes as it renders (the last frame's scene, kept for a robot that stands
    still, and ``scene_reuses``) it sets on itself, so copies are as independent as new
    renderers (``tests/sim/test_sim_simulation.py`` renders with two at once).
    """
    return copy.copy(_RENDERERS.get((world, camera), lambda: RgbdRenderer(world, camera)))


class Simulation:
    """A scenario with a robot, its RGB-D camera and a person with a laser pointer.

    Args:
        scenario: the world and its ground-truth borders.
        profile: the person (default the expert).
        seed: seeds every random draw of the run.
        start_index: which of ``scenario.start_poses`` the robot starts from (wraps around).
        frame_rate_hz: camera frames (and simulation steps) per second.
        robot, camera: the robot's and the camera's configurations.
        borders: which ground-truth borders the person teaches (names or indices; default
            all, in order).
        max_duration_s: the run is ``done`` (``timed_out``) after this much simulated time.
        region_rendering: :meth:`sense` gives frames whose pixels are rendered when a reader
            asks for them (``SensorFrame.fill``, the read contract of
            :mod:`virtual_borders.teaching.protocols`; the teaching session asks for its
            search window, and for the whole frame before it reads beyond it), the same to
            the bit where rendered. Off (every frame rendered in full) for readers that do
            not ask, such as the live view and the ROS bridge.
    """

    def __init__(
        self,
        scenario: Scenario,
        profile: PersonProfile | None = None,
        seed: int = 0,
        *,
        start_index: int = 0,
        frame_rate_hz: float = 15.0,
        robot: RobotConfig | None = None,
        camera: CameraConfig | None = None,
        borders: Sequence[str | int] | None = None,
        max_duration_s: float = 900.0,
        region_rendering: bool = False,
    ) -> None:
        if not frame_rate_hz > 0:
            raise ConfigError(f"frame_rate_hz must be positive, got {frame_rate_hz}")
        self.scenario = scenario
        self.frame_period_s = 1.0 / frame_rate_hz
        self.max_duration_s = max_duration_s
        self.region_rendering = region_rendering
        seeds = np.random.SeedSequence(seed).spawn(3)
        rng_robot, self._rng_camera, rng_person = (np.random.default_rng(s) for s in seeds)
        self.world = world_for(scenario)
        start = scenario.start_poses[start_index % len(scenario.start_poses)]
        self.robot = DiffDriveRobot(start, self.world, robot, rng_robot)
        self.renderer = renderer_for(self.world, camera)
        chosen = None if borders is None else list(borders)
        self.person = SimulatedPerson(scenario, profile, rng_person, chosen)
        self.clock_s = 0.0
        self.led_state: TeachingState | None = None
        self.states: list[tuple[float, TeachingState, LedColor]] = []
        self.beeps: list[tuple[float, Beep]] = []
        self._buttons: list[Event] = []
        self._true: list[tuple[float, float, float]] = []
        self._estimated: list[tuple[float, float, float]] = []
        self.spot_history: list[tuple[float, float | None, float | None]] = []
        self.collisions = 0
        self._spot: tuple[float, float] | None = None
        self._record()
        self._person_step()

    # -- bookkeeping ---------------------------------------------------------------------
    def _record(self) -> None:
        t, p, e = self.clock_s, self.robot.true_pose, self.robot.estimated_pose
        self._true.append((t, p.x, p.y))
        self._estimated.append((t, e.x, e.y))

    def _person_step(self) -> None:
        action = self.person.update(self.clock_s, self.robot.true_pose, self.led_state)
        self._spot = action.spot_xy
        self._buttons.extend(action.buttons)
        sx, sy = action.spot_xy if action.spot_xy is not None else (None, None)
        self.spot_history.append((self.clock_s, sx, sy))

    @property
    def true_path(self) -> npt.NDArray[np.float64]:
        """(N, 3) rows (t s, x m, y m) of the robot's true positions, one per step."""
        return np.array(self._true, dtype=np.float64).reshape(-1, 3)

    @property
    def estimated_path(self) -> npt.NDArray[np.float64]:
        """(N, 3) rows (t s, x m, y m) of the robot's estimated positions (what it records)."""
        return np.array(self._estimated, dtype=np.float64).reshape(-1, 3)

    @property
    def mount(self) -> CameraMount:
        """Where the camera sits on the robot (what a teach node needs to locate the spot)."""
        return self.renderer.mount

    @property
    def camera_info(self) -> CameraInfo:
        """The camera's intrinsics (the frames' ``camera_info``)."""
        return self.renderer.info

    @property
    def spot(self) -> tuple[float, float] | None:
        """Where the laser spot is now (map metres), or None."""
        return self._spot

    @property
    def timed_out(self) -> bool:
        return self.clock_s >= self.max_duration_s

    @property
    def done(self) -> bool:
        """The person has taught every border and seen Start again, or time ran out."""
        return self.person.done or self.timed_out

    # -- Robot ---------------------------------------------------------------------------
    def sense(self) -> SensorFrame:
        """Render the camera's view now (with ``region_rendering``: begin it, its pixels
        rendered as they are asked for); ``pose`` is the robot's estimated pose."""
        if self.region_rendering:
            region = self.renderer.begin(self.robot.true_pose, self._spot, self._rng_camera)
            bgr, depth = region.bgr, region.depth
        else:
            region = None
            bgr, depth = self.renderer.render(self.robot.true_pose, self._spot, self._rng_camera)
        return SensorFrame(
            stamp_s=self.clock_s,
            bgr=bgr,
            depth=depth,
            camera_info=self.renderer.info,
            mount=self.renderer.mount,
            pose=self.robot.estimated_pose,
            fill=region,
        )

    def drive(self, command: VelocityCommand) -> None:
        """Apply ``command`` for one frame period, advance the clock, let the person act."""
        self.robot.step(command, self.frame_period_s)
        self.collisions += int(self.robot.collided)
        self.clock_s = round(self.clock_s + self.frame_period_s, 9)
        self._record()
        self._person_step()

    def button_events(self) -> Sequence[Event]:
        """Button presses since the last call, oldest first."""
        out, self._buttons = self._buttons, []
        return out

    # -- Feedback ------------------------------------------------------------------------
    def show_state(self, state: TeachingState, led: LedColor) -> None:
        """The robot's LED: the person sees it from the next step on."""
        self.led_state = state
        self.states.append((self.clock_s, state, led))

    def beep(self, pattern: Beep) -> None:
        """The robot's buzzer (logged; the person goes by the LED)."""
        self.beeps.append((self.clock_s, pattern))

    @property
    def true_pose(self) -> Pose2D:
        return self.robot.true_pose

    @property
    def estimated_pose(self) -> Pose2D:
        return self.robot.estimated_pose
