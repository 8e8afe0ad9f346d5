"""``vborders ros sim``: the simulator as a ROS 2 graph, standing in for a robot's drivers.

The node ``vborders_sim`` steps a :class:`virtual_borders.sim.simulation.Simulation` in real
time and publishes what a robot's drivers publish. In the **realistic** mode (the default) it
is a Nav2 robot (:mod:`virtual_borders.ros.sim_sensors`): ``odom`` (nav_msgs/Odometry,
``odom -> base_link``) at 50 Hz with drift, ``amcl_pose`` (PoseWithCovarianceStamped in
``map``, reliable and transient local as AMCL) once at the start and then only after 0.25 m or
0.2 rad of motion (and at most twice a second), each one making ``map -> odom`` jump, and the
camera (``camera/color/image_raw`` bgr8, ``camera/depth/image_raw``,
``camera/color/camera_info``) stamped when the image was taken and published
``camera_latency_s`` later (a RealSense's USB and driver latency is 30-60 ms). The camera rate
is ``camera_rate_hz``: 15 Hz by default, because this renderer takes about 60 ms per 640 x 480
RGB-D frame on the project's 2-core test machine (measured), so it cannot keep up with a real
camera's 30 Hz there; pass ``--camera-rate-hz 30`` where it can. The **ideal** mode
(``--ideal``) publishes the estimated pose on ``pose`` with every frame (run the teach node
with ``-p pose_source:=pose``) and allows ``--speed`` other than 1.

Both modes publish ``map`` (the scenario's prior, transient local) and drive the simulated
robot from ``cmd_vel_teach`` (the teach node's output; the sim stands in for twist_mux and the
base: a command older than ``cmd_timeout_s`` of wall time means stop, as a real base does).
The simulated operator calls the teach node's ``~/activate`` once it is up (``activate``). The
simulated person sees the teach node's ``virtual_borders/state`` (its LED) and hears
``virtual_borders/beep``; it presses buttons through the ``virtual_borders/next`` and
``virtual_borders/previous`` services, or makes blink codes with the spot in the images.

Time: a message about simulated time ``t`` is stamped ``t0 + (t - t_start) + lag``, where
``t0`` is the ROS time when the run began and ``lag`` the time the simulation has fallen
behind the wall clock so far: at most three steps are taken per 5 ms tick (ideal), so an overloaded
machine slows the simulation down (as a paused robot) instead of sending bursts of stale
frames, and stamps stay on the node clock. The realistic mode renders one frame ahead: the
frame of simulated time ``t`` is rendered during the period before ``t`` and published at
its stamp + latency, so rendering time does not age it (the robot applies the newest command
one frame period early, a base's command latency); when the machine is too slow for that,
the simulated world waits for the renderer (it is never behind the wall clock when a frame is
taken, and the frame is stamped when its rendering ends), so the frames arrive fresh and the
whole run slows down instead. The simulation starts once the
teach node has announced its state (it has the map).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from rclpy.client import Client
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

from virtual_borders.configtree import flatten_config
from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraMount
from virtual_borders.errors import ConfigError, VirtualBordersError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import STATE_LED, Beep, LedColor, TeachingState
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.ros.sim_config import SimNodeConfig
from virtual_borders.ros.sim_sensors import OdometrySample, RealisticSensors
from virtual_borders.ros.teach_node import CMD_TOPIC, ODOM_QOS
from virtual_borders.teaching.devices import DeviceKind
from virtual_borders.teaching.poses import StampedPose
from virtual_borders.teaching.protocols import SensorFrame

if TYPE_CHECKING:
    from rclpy.context import Context

    from virtual_borders.sim.scenario import Scenario
    from virtual_borders.sim.simulation import Simulation

__all__ = [
    "SimNode",
    "SimNodeConfig",
    "SimulatedRobot",
    "device_parameters",
    "make_simulation",
    "mount_arguments",
]

NODE_NAME = "vborders_sim"
_MAX_STEPS_PER_TICK = 3
_REPORT_EVERY_S = 10.0  # simulated seconds between progress lines in the log


class SimulatedRobot(Protocol):
    """What the sim node needs of a simulation (``Simulation``, or a scripted stand-in)."""

    @property
    def clock_s(self) -> float: ...
    @property
    def done(self) -> bool: ...
    @property
    def true_pose(self) -> Pose2D: ...
    @property
    def estimated_pose(self) -> Pose2D: ...
    def sense(self) -> SensorFrame | None: ...
    def drive(self, command: VelocityCommand) -> None: ...
    def button_events(self) -> Sequence[Event]: ...
    def show_state(self, state: TeachingState, led: LedColor) -> None: ...
    def beep(self, pattern: Beep) -> None: ...


def make_simulation(config: SimNodeConfig) -> tuple[Scenario, Simulation]:
    """The scenario and the Simulation that ``config`` names."""
    from virtual_borders.sim.person import PersonProfile
    from virtual_borders.sim.scenario import load_scenario
    from virtual_borders.sim.simulation import Simulation

    profiles = {"expert": PersonProfile.expert, "novice": PersonProfile.novice}
    if config.profile not in profiles:
        raise ConfigError(f"unknown person profile {config.profile!r} (try expert or novice)")
    scenario = load_scenario(config.scenario)
    kind: type[Simulation] = Simulation
    if config.device is DeviceKind.MARKER:
        from virtual_borders.sim.marker_sim import MarkerSimulation

        kind = MarkerSimulation
    simulation = kind(
        scenario,
        profiles[config.profile](),
        config.seed,
        start_index=config.start_index,
        frame_rate_hz=config.camera_rate_hz,
        max_duration_s=config.max_duration_s,
    )
    return scenario, simulation


def device_parameters(simulation: SimulatedRobot) -> list[str]:
    """``NAME:=VALUE`` parameters telling the teach node which device the simulated person
    uses (and, for marker cards, the cards' dictionary, ids and printed side)."""
    from virtual_borders.sim.marker_sim import MarkerSimulation

    if not isinstance(simulation, MarkerSimulation):
        return ["device:=pointer"]
    cards = flatten_config(simulation.handling.markers, "marker.markers.")
    return ["device:=marker", *(f"{s.name}:={s.value}" for s in cards)]


def mount_arguments(mount: CameraMount) -> list[str]:
    """``-p mount.NAME:=VALUE`` arguments telling the teach node where the camera sits."""
    return [f"-p {s.name}:={s.value}" for s in flatten_config(mount, "mount.")]


class SimNode(Node):
    """Steps ``simulation`` in (scaled) real time against the ROS graph; ``prior`` is the
    scenario's map, ``mount`` the simulated camera's (logged for the teach node)."""

    def __init__(
        self,
        config: SimNodeConfig,
        prior: OccupancyGrid,
        simulation: SimulatedRobot,
        *,
        mount: CameraMount | None = None,
        context: Context | None = None,
    ) -> None:
        super().__init__(NODE_NAME, context=context)
        self.config = config
        self.prior = prior
        self.sim = simulation
        self._cmd = VelocityCommand()
        self._cmd_wall_s = -1e9
        self._t0_wall_s: float | None = None
        self._wall_start_s = time.monotonic()
        self._stamp0_s = 0.0
        self._lag_s = 0.0
        self._sim_start_s = float(simulation.clock_s)
        self._pending: deque[Event] = deque()
        self._frames_out: deque[tuple[float, SensorFrame]] = deque()  # (publish at, frame)
        self._announced_done = False
        self._activated = False
        self._next_report_s = self._sim_start_s + _REPORT_EVERY_S
        self._sensors = RealisticSensors(
            self._sim_start_s, simulation.true_pose, simulation.estimated_pose
        )
        self.amcl_stamps: list[float] = []
        # odometry runs in its own thread, as a base driver does: it keeps coming while a
        # frame renders (the robot's last pose, stamped now, while the world waits)
        self._lock = threading.RLock()
        self._odom_stop = threading.Event()
        self._odom_thread: threading.Thread | None = None
        self._last_odom: tuple[float, OdometrySample] | None = None  # (stamp, sample)
        self._make_topics()
        self.create_timer(0.005, self._tick)
        log = self.get_logger()
        mode = "realistic (odom 50 Hz + amcl_pose)" if config.realistic else "ideal (pose)"
        log.info(f"scenario {config.scenario}, {mode}: waiting for the teach node's state")
        if mount is not None:
            log.info(f"camera mount for the teach node: {' '.join(mount_arguments(mount))}")
        device = " ".join(f"-p {p}" for p in device_parameters(simulation))
        log.info(f"device for the teach node: {device}")

    def _make_topics(self) -> None:
        self._color = self.create_publisher(Image, "camera/color/image_raw", SENSOR_QOS)
        self._depth = self.create_publisher(Image, "camera/depth/image_raw", SENSOR_QOS)
        self._info = self.create_publisher(CameraInfoMsg, "camera/color/camera_info", SENSOR_QOS)
        self._pose = self.create_publisher(PoseWithCovarianceStamped, "pose", SENSOR_QOS)
        self._odom = self.create_publisher(Odometry, "odom", ODOM_QOS)
        self._amcl = self.create_publisher(PoseWithCovarianceStamped, "amcl_pose", LATCHED_QOS)
        self._map = self.create_publisher(OccupancyGridMsg, "map", LATCHED_QOS)
        self._map.publish(conv.grid_to_msg(self.prior, self.config.map_frame, self._now_s()))
        self.create_subscription(Twist, CMD_TOPIC, self._on_cmd, COMMAND_QOS)
        teach = self.config.teach_node
        self.create_subscription(String, f"{teach}/state", self._on_state, LATCHED_QOS)
        self.create_subscription(String, f"{teach}/beep", self._on_beep, COMMAND_QOS)
        self._buttons: dict[Event, Client[Trigger.Request, Trigger.Response]] = {
            Event.NEXT: self.create_client(Trigger, f"{teach}/next"),
            Event.PREVIOUS: self.create_client(Trigger, f"{teach}/previous"),
        }
        self._activate: Client[Trigger.Request, Trigger.Response] = self.create_client(
            Trigger, f"{teach}/activate"
        )

    def _now_s(self) -> float:
        return float(self.get_clock().now().nanoseconds) * 1e-9

    def _stamp(self, sim_t_s: float) -> float:
        return self._stamp0_s + self._lag_s + (sim_t_s - self._sim_start_s)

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
            self._stamp0_s = self._now_s()
            self.get_logger().info("the teach node is up: the person starts")
            if self.config.realistic:
                self._odom_thread = threading.Thread(
                    target=self._odometry_loop, name="vborders_sim_odometry", daemon=True
                )
                self._odom_thread.start()

    def _on_beep(self, msg: String) -> None:
        try:
            self.sim.beep(conv.beep_from_msg(msg.data))
        except VirtualBordersError as exc:
            self.get_logger().warning(str(exc))

    # -- stepping ----------------------------------------------------------------------------
    def _tick(self) -> None:
        if self._t0_wall_s is None:
            return
        target_s = self._target_s()
        if self.config.realistic:
            target_s = self._tick_realistic(target_s)
        else:
            steps = 0
            while self.sim.clock_s < target_s and steps < _MAX_STEPS_PER_TICK:
                self._step()
                steps += 1
            if steps == _MAX_STEPS_PER_TICK:  # fell behind: slow down rather than burst
                self._fall_back(target_s - self.sim.clock_s)
        self._publish_due_frames()
        self._press_buttons()

    def _target_s(self) -> float:
        """The simulated time that the wall clock has reached."""
        t0 = time.monotonic() if self._t0_wall_s is None else self._t0_wall_s
        return self._sim_start_s + (time.monotonic() - t0) * self.config.speed

    def _tick_realistic(self, target_s: float) -> float:
        """One frame ahead: the frame of simulated time ``t`` is rendered up to one period
        before ``t`` and published at its stamp + latency; odometry up to now."""
        period = 1.0 / self.config.camera_rate_hz
        if self.sim.clock_s < target_s:  # behind: pause the world (never take a late frame)
            target_s -= self._fall_back(target_s - self.sim.clock_s)
        if self.sim.clock_s < target_s + period:
            self._step()
            target_s = self._target_s()
        return target_s

    def _fall_back(self, behind_s: float) -> float:
        """The simulation is ``behind_s`` behind the wall clock: shift the clock mapping (the
        simulated world pauses); returns the shift."""
        behind_s = max(0.0, behind_s)
        with self._lock:
            if self._t0_wall_s is not None:
                self._t0_wall_s += behind_s / self.config.speed
            self._lag_s += behind_s
        return behind_s

    def _step(self) -> None:
        frame = self.sim.sense()
        if frame is not None:
            if self.config.realistic:  # rendering overran the frame's time: the world waited
                self._fall_back(self._target_s() - frame.stamp_s)
            due = self._stamp(frame.stamp_s) + self.config.camera_latency_s
            self._frames_out.append((due if self.config.realistic else 0.0, frame))
        fresh = time.monotonic() - self._cmd_wall_s <= self.config.cmd_timeout_s
        self.sim.drive(self._cmd if fresh else VelocityCommand())
        with self._lock:
            self._sensors.record(self.sim.clock_s, self.sim.true_pose, self.sim.estimated_pose)
        self._pending.extend(self.sim.button_events())
        self._report()

    def _report(self) -> None:
        elapsed = self.sim.clock_s - self._sim_start_s
        if self.sim.clock_s >= self._next_report_s:
            self._next_report_s += _REPORT_EVERY_S
            wall = max(time.monotonic() - self._wall_start_s, 1e-9)
            self.get_logger().info(f"simulated {elapsed:.0f} s at {elapsed / wall:.2f} x wall time")
        if not self._announced_done and (self.sim.done or elapsed > self.config.max_duration_s):
            self._announced_done = True
            why = "done" if self.sim.done else "out of time"
            self.get_logger().info(f"the person is {why} after {elapsed:.1f} s")

    def _odometry_loop(self) -> None:
        period = 1.0 / self._sensors.config.odom_rate_hz
        while not self._odom_stop.wait(period / 2):
            for stamp, sample, amcl in self._odometry_due(period):
                self._odom.publish(conv.odometry_to_msg(sample.pose, sample.velocity, stamp))
                if amcl is not None:
                    self._amcl.publish(conv.pose_to_msg(amcl.pose, self.config.map_frame, stamp))
                    self.amcl_stamps.append(stamp)

    def _odometry_due(
        self, period_s: float
    ) -> list[tuple[float, OdometrySample, StampedPose | None]]:
        """The odometry (and AMCL) messages due now; while the world waits for the renderer,
        the last pose again, standing, stamped now."""
        with self._lock:
            samples = self._sensors.odometry_until(self._target_s())
            out = [(self._stamp(s.stamp_s), s, self._sensors.amcl_after(s)) for s in samples]
            now = self._now_s()
            if not out and self._last_odom is not None and now - self._last_odom[0] >= period_s:
                last = self._last_odom[1]
                out = [(now, OdometrySample(last.stamp_s, last.pose, VelocityCommand()), None)]
            if out:
                self._last_odom = (out[-1][0], out[-1][1])
        return out

    def destroy_node(self) -> None:
        self._odom_stop.set()
        if self._odom_thread is not None:
            self._odom_thread.join(timeout=1.0)
        super().destroy_node()

    def _publish_due_frames(self) -> None:
        now = self._now_s()
        while self._frames_out and self._frames_out[0][0] <= now:
            _, frame = self._frames_out.popleft()
            self._publish_frame(frame)

    def _publish_frame(self, frame: SensorFrame) -> None:
        stamp = self._stamp(frame.stamp_s)
        optical = frame.camera_info.frame_id
        self._color.publish(conv.color_to_image(frame.bgr, optical, stamp))
        if frame.depth is not None:
            self._depth.publish(conv.depth_to_image(frame.depth, optical, stamp))
        self._info.publish(conv.camera_info_to_msg(frame.camera_info, stamp))
        if not self.config.realistic:
            self._pose.publish(conv.pose_to_msg(frame.pose, self.config.map_frame, stamp))

    def _press_buttons(self) -> None:
        wanted = self.config.activate and not self._activated and self._t0_wall_s is not None
        if wanted and self._activate.service_is_ready():
            self._activate.call_async(Trigger.Request())
            self._activated = True
        while self._pending:
            client = self._buttons[self._pending[0]]
            if not client.service_is_ready():
                return  # retried on the next tick
            client.call_async(Trigger.Request())
            self._pending.popleft()
