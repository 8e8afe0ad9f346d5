"""``vborders ros teach``: the rclpy node ``virtual_borders``, a thin adapter over the core's
:class:`~virtual_borders.teaching.session.TeachingSession`.

Topics (relative names, so they remap as usual):

=============================== ============================ ===================================
topic                           type                         QoS / meaning
=============================== ============================ ===================================
``camera/color/image_raw``      sensor_msgs/Image            sensor data; bgr8 or rgb8
``camera/depth/image_raw``      sensor_msgs/Image            sensor data; 16UC1 mm or 32FC1 m,
                                                             registered to colour
``camera/color/camera_info``    sensor_msgs/CameraInfo       sensor data
``odom``                        nav_msgs/Odometry            best effort, depth 20; odom ->
                                                             base_link (``pose_source`` odom_amcl)
``amcl_pose``                   PoseWithCovarianceStamped    reliable, transient local (as AMCL);
                                                             map -> base_link, the correction
``pose``                        PoseWithCovarianceStamped    best effort; ``map`` pose at camera
                                                             rate (``pose_source: pose``)
``map``                         nav_msgs/OccupancyGrid       transient local; the prior
``cmd_vel_teach``               Twist (TwistStamped by       reliable; only while active (see
                                ``cmd_vel_stamped``)         below); twist_mux input
``~/active``                    std_msgs/Bool                transient local
``~/state``                     std_msgs/String              transient local; start, record,
                                                             keep_off
``~/led`` / ``~/beep``          ColorRGBA / String           the LED colour / beep pattern
``~/spot``                      geometry_msgs/PointStamped   the spot in the ``map`` frame
``virtual_borders/map``         nav_msgs/OccupancyGrid       transient local; the posterior
``keepout_filter_mask``         nav_msgs/OccupancyGrid       transient local; 100 keep-off, 0
                                                             else (Nav2 keepout, base 0, mult 1)
``~/borders``                   MarkerArray                  RViz
=============================== ============================ ===================================

Services ``~/next``, ``~/previous``, ``~/undo`` (std_srvs/Trigger) are the robot's buttons;
``~/activate`` and ``~/deactivate`` (Trigger) switch the velocity output on and off.

Web page: ``-p web_port:=8080`` serves the page of ``vborders serve`` from the node itself,
its live view fed by this session (:mod:`virtual_borders.ros.web_link`).

Poses: :mod:`virtual_borders.teaching.poses`: odometry interpolated at the colour image's
stamp, corrected by the newest ``amcl_pose`` (map -> odom as TF composes it), or the ``pose``
topic alone.

Sharing the base: the node starts **inactive** and publishes nothing on ``cmd_vel_teach``
until ``~/activate`` (or, with ``activate_on_next``, a first ``next`` from a button or the
pointer); ``~/deactivate`` publishes one zero and then nothing. The teaching state machine
runs in both cases (only the velocity output is switched). Feed ``cmd_vel_teach`` to
twist_mux with a higher priority than Nav2 (``docs/nav2/twist_mux.yaml``), or remap it to
``cmd_vel``.

Safety (time is the messages' stamps against the node clock, see ``max_age_s`` and
``clock_tolerance_s``): while active, one zero velocity when the newest frame or the newest
odometry is older than ``max_age_s`` (the watchdog runs every ``watchdog_period_s``), when the
follower loses the spot (the core returns STOP), on deactivation, on shutdown (the runner
calls :meth:`TeachNode.stop_robot` in a ``finally``) and when any callback raises: the
exception is logged with its traceback, a zero is published and the node deactivates itself.

Parameters: the node's own (:class:`TeachNodeConfig`), every leaf of the core's
``TeachingConfig`` by its dotted name (``follower.max_linear_mps``, ``detector.min_value``, ...)
and the camera mount as ``mount.*`` (see :mod:`virtual_borders.ros.params`). The pointer colour
is ``detector.hue_ranges``, an INTEGER_ARRAY of inclusive (low, high) OpenCV hue pairs
(0..179) given one after another: ``[0, 8, 168, 179]`` (red, the default) or ``[45, 85]``.
``device`` is ``pointer`` (default) or ``marker`` (ArUco cards, their settings ``marker.*``:
:mod:`virtual_borders.ros.device`).
"""

from __future__ import annotations

import functools
import traceback
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ParamSpec, TypeVar

from geometry_msgs.msg import PointStamped, PoseWithCovarianceStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, ColorRGBA, String
from std_srvs.srv import Trigger

from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import ConfigError, VirtualBordersError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import Beep, LedColor, TeachingState
from virtual_borders.interaction.statemachine import Action
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.device import read_device
from virtual_borders.ros.layer_out import LayerPublisher
from virtual_borders.ros.params import declare_config, read_config
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.ros.store_link import StoreLink
from virtual_borders.teaching.poses import (
    PoseEstimator,
    PoseEstimatorConfig,
    PoseSource,
    StampProblem,
    stamp_age_s,
    stamp_problem,
)
from virtual_borders.teaching.protocols import SensorFrame

if TYPE_CHECKING:
    from rclpy.context import Context
    from rclpy.parameter import AllowableParameterValue, Parameter

    from virtual_borders.borders import BorderLayer
    from virtual_borders.ros.web_link import NodeWebPage
    from virtual_borders.teaching.session import TeachingSession

__all__ = ["CMD_TOPIC", "TeachNode", "TeachNodeConfig"]

NODE_NAME = "virtual_borders"
#: the velocity output (relative): a twist_mux input above Nav2's, or remapped to cmd_vel
CMD_TOPIC = "cmd_vel_teach"
ODOM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=20,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
_REPORT_PERIOD_S = 10.0  # how often dropped frames are summed up in the log
P = ParamSpec("P")
R = TypeVar("R")
C = TypeVar("C")


@dataclass(frozen=True)
class TeachNodeConfig:
    """The node's own parameters (the core's are the TeachingConfig leaves, the camera mount
    is ``mount.*``).

    Attributes:
        map_frame: the fixed frame of poses, maps, spots and markers.
        base_frame: frame_id of a TwistStamped command.
        borders_file: the border store: a store file ``X.vbstore`` or a GeoJSON file ``F``
            (its store ``F.vbstore`` beside it, F kept in step; see
            :mod:`virtual_borders.store`); "" keeps borders in memory only. Opened for the
            first map that arrives; a store made for another map, or a file that does not
            load, is refused without being touched, and then nothing is ever written.
        store_poll_s: how often the store's revision is read to follow outside changes (s).
        cmd_vel_stamped: publish geometry_msgs/TwistStamped instead of Twist.
        pose_source: ``odom_amcl`` (odom + amcl_pose, the default) or ``pose`` (one topic).
        max_age_s: a frame or odometry older than this by its stamp is stale (s).
        clock_tolerance_s: stamps up to this far ahead of the node clock count as now; further
            ahead they are dropped as a clock offset (s).
        odom_buffer_s: odometry history kept for interpolation at a frame's stamp (s).
        pose_hold_s: a frame up to this much newer than the newest odometry uses that
            odometry at once (s); by default (0) such a frame waits for the next odometry and
            is interpolated, as tf2's message filter waits for a transform.
        sync_tolerance_s: colour and depth images pair when their stamps differ by <= this (s).
        use_depth: pair colour with depth images (False: colour only, no spot location).
        watchdog_period_s: how often staleness is checked (s).
        activate_on_next: a ``next`` (button or pointer) activates an inactive node.
        fault_at_frame: for tests: raise once in the callback of the first processed frame
            whose count reaches this (0: never); the one parameter that may be set at run
            time (the others are read at start-up, and setting them is refused).
        web_port: serve the web page with the live teaching view on this TCP port (0: no
            page); see :mod:`virtual_borders.ros.web_link`.
        web_host: the page's address; anything but the loopback needs ``VBORDERS_TOKEN``.
    """

    map_frame: str = "map"
    base_frame: str = "base_link"
    borders_file: str = ""
    store_poll_s: float = 0.25
    cmd_vel_stamped: bool = False
    pose_source: PoseSource = PoseSource.ODOM_AMCL
    max_age_s: float = 0.3
    clock_tolerance_s: float = 0.05
    odom_buffer_s: float = 2.0
    pose_hold_s: float = 0.0
    sync_tolerance_s: float = 0.02
    use_depth: bool = True
    watchdog_period_s: float = 0.02
    activate_on_next: bool = False
    fault_at_frame: int = 0
    web_port: int = 0
    web_host: str = "127.0.0.1"

    def __post_init__(self) -> None:
        if not (self.max_age_s > 0 and self.watchdog_period_s > 0):
            raise ConfigError("max_age_s and watchdog_period_s must be positive")
        if not self.sync_tolerance_s >= 0:
            raise ConfigError("sync_tolerance_s must not be negative")

    def estimator_config(self) -> PoseEstimatorConfig:
        return PoseEstimatorConfig(
            self.odom_buffer_s, self.pose_hold_s, self.max_age_s, self.clock_tolerance_s
        )


class _TopicFeedback:
    """The session's Feedback: LED and state on ``~/led``/``~/state``, beeps on ``~/beep``."""

    def __init__(self, node: Node) -> None:
        self._state = node.create_publisher(String, "~/state", LATCHED_QOS)
        self._led = node.create_publisher(ColorRGBA, "~/led", LATCHED_QOS)
        self._beep = node.create_publisher(String, "~/beep", COMMAND_QOS)
        self._log = node.get_logger()

    def show_state(self, state: TeachingState, led: LedColor) -> None:
        self._state.publish(String(data=state.value))
        self._led.publish(conv.led_to_msg(led))
        self._log.info(f"state {state.value} (LED {led.name})")

    def beep(self, pattern: Beep) -> None:
        self._beep.publish(String(data=conv.beep_to_msg(pattern)))


class TeachNode(Node):
    """The ``virtual_borders`` node; call ``stop_robot()`` before destroying it."""

    #: the node's own web page (``web_port``); a class default, as ``destroy_node`` also runs
    #: for a node whose ``__init__`` failed on a bad parameter
    web: NodeWebPage | None = None

    def __init__(
        self,
        node_name: str = NODE_NAME,
        *,
        context: Context | None = None,
        parameter_overrides: Sequence[Parameter[AllowableParameterValue]] = (),
    ) -> None:
        super().__init__(node_name, context=context, parameter_overrides=list(parameter_overrides))
        from virtual_borders.teaching.session import TeachingConfig

        self.settings = read_config(self, _declared(self, TeachNodeConfig()))
        self.teaching = read_config(self, _declared(self, TeachingConfig()))
        self.mount = read_config(self, _declared(self, CameraMount(), "mount."), "mount.")
        self.device = read_device(self)  # device:=pointer|marker and the marker.* cards
        self.session: TeachingSession | None = None
        self.store: StoreLink | None = None
        self._syncing = False  # the session is being set from the store: publish only
        self._store_problem: str | None = None
        self.active = False
        self.poses = PoseEstimator(self.settings.pose_source, self.settings.estimator_config())
        self._feedback = _TopicFeedback(self)
        self._warned: set[str] = set()
        self._color: Image | None = None
        self._depth: Image | None = None
        self._info: CameraInfo | None = None
        self._last_stamp_s = -1.0
        self._commanding = False  # a command was published since the last stop
        self._frames = 0
        self._dropped: Counter[str] = Counter()
        self._reported = 0
        self._fault_at = self.settings.fault_at_frame
        self.web = self._bind_web()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        from virtual_borders.detection import LaserSpotDetector

        # compiled now (once per installation ~11 s, then from the disk cache), not on a frame
        LaserSpotDetector(self.teaching.detector).warm_up()
        self._make_publishers()
        self._make_subscriptions()
        self._make_services()
        self.create_timer(self.settings.watchdog_period_s, self._guarded(self._watchdog))
        self.create_timer(_REPORT_PERIOD_S, self._guarded(self._report))
        self._publish_active()
        self.get_logger().info(
            f"inactive until ~/activate; poses from {self.settings.pose_source.value}; "
            "waiting for a map on 'map'"
        )
        self.get_logger().info(self.device.describe())

    @property
    def last_frame_stamp_s(self) -> float:
        """Stamp of the newest frame processed (-1 before the first)."""
        return self._last_stamp_s

    def _on_set_parameters(self, params: list[Parameter[AllowableParameterValue]]) -> object:
        from rcl_interfaces.msg import SetParametersResult

        if any(p.name != "fault_at_frame" for p in params):
            return SetParametersResult(successful=False, reason="read at start-up only")
        for p in params:
            self._fault_at = p.value if isinstance(p.value, int) else 0
        return SetParametersResult(successful=True)

    # -- set-up ------------------------------------------------------------------------------
    def _make_publishers(self) -> None:
        cmd_type = TwistStamped if self.settings.cmd_vel_stamped else Twist
        self._cmd_pub = self.create_publisher(cmd_type, CMD_TOPIC, COMMAND_QOS)
        self._active_pub = self.create_publisher(Bool, "~/active", LATCHED_QOS)
        self._spot_pub = self.create_publisher(PointStamped, "~/spot", COMMAND_QOS)
        self.layer_out = LayerPublisher(self, self.settings.map_frame)

    def _make_subscriptions(self) -> None:
        sub, guard = self.create_subscription, self._guarded
        sub(Image, "camera/color/image_raw", guard(self._on_color), SENSOR_QOS)
        sub(Image, "camera/depth/image_raw", guard(self._on_depth), SENSOR_QOS)
        sub(CameraInfoMsg, "camera/color/camera_info", guard(self._on_info), SENSOR_QOS)
        if self.settings.pose_source is PoseSource.ODOM_AMCL:
            sub(Odometry, "odom", guard(self._on_odom), ODOM_QOS)
            sub(PoseWithCovarianceStamped, "amcl_pose", guard(self._on_map_pose), LATCHED_QOS)
        else:
            sub(PoseWithCovarianceStamped, "pose", guard(self._on_pose_topic), ODOM_QOS)
        sub(OccupancyGridMsg, "map", guard(self._on_map), LATCHED_QOS)

    def _make_services(self) -> None:
        handlers: dict[str, Callable[[Trigger.Response], Trigger.Response]] = {
            "next": lambda r: self._event(Event.NEXT, r),
            "previous": lambda r: self._event(Event.PREVIOUS, r),
            "undo": self._undo,
            "activate": self._activate_srv,
            "deactivate": self._deactivate_srv,
        }
        for name, handler in handlers.items():
            self.create_service(Trigger, f"~/{name}", self._guarded_service(handler))

    # -- safety ------------------------------------------------------------------------------
    def _guarded(self, callback: Callable[P, None]) -> Callable[P, None]:
        """``callback`` that, when it raises, logs, stops the robot and deactivates."""

        @functools.wraps(callback)
        def run(*args: P.args, **kwargs: P.kwargs) -> None:
            try:
                callback(*args, **kwargs)
            except Exception as exc:  # any bug: the robot must not keep driving
                self._fail(exc)

        return run

    def _guarded_service(
        self, handler: Callable[[Trigger.Response], Trigger.Response]
    ) -> Callable[[Trigger.Request, Trigger.Response], Trigger.Response]:
        def run(_request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
            try:
                return handler(response)
            except Exception as exc:
                self._fail(exc)
                response.success, response.message = False, f"internal error: {exc}"
                return response

        return run

    def _fail(self, exc: BaseException) -> None:
        self.get_logger().error(
            "a callback raised; stopping the robot and deactivating:\n"
            + "".join(traceback.format_exception(exc))
        )
        self.deactivate()

    def _now_s(self) -> float:
        return float(self.get_clock().now().nanoseconds) * 1e-9

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def publish_command(self, cmd: VelocityCommand) -> None:
        """Publish ``cmd`` on the velocity topic if the node is active (else nothing)."""
        if not self.active:
            return
        if self.settings.cmd_vel_stamped:
            self._cmd_pub.publish(
                conv.twist_stamped_to_msg(cmd, self.settings.base_frame, self._now_s())
            )
        else:
            self._cmd_pub.publish(conv.twist_to_msg(cmd))
        self._commanding = True

    def stop_robot(self) -> None:
        """One zero velocity (if active) and the follower reset (shutdown, watchdog)."""
        if self.session is not None:
            self.session.halt()
        self.publish_command(VelocityCommand())
        self._commanding = False

    def activate(self) -> None:
        if not self.active:
            self.active = True
            self._publish_active()
            self.get_logger().info("active: driving from the pointer")

    def deactivate(self) -> None:
        """One zero velocity, then nothing on the velocity topic."""
        if self.active:
            self.stop_robot()
            self.active = False
            self._publish_active()
            self.get_logger().info("inactive: nothing on the velocity topic")

    def _publish_active(self) -> None:
        self._active_pub.publish(Bool(data=self.active))

    def _report(self) -> None:
        if self._dropped:
            reasons = ", ".join(f"{n} {why}" for why, n in self._dropped.most_common())
            self.get_logger().info(
                f"last {_REPORT_PERIOD_S:.0f} s: {self._frames - self._reported} frames "
                f"processed, dropped: {reasons}"
            )
        self._dropped.clear()
        self._reported = self._frames

    def _watchdog(self) -> None:
        if not (self.active and self._commanding):
            return
        now, tol = self._now_s(), self.settings.clock_tolerance_s
        newest_odom = self.poses.newest_stamp_s
        frame_age = stamp_age_s(now, self._last_stamp_s, tol)
        odom_age = None if newest_odom is None else stamp_age_s(now, newest_odom, tol)
        limit = self.settings.max_age_s
        if frame_age is not None and frame_age > limit:
            self.get_logger().warning(f"no frame for {frame_age:.2f} s: stopping the robot")
            self.stop_robot()
        elif odom_age is None or odom_age > limit:
            self.get_logger().warning("odometry stopped: stopping the robot")
            self.stop_robot()

    # -- map and borders ---------------------------------------------------------------------
    def _on_map(self, msg: OccupancyGridMsg) -> None:
        try:
            prior = conv.grid_from_msg(msg)
        except VirtualBordersError as exc:
            self._warn_once("map", f"dropping a bad map: {exc}")
            return
        if msg.header.frame_id and msg.header.frame_id != self.settings.map_frame:
            self._warn_once("map-frame", f"map is in {msg.header.frame_id!r}, not map_frame")
        if self.session is None:
            self._start_session(prior)
        else:
            if self.store is not None and not prior.same_geometry(self.store.store.prior):
                self.get_logger().error(
                    "the new map does not fit the border store: nothing more is written there"
                )
                self.store = None
            self.session.set_prior(prior)
        self.get_logger().info(f"prior map {prior.width}x{prior.height} at {prior.resolution} m")

    def _start_session(self, prior: OccupancyGrid) -> None:
        from virtual_borders.teaching.session import TeachingSession

        self.store = self._open_store(prior)
        borders = self.store.synced.borders if self.store is not None else ()
        feedback = self._feedback if self.web is None else self.web.feedback(self._feedback)
        device = self.device.make()
        session = TeachingSession(prior, feedback, self.teaching, borders, device=device)
        self.session = session
        session.add_listener(self._guarded(self._on_layer))
        session.add_warning_listener(self.get_logger().warning)
        self.layer_out.publish(session.layer)
        self._start_web(session, prior)
        if self.store is not None:
            self.create_timer(self.settings.store_poll_s, self._guarded(self._poll_store))

    def _open_store(self, prior: OccupancyGrid) -> StoreLink | None:
        path = self.settings.borders_file or (self.web.borders_file if self.web else "")
        if not path:
            return None
        from virtual_borders.store import open_geojson

        try:
            link = StoreLink(open_geojson(path, prior, config=self.teaching.borders))
        except VirtualBordersError as exc:
            self.get_logger().error(
                f"cannot use the borders in {path}: {exc}. Nothing will be written there; "
                "the borders taught now are kept in memory only"
            )
            return None
        self.get_logger().info(
            f"border store {link.store.path}: revision {link.revision}, "
            f"{len(link.synced.borders)} border(s)"
        )
        return link

    def _on_layer(self, layer: BorderLayer) -> None:
        """The session's borders changed: store the change (unless it came from the store),
        then publish what the store holds."""
        if self.store is not None and not self._syncing:
            from virtual_borders.store import StoreError

            try:
                self.store.push(layer.borders)
            except StoreError as exc:
                self._store_problem = str(exc)
                self.get_logger().error(f"the store refused the robot's change: {exc}")
                self.store.poll()
                self._follow_store()
                return
        self.layer_out.publish(layer)

    def _follow_store(self) -> None:
        """Give the session the borders of the store's synced snapshot."""
        if self.session is None or self.store is None:
            return
        self._syncing = True
        try:
            self.session.set_borders(self.store.synced.borders)
        finally:
            self._syncing = False

    def _poll_store(self) -> None:
        if self.store is not None and self.store.poll() is not None:
            self.get_logger().info(
                f"the store changed (revision {self.store.revision}): republishing"
            )
            self._follow_store()

    # -- poses -------------------------------------------------------------------------------
    def _on_odom(self, msg: Odometry) -> None:
        try:
            pose = conv.odometry_from_msg(msg)
        except VirtualBordersError as exc:
            self._warn_once("odom", f"dropping bad odometry: {exc}")
            return
        if self.poses.add_odometry(conv.stamp_to_s(msg.header.stamp), pose):
            self._try_process()  # a frame may have waited for this odometry

    def _on_map_pose(self, msg: PoseWithCovarianceStamped) -> None:
        pose = self._map_pose(msg)
        if pose is not None and not self.poses.add_map_pose(
            conv.stamp_to_s(msg.header.stamp), pose
        ):
            self._warn_once("amcl", "an amcl_pose older than the odometry buffer was dropped")

    def _on_pose_topic(self, msg: PoseWithCovarianceStamped) -> None:
        pose = self._map_pose(msg)
        if pose is not None and self.poses.add_odometry(conv.stamp_to_s(msg.header.stamp), pose):
            self._try_process()

    def _map_pose(self, msg: PoseWithCovarianceStamped) -> Pose2D | None:
        if msg.header.frame_id and msg.header.frame_id != self.settings.map_frame:
            self._warn_once("pose-frame", f"dropping poses in {msg.header.frame_id!r}")
            return None
        try:
            return conv.pose_from_msg(msg)
        except VirtualBordersError as exc:
            self._warn_once("pose", f"dropping a bad pose: {exc}")
            return None

    # -- frames ------------------------------------------------------------------------------
    def _on_info(self, msg: CameraInfoMsg) -> None:
        try:
            self._info = conv.camera_info_from_msg(msg)
        except VirtualBordersError as exc:
            self._warn_once("info", f"dropping bad camera info: {exc}")

    def _on_color(self, msg: Image) -> None:
        self._color = msg
        self._try_process()

    def _on_depth(self, msg: Image) -> None:
        self._depth = msg
        self._try_process()

    def _paired(self) -> tuple[Image, Image | None] | None:
        color, depth = self._color, self._depth
        if color is None or self.session is None or self._info is None:
            return None
        stamp = conv.stamp_to_s(color.header.stamp)
        if stamp <= self._last_stamp_s:
            return None
        if not self.settings.use_depth:
            return color, None
        if depth is None:
            return None
        skew = abs(conv.stamp_to_s(depth.header.stamp) - stamp)
        if skew > self.settings.sync_tolerance_s:
            return None  # the matching one may still come
        return color, depth

    def _usable_pose(self, stamp_s: float) -> tuple[Pose2D | None, bool]:
        """The pose at a frame's stamp, and whether the frame is done with (False: keep it,
        the odometry covering its stamp has not arrived yet, as tf2's message filter)."""
        now = self._now_s()
        problem = stamp_problem(now, stamp_s, self.settings.estimator_config())
        if problem is not None:
            self._dropped[problem.value] += 1
            text = (
                f"dropping frames older than {self.settings.max_age_s} s (this one "
                f"{now - stamp_s:.3f} s)"
                if problem is StampProblem.STALE
                else "dropping frames stamped in the future: check the clocks"
            )
            self._warn_once(problem.value, text)
            return None, True
        pose = self.poses.pose_at(stamp_s)
        if pose is not None:
            return pose, True
        newest = self.poses.newest_stamp_s
        if newest is not None and stamp_s > newest and self.poses.correction is not None:
            return None, False  # retried when the next odometry arrives
        waiting = "amcl_pose" if self.poses.correction is None else "odometry at its stamp"
        self._dropped[waiting] += 1
        self._warn_once(f"pose-{waiting}", f"frames dropped: no {waiting}")
        return None, True

    def _try_process(self) -> None:
        paired = self._paired()
        if paired is None or self._info is None or self.session is None:
            return
        color, depth_msg = paired
        stamp = conv.stamp_to_s(color.header.stamp)
        pose, done = self._usable_pose(stamp)
        if done:
            self._last_stamp_s = stamp
        if pose is None:
            return
        frame = self._frame(color, depth_msg, self._info, pose)
        if frame is None:
            return
        self._frames += 1
        if 0 < self._fault_at <= self._frames:
            self._fault_at = 0
            raise RuntimeError(f"fault injected at frame {self._frames} (fault_at_frame)")
        before = len(self.session.transitions)
        if self.web is not None:
            self.web.frame_seen(frame)
        cmd = self.session.process_frame(frame)
        if any(t.event is Event.NEXT for _, t in self.session.transitions[before:]):
            self._next_seen()
        self.publish_command(cmd)
        spot = self.session.last_spot
        if spot is not None and spot.stamp_s == frame.stamp_s:
            self._spot_pub.publish(
                conv.point_stamped(spot.map_xyz, self.settings.map_frame, frame.stamp_s)
            )
        if self.web is not None:
            self.web.frame_processed()

    def _frame(
        self, color: Image, depth_msg: Image | None, info: CameraInfo, pose: Pose2D
    ) -> SensorFrame | None:
        try:
            bgr = conv.image_to_bgr(color)
            depth = conv.image_to_depth(depth_msg) if depth_msg is not None else None
        except VirtualBordersError as exc:
            self._warn_once(f"enc-{color.encoding}", f"dropping frames: {exc}")
            return None
        size = (info.height, info.width)
        if bgr.shape[:2] != size or (depth is not None and depth.shape != size):
            depth_shape = None if depth is None else depth.shape
            self._warn_once(
                "size",
                f"dropping frames: colour {bgr.shape[:2]}, depth {depth_shape} and camera "
                f"info {size} differ",
            )
            return None
        stamp = conv.stamp_to_s(color.header.stamp)
        return SensorFrame(stamp, bgr, depth, info, self.mount, pose)

    # -- buttons -----------------------------------------------------------------------------
    def _next_seen(self) -> None:
        if self.settings.activate_on_next:
            self.activate()

    def _event(self, event: Event, response: Trigger.Response) -> Trigger.Response:
        if self.session is None:
            response.success, response.message = False, "no map yet"
            return response
        stamp = max(self._last_stamp_s, self._now_s())
        self._store_problem = None
        transition = self.session.handle_event(event, stamp)
        if event is Event.NEXT:
            self._next_seen()
        actions = [a.name for a in transition.actions]
        response.success = Action.REJECT not in transition.actions
        response.message = (
            f"{transition.source.value} -> {transition.target.value} ({', '.join(actions)})"
        )
        if self.session.refusal is not None:
            response.message += f": {self.session.refusal}"
            self.get_logger().info(f"{event.value} refused: {self.session.refusal}")
        if self._store_problem is not None:
            response.success = False
            response.message += f"; not stored: {self._store_problem}"
        return response

    def _undo(self, response: Trigger.Response) -> Trigger.Response:
        """With a store: undo its last change (any kind, any writer); without: remove the
        newest border."""
        if self.session is None:
            response.success, response.message = False, "no map yet"
            return response
        if self.store is not None:
            from virtual_borders.store import StoreError

            try:
                change = self.store.undo()
            except StoreError as exc:
                response.success, response.message = False, str(exc)
                return response
            self._follow_store()
            response.success = True
            response.message = (
                f"undid revision {change.target_revision} (now revision {change.revision})"
            )
            return response
        border = self.session.undo_last(self._now_s())
        response.success = border is not None
        response.message = "no border to undo" if border is None else f"removed {border.id}"
        return response

    def _activate_srv(self, response: Trigger.Response) -> Trigger.Response:
        self.activate()
        response.success, response.message = True, "active"
        return response

    def _deactivate_srv(self, response: Trigger.Response) -> Trigger.Response:
        self.deactivate()
        response.success, response.message = True, "inactive"
        return response

    # -- the node's own web page (web_port) ----------------------------------------------------
    def _bind_web(self) -> NodeWebPage | None:
        if not self.settings.web_port:
            return None
        from virtual_borders.ros.web_link import NodeWebConfig, NodeWebPage

        try:
            config = NodeWebConfig.from_environment(self.settings.web_port, self.settings.web_host)
            return NodeWebPage.bind(config, self.settings.borders_file)
        except VirtualBordersError as exc:
            self.get_logger().error(f"no web page: {exc}")
            return None

    def _start_web(self, session: TeachingSession, prior: OccupancyGrid) -> None:
        if self.web is None:
            return
        try:
            self.web.start(session, prior, self.teaching.borders)
        except (VirtualBordersError, OSError) as exc:
            self.get_logger().error(f"no web page: {exc}")
            self.web.stop()
            self.web = None
            return
        token = " (token from VBORDERS_TOKEN)" if self.web.config.token else ""
        self.get_logger().info(
            f"web page with the live view: {self.web.config.url}{token}, borders in "
            f"{self.web.borders_file}"
        )

    def destroy_node(self) -> None:
        if self.web is not None:
            self.web.stop()
        super().destroy_node()


def _declared(node: Node, config: C, prefix: str = "") -> C:
    declare_config(node, config, prefix)
    return config
