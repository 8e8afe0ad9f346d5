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
``pose``                        PoseWithCovarianceStamped    sensor data; ``map`` frame (AMCL)
``map``                         nav_msgs/OccupancyGrid       transient local; the prior
``cmd_vel``                     Twist (TwistStamped by       reliable
                                ``cmd_vel_stamped``)
``~/state``                     std_msgs/String              transient local; start, record,
                                                             keep_off
``~/led`` / ``~/beep``          ColorRGBA / String           the LED colour / beep pattern
``~/spot``                      geometry_msgs/PointStamped   the spot in the ``map`` frame
``virtual_borders/map``         nav_msgs/OccupancyGrid       transient local; the posterior
``keepout_filter_mask``         nav_msgs/OccupancyGrid       transient local; 100 keep-off, 0
                                                             else (Nav2 keepout, base 0, mult 1)
``~/borders``                   MarkerArray                  RViz
=============================== ============================ ===================================

Services ``~/next``, ``~/previous``, ``~/undo`` (std_srvs/Trigger) are the robot's buttons.

Parameters: the node's own (:class:`TeachNodeConfig`), every leaf of the core's
``TeachingConfig`` by its dotted name (``follower.max_linear_mps``, ``detector.min_value``, ...)
and the camera mount as ``mount.*`` (see :mod:`virtual_borders.ros.params`). The pointer colour
is ``detector.hue_ranges``, an INTEGER_ARRAY of inclusive (low, high) OpenCV hue pairs
(0..179) given one after another: ``[0, 8, 168, 179]`` (red, the default) or ``[45, 85]``
(a green pointer); a length that is not even is refused.

Frames: a frame is the newest colour image with a depth image of the same stamp (within
``sync_tolerance_s``), the newest camera info and the newest pose; it is processed once. Time:
the session runs on the colour images' stamps; the watchdog measures the time since a frame
was last *received* on the node's clock and adds it to that stamp, so a camera clock offset
cannot fake a timeout. Safety: a zero velocity is published once when no frame was processed
for ``frame_timeout_s`` (frames or poses stopped: a frame is not built from a pose older than
``pose_timeout_s``), whenever the follower loses the spot (the core returns STOP), and on
shutdown. Nav2's AMCL publishes a pose only on filter updates: on a real robot raise
``pose_timeout_s`` or republish the TF pose at the camera rate.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from geometry_msgs.msg import PointStamped, PoseWithCovarianceStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from sensor_msgs.msg import Image
from std_msgs.msg import ColorRGBA, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import ConfigError, VirtualBordersError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import Beep, LedColor, TeachingState
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.params import declare_config, read_config
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.teaching.protocols import SensorFrame

__all__ = ["TeachNode", "TeachNodeConfig"]

NODE_NAME = "virtual_borders"


@dataclass(frozen=True)
class TeachNodeConfig:
    """The node's own parameters (the core's are the TeachingConfig leaves, the camera mount
    is ``mount.*``).

    Attributes:
        map_frame: the fixed frame of poses, maps, spots and markers.
        base_frame: frame_id of a TwistStamped ``cmd_vel``.
        borders_file: GeoJSON file of the taught borders: loaded at start, saved atomically at
            every change ("" keeps borders in memory only).
        cmd_vel_stamped: publish geometry_msgs/TwistStamped instead of Twist.
        pose_timeout_s: a frame is not built from a pose received longer ago than this (s).
        sync_tolerance_s: colour and depth images pair when their stamps differ by <= this (s).
        use_depth: pair colour with depth images (False: colour only, no spot location).
        watchdog_period_s: how often the frame watchdog runs (s).
    """

    map_frame: str = "map"
    base_frame: str = "base_link"
    borders_file: str = ""
    cmd_vel_stamped: bool = False
    pose_timeout_s: float = 0.3
    sync_tolerance_s: float = 0.02
    use_depth: bool = True
    watchdog_period_s: float = 0.05

    def __post_init__(self) -> None:
        if not (self.pose_timeout_s > 0 and self.watchdog_period_s > 0):
            raise ConfigError("pose_timeout_s and watchdog_period_s must be positive")
        if not self.sync_tolerance_s >= 0:
            raise ConfigError("sync_tolerance_s must not be negative")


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

    def __init__(self, node_name: str = NODE_NAME, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        from virtual_borders.teaching.session import TeachingConfig

        self.settings = read_config(self, _declared(self, TeachNodeConfig()))
        self.teaching = read_config(self, _declared(self, TeachingConfig()))
        self.mount = read_config(self, _declared(self, CameraMount(), "mount."), "mount.")
        self.session: Any = None
        self._feedback = _TopicFeedback(self)
        self._warned: set[str] = set()
        self._color: Image | None = None
        self._depth: Image | None = None
        self._info: CameraInfo | None = None
        self._pose: tuple[Pose2D, float] | None = None  # pose, node time received (s)
        self._last_stamp_s = -1.0
        self._last_frame_node_s: float | None = None
        self._frames_alive = False  # a frame was processed since the last watchdog stop
        from virtual_borders.detection import LaserSpotDetector

        # compiled now (once per installation ~11 s, then from the disk cache), not on a frame
        LaserSpotDetector(self.teaching.detector).warm_up()
        self._make_publishers()
        self._make_subscriptions()
        for name, handler in (("next", self._srv_next), ("previous", self._srv_previous)):
            self.create_service(Trigger, f"~/{name}", handler)
        self.create_service(Trigger, "~/undo", self._srv_undo)
        self.create_timer(self.settings.watchdog_period_s, self._watchdog)
        self.get_logger().info("waiting for a map on 'map'")

    # -- set-up ------------------------------------------------------------------------------
    def _make_publishers(self) -> None:
        cmd_type = TwistStamped if self.settings.cmd_vel_stamped else Twist
        self._cmd_pub = self.create_publisher(cmd_type, "cmd_vel", COMMAND_QOS)
        self._spot_pub = self.create_publisher(PointStamped, "~/spot", COMMAND_QOS)
        self._posterior_pub = self.create_publisher(
            OccupancyGridMsg, "virtual_borders/map", LATCHED_QOS
        )
        self._mask_pub = self.create_publisher(OccupancyGridMsg, "keepout_filter_mask", LATCHED_QOS)
        self._markers_pub = self.create_publisher(MarkerArray, "~/borders", LATCHED_QOS)

    def _make_subscriptions(self) -> None:
        self.create_subscription(Image, "camera/color/image_raw", self._on_color, SENSOR_QOS)
        self.create_subscription(Image, "camera/depth/image_raw", self._on_depth, SENSOR_QOS)
        self.create_subscription(
            CameraInfoMsg, "camera/color/camera_info", self._on_info, SENSOR_QOS
        )
        self.create_subscription(PoseWithCovarianceStamped, "pose", self._on_pose, SENSOR_QOS)
        self.create_subscription(OccupancyGridMsg, "map", self._on_map, LATCHED_QOS)

    # -- helpers -----------------------------------------------------------------------------
    def _now_s(self) -> float:
        return float(self.get_clock().now().nanoseconds) * 1e-9

    def _session_now_s(self) -> float:
        """Now in the session's time base (the colour stamps)."""
        if self._last_frame_node_s is None:
            return self._now_s()
        return self._last_stamp_s + (self._now_s() - self._last_frame_node_s)

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def publish_command(self, cmd: VelocityCommand) -> None:
        """Publish ``cmd`` on ``cmd_vel`` (Twist or TwistStamped)."""
        if self.settings.cmd_vel_stamped:
            self._cmd_pub.publish(
                conv.twist_stamped_to_msg(cmd, self.settings.base_frame, self._now_s())
            )
        else:
            self._cmd_pub.publish(conv.twist_to_msg(cmd))

    def stop_robot(self) -> None:
        """Publish a zero velocity (shutdown, watchdog)."""
        self.publish_command(VelocityCommand())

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
            self.session.set_prior(prior)
        self.get_logger().info(f"prior map {prior.width}x{prior.height} at {prior.resolution} m")

    def _start_session(self, prior: OccupancyGrid) -> None:
        from virtual_borders.teaching.session import TeachingSession

        borders = self._load_borders()
        try:
            self.session = TeachingSession(prior, self._feedback, self.teaching, borders)
        except VirtualBordersError as exc:
            self.get_logger().error(f"borders from {self.settings.borders_file} do not fit: {exc}")
            self.session = TeachingSession(prior, self._feedback, self.teaching)
        self.session.add_listener(self._on_layer)  # the session announced its state itself
        self._publish_layer(self.session.layer, save=False)

    def _load_borders(self) -> list[Any]:
        path = self.settings.borders_file
        if not path or not Path(path).exists():
            return []
        from virtual_borders.borders import load_borders

        try:
            loaded: Any = load_borders(Path(path))
        except VirtualBordersError as exc:
            self.get_logger().error(f"cannot load borders: {exc}; starting without")
            return []
        borders = list(getattr(loaded, "borders", loaded))
        self.get_logger().info(f"loaded {len(borders)} border(s) from {path}")
        return borders

    def _on_layer(self, layer: Any) -> None:
        self._publish_layer(layer, save=True)

    def _publish_layer(self, layer: Any, *, save: bool) -> None:
        now, frame = self._now_s(), self.settings.map_frame
        self._posterior_pub.publish(conv.grid_to_msg(layer.posterior, frame, now))
        self._mask_pub.publish(conv.grid_to_msg(layer.keepout_grid(), frame, now))
        self._markers_pub.publish(conv.borders_to_markers(layer.borders, frame, now))
        if save and self.settings.borders_file:
            from virtual_borders.borders import save_borders

            try:
                save_borders(Path(self.settings.borders_file), layer.borders, prior=layer.prior)
            except VirtualBordersError as exc:
                self.get_logger().error(f"cannot save borders: {exc}")

    # -- sensors -----------------------------------------------------------------------------
    def _on_info(self, msg: CameraInfoMsg) -> None:
        try:
            self._info = conv.camera_info_from_msg(msg)
        except VirtualBordersError as exc:
            self._warn_once("info", f"dropping bad camera info: {exc}")

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        if msg.header.frame_id and msg.header.frame_id != self.settings.map_frame:
            self._warn_once("pose-frame", f"dropping poses in {msg.header.frame_id!r}")
            return
        try:
            self._pose = (conv.pose_from_msg(msg), self._now_s())
        except VirtualBordersError as exc:
            self._warn_once("pose", f"dropping a bad pose: {exc}")

    def _on_color(self, msg: Image) -> None:
        self._color = msg
        self._try_process()

    def _on_depth(self, msg: Image) -> None:
        self._depth = msg
        self._try_process()

    def _paired(self) -> tuple[Image, Image | None] | None:
        color, depth = self._color, self._depth
        if color is None or self.session is None or self._info is None or self._pose is None:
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

    def _try_process(self) -> None:
        paired = self._paired()
        if paired is None or self._pose is None or self._info is None:
            return
        color, depth_msg = paired
        pose, pose_received_s = self._pose
        now = self._now_s()
        if now - pose_received_s > self.settings.pose_timeout_s:
            self._warn_once("pose-stale", "poses stopped arriving: frames dropped")
            return
        frame = self._frame(color, depth_msg, self._info, pose)
        self._last_stamp_s = conv.stamp_to_s(color.header.stamp)
        if frame is None:
            return
        self._last_frame_node_s = now
        cmd = self.session.process_frame(frame)
        self.publish_command(cmd)
        self._frames_alive = True
        spot = self.session.last_spot
        if spot is not None and spot.stamp_s == frame.stamp_s:
            self._spot_pub.publish(
                conv.point_stamped(spot.map_xyz, self.settings.map_frame, frame.stamp_s)
            )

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

    def _watchdog(self) -> None:
        if self.session is None or not self._frames_alive:
            return
        if self.session.watchdog(self._session_now_s()) is not None:
            self.get_logger().warning("no frames: stopping the robot")
            self._frames_alive = False
            self.stop_robot()

    # -- buttons -----------------------------------------------------------------------------
    def _event(self, event: Event, response: Any) -> Any:
        if self.session is None:
            response.success, response.message = False, "no map yet"
            return response
        transition = self.session.handle_event(event, self._session_now_s())
        actions = [a.name for a in getattr(transition, "actions", ())]
        response.success = "REJECT" not in actions
        response.message = (
            f"{transition.source.value} -> {transition.target.value} ({', '.join(actions)})"
        )
        if self.session.refusal is not None:
            response.message += f": {self.session.refusal}"
            self.get_logger().info(f"{event.value} refused: {self.session.refusal}")
        return response

    def _srv_next(self, _request: Any, response: Any) -> Any:
        return self._event(Event.NEXT, response)

    def _srv_previous(self, _request: Any, response: Any) -> Any:
        return self._event(Event.PREVIOUS, response)

    def _srv_undo(self, _request: Any, response: Any) -> Any:
        if self.session is None:
            response.success, response.message = False, "no map yet"
            return response
        border = self.session.undo_last(self._session_now_s())
        response.success = border is not None
        response.message = "no border to undo" if border is None else f"removed {border.id}"
        return response


def _declared(node: Node, config: Any, prefix: str = "") -> Any:
    declare_config(node, config, prefix)
    return config
