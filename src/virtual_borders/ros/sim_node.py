"""``vborders ros sim``: the simulator as a ROS 2 graph, standing in for a robot's drivers.

The node ``vborders_sim`` steps a :class:`virtual_borders.sim.simulation.Simulation` in
(scaled) real time and publishes what a robot's drivers would: ``camera/color/image_raw``
(bgr8), ``camera/depth/image_raw`` (16UC1 mm or 32FC1 m, as rendered),
``camera/color/camera_info``, ``pose`` (PoseWithCovarianceStamped in ``map``: the *estimated*
pose, as AMCL would give it) and ``map`` (the scenario's prior, transient local). It drives
the simulated robot from ``cmd_vel`` (a command older than ``cmd_timeout_s`` of wall time
means stop, as a real base does). The simulated person sees the teach node's
``virtual_borders/state`` (its LED) and hears ``virtual_borders/beep``; it presses buttons
through the ``virtual_borders/next`` and ``virtual_borders/previous`` services, or makes blink
codes with the spot in the images.

Time: every message of a frame is stamped ``t0 + frame.stamp_s`` (``t0`` the ROS time when the
run began), so stamps advance with simulated time at any ``speed`` and the teach node's blink
decoder and follower see simulated seconds; no ``/clock`` or ``use_sim_time`` is needed. At
most three steps are taken per 5 ms tick, so an overloaded machine slows the simulation down
instead of sending bursts of stale frames. The simulation starts once the teach node has
announced its state (it has the map).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from typing import Any

from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

from virtual_borders.configtree import flatten_config
from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraMount
from virtual_borders.errors import ConfigError, VirtualBordersError
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import STATE_LED
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.teaching.protocols import SensorFrame

__all__ = ["SimNode", "SimNodeConfig", "make_simulation", "mount_arguments"]

NODE_NAME = "vborders_sim"
_MAX_STEPS_PER_TICK = 3
_REPORT_EVERY_S = 10.0  # simulated seconds between progress lines in the log


@dataclass(frozen=True)
class SimNodeConfig:
    """What ``vborders ros sim`` runs.

    Attributes:
        scenario: scenario name or YAML path (``vborders sim scenarios``).
        seed: the simulation's seed (person, noise, rendering).
        profile: the simulated person's profile (a ``PersonProfile`` constructor: expert,
            novice).
        start_index: which of the scenario's start poses the robot starts from.
        speed: simulated seconds per wall second (1.0: real time).
        cmd_timeout_s: the robot stops when no ``cmd_vel`` arrived for this long (wall s).
        max_duration_s: simulated time after which the person gives up (s).
        exit_when_done: leave when the person is done (else keep publishing, robot idle).
        teach_node: name of the teach node whose services and topics the person uses.
        map_frame: frame of the pose and the map.
    """

    scenario: str = "carpet"
    seed: int = 0
    profile: str = "expert"
    start_index: int = 0
    speed: float = 1.0
    cmd_timeout_s: float = 0.5
    max_duration_s: float = 600.0
    exit_when_done: bool = False
    teach_node: str = "virtual_borders"
    map_frame: str = "map"

    def __post_init__(self) -> None:
        if not (0 < self.speed <= 20):
            raise ConfigError(f"speed must lie in (0, 20], got {self.speed}")
        if not (self.cmd_timeout_s > 0 and self.max_duration_s > 0):
            raise ConfigError("cmd_timeout_s and max_duration_s must be positive")


def make_simulation(config: SimNodeConfig) -> tuple[Any, Any]:
    """The scenario and the Simulation that ``config`` names."""
    from virtual_borders.sim.person import PersonProfile
    from virtual_borders.sim.scenario import load_scenario
    from virtual_borders.sim.simulation import Simulation

    scenario = load_scenario(config.scenario)
    maker = getattr(PersonProfile, config.profile, None)
    if config.profile.startswith("_") or maker is None or not callable(maker):
        raise ConfigError(f"unknown person profile {config.profile!r} (try expert or novice)")
    simulation = Simulation(
        scenario,
        maker(),
        config.seed,
        start_index=config.start_index,
        max_duration_s=config.max_duration_s,
    )
    return scenario, simulation


def mount_arguments(mount: CameraMount) -> list[str]:
    """``-p mount.NAME:=VALUE`` arguments telling the teach node where the camera sits."""
    return [f"-p {s.name}:={s.value}" for s in flatten_config(mount, "mount.")]


class SimNode(Node):
    """Steps ``simulation`` (of ``scenario``) in scaled real time against the ROS graph."""

    def __init__(
        self, config: SimNodeConfig, scenario: Any, simulation: Any, **kwargs: Any
    ) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self.config = config
        self.scenario = scenario
        self.sim = simulation
        self._cmd = VelocityCommand()
        self._cmd_wall_s = -1e9
        self._t0_wall_s: float | None = None
        self._wall_start_s = time.monotonic()
        self._stamp0_s = 0.0
        self._sim_start_s = float(simulation.clock_s)
        self._pending: deque[Event] = deque()
        self._announced_done = False
        self._next_report_s = self._sim_start_s + _REPORT_EVERY_S
        self._make_topics()
        self.create_timer(0.005, self._tick)
        log = self.get_logger()
        log.info(f"scenario {config.scenario}: waiting for the teach node's state")
        mount = getattr(getattr(simulation, "renderer", None), "mount", None)
        if isinstance(mount, CameraMount):
            log.info(f"camera mount for the teach node: {' '.join(mount_arguments(mount))}")

    def _make_topics(self) -> None:
        self._color = self.create_publisher(Image, "camera/color/image_raw", SENSOR_QOS)
        self._depth = self.create_publisher(Image, "camera/depth/image_raw", SENSOR_QOS)
        self._info = self.create_publisher(CameraInfoMsg, "camera/color/camera_info", SENSOR_QOS)
        self._pose = self.create_publisher(PoseWithCovarianceStamped, "pose", SENSOR_QOS)
        self._map = self.create_publisher(OccupancyGridMsg, "map", LATCHED_QOS)
        now_s = float(self.get_clock().now().nanoseconds) * 1e-9
        self._map.publish(conv.grid_to_msg(self.scenario.prior, self.config.map_frame, now_s))
        self.create_subscription(Twist, "cmd_vel", self._on_cmd, COMMAND_QOS)
        teach = self.config.teach_node
        self.create_subscription(String, f"{teach}/state", self._on_state, LATCHED_QOS)
        self.create_subscription(String, f"{teach}/beep", self._on_beep, COMMAND_QOS)
        self._buttons: dict[Event, Any] = {
            Event.NEXT: self.create_client(Trigger, f"{teach}/next"),
            Event.PREVIOUS: self.create_client(Trigger, f"{teach}/previous"),
        }

    @property
    def finished(self) -> bool:
        """The person is done (or gave up) and ``exit_when_done`` is set."""
        return self.config.exit_when_done and self._announced_done

    # -- from the teach node -----------------------------------------------------------------
    def _on_cmd(self, msg: Twist) -> None:
        self._cmd = conv.twist_from_msg(msg)
        self._cmd_wall_s = time.monotonic()

    def _on_state(self, msg: String) -> None:
        try:
            state = conv.state_from_msg(msg.data)
        except VirtualBordersError as exc:
            self.get_logger().warning(str(exc))
            return
        self.sim.show_state(state, STATE_LED[state])
        if self._t0_wall_s is None:
            self._t0_wall_s = self._wall_start_s = time.monotonic()
            self._stamp0_s = float(self.get_clock().now().nanoseconds) * 1e-9
            self.get_logger().info("the teach node is up: the person starts")

    def _on_beep(self, msg: String) -> None:
        try:
            self.sim.beep(conv.beep_from_msg(msg.data))
        except VirtualBordersError as exc:
            self.get_logger().warning(str(exc))

    # -- stepping ----------------------------------------------------------------------------
    def _tick(self) -> None:
        if self._t0_wall_s is None:
            return
        target_s = self._sim_start_s + (time.monotonic() - self._t0_wall_s) * self.config.speed
        steps = 0
        while self.sim.clock_s < target_s and steps < _MAX_STEPS_PER_TICK:
            self._step()
            steps += 1
        if steps == _MAX_STEPS_PER_TICK:  # fell behind: slow down rather than burst
            self._t0_wall_s += (target_s - self.sim.clock_s) / self.config.speed
        self._press_buttons()

    def _step(self) -> None:
        frame = self.sim.sense()
        if frame is not None:
            self._publish_frame(frame)
        fresh = time.monotonic() - self._cmd_wall_s <= self.config.cmd_timeout_s
        self.sim.drive(self._cmd if fresh else VelocityCommand())
        self._pending.extend(self.sim.button_events())
        elapsed = self.sim.clock_s - self._sim_start_s
        if self.sim.clock_s >= self._next_report_s:
            self._next_report_s += _REPORT_EVERY_S
            wall = max(time.monotonic() - self._wall_start_s, 1e-9)
            self.get_logger().info(f"simulated {elapsed:.0f} s at {elapsed / wall:.2f} x wall time")
        if not self._announced_done and (self.sim.done or elapsed > self.config.max_duration_s):
            self._announced_done = True
            why = "done" if self.sim.done else "out of time"
            self.get_logger().info(f"the person is {why} after {elapsed:.1f} s")

    def _publish_frame(self, frame: SensorFrame) -> None:
        stamp = self._stamp0_s + (frame.stamp_s - self._sim_start_s)
        optical = frame.camera_info.frame_id
        self._color.publish(conv.color_to_image(frame.bgr, optical, stamp))
        if frame.depth is not None:
            self._depth.publish(conv.depth_to_image(frame.depth, optical, stamp))
        self._info.publish(conv.camera_info_to_msg(frame.camera_info, stamp))
        self._pose.publish(conv.pose_to_msg(frame.pose, self.config.map_frame, stamp))

    def _press_buttons(self) -> None:
        while self._pending:
            client = self._buttons[self._pending[0]]
            if not client.service_is_ready():
                return  # retried on the next tick
            client.call_async(Trigger.Request())
            self._pending.popleft()
