"""The teach node in-process over DDS: map in, posterior and mask out, persistence, services,
bad frames dropped, activation, and the zero velocity when each input stops (by stamps)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger

from virtual_borders.borders import Border, BorderKind, load_borders, save_borders
from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import kinect_camera_info
from virtual_borders.detection.config import DetectorConfig
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.ros.teach_node import CMD_TOPIC, ODOM_QOS, TeachNode
from virtual_borders.store import Author, BorderStore, ChangeKind, store_path_for

from .conftest import Graph

STREAM_LIMIT_S = 20.0  # how long Probe.stream waits for its condition at most (s)

pytestmark = pytest.mark.ros

RES_M = 0.05


def _room() -> OccupancyGrid:
    """A 3 m x 2.5 m room at 0.05 m with walls; origin (-0.5, -0.5)."""
    cells = np.zeros((50, 60), np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    return OccupancyGrid(cells, RES_M, Pose2D(-0.5, -0.5, 0.0))


@dataclass
class Sent:
    """Stamps of the last frame and the last odometry a stream sent (s)."""

    frame_s: float = 0.0
    odom_s: float = 0.0


class Probe:
    """Publishers of a robot's drivers and recorders of the node's outputs."""

    def __init__(self, graph: Graph, *, stamped: bool = False) -> None:
        node = graph.probe
        self.graph = graph
        self.map = node.create_publisher(OccupancyGridMsg, "map", LATCHED_QOS)
        self.color = node.create_publisher(Image, "camera/color/image_raw", SENSOR_QOS)
        self.depth = node.create_publisher(Image, "camera/depth/image_raw", SENSOR_QOS)
        self.info = node.create_publisher(CameraInfoMsg, "camera/color/camera_info", SENSOR_QOS)
        self.odom = node.create_publisher(Odometry, "odom", ODOM_QOS)
        self.amcl = node.create_publisher(PoseWithCovarianceStamped, "amcl_pose", LATCHED_QOS)
        self.cmds: list[tuple[float, Twist]] = []
        self.stamped: list[tuple[float, TwistStamped]] = []
        self.states: list[str] = []
        self.active: list[bool] = []
        self.posterior: list[OccupancyGridMsg] = []
        self.masks: list[OccupancyGridMsg] = []
        self.amcl_sent = False
        if stamped:
            node.create_subscription(TwistStamped, CMD_TOPIC, self._stamped, COMMAND_QOS)
        else:
            node.create_subscription(Twist, CMD_TOPIC, self._cmd, COMMAND_QOS)
        node.create_subscription(
            String, "virtual_borders/state", lambda m: self.states.append(m.data), LATCHED_QOS
        )
        node.create_subscription(
            Bool, "virtual_borders/active", lambda m: self.active.append(m.data), LATCHED_QOS
        )
        node.create_subscription(
            OccupancyGridMsg, "virtual_borders/map", self.posterior.append, LATCHED_QOS
        )
        node.create_subscription(
            OccupancyGridMsg, "keepout_filter_mask", self.masks.append, LATCHED_QOS
        )

    def _cmd(self, msg: Twist) -> None:
        self.cmds.append((time.monotonic(), msg))

    def _stamped(self, msg: TwistStamped) -> None:
        self.stamped.append((conv.stamp_to_s(msg.header.stamp), msg))

    def send_odom(self, t_s: float) -> None:
        """Odometry at ``t_s`` (the robot stands at odom (0, 0)); the first one also sends
        AMCL's initial pose: the robot is at map (1, 1)."""
        self.odom.publish(conv.odometry_to_msg(Pose2D(), VelocityCommand(), t_s))
        if not self.amcl_sent:
            self.amcl.publish(conv.pose_to_msg(Pose2D(1.0, 1.0, 0.0), "map", t_s))
            self.amcl_sent = True

    def send_frame(self, t_s: float, *, encoding: str = "bgr8", depth_px: int = 120) -> None:
        info = kinect_camera_info(160, 120)
        bgr = np.full((120, 160, 3), 70, np.uint8)
        color = conv.color_to_image(bgr, info.frame_id, t_s)
        color.encoding = encoding
        depth = np.full((depth_px, 160), 1500, np.uint16)
        self.info.publish(conv.camera_info_to_msg(info, t_s))
        self.depth.publish(conv.depth_to_image(depth, info.frame_id, t_s))
        self.color.publish(color)

    def stream(
        self,
        duration_s: float,
        *,
        frames: bool = True,
        odom: bool = True,
        until: Callable[[], bool] | None = None,
    ) -> Sent:
        """Odometry at 50 Hz and frames at 15 Hz, stamped now, for ``duration_s``; with
        ``until``, on beyond that until it holds (at most ``STREAM_LIMIT_S``), so that what a
        test waits for does not depend on how fast a loaded machine delivers."""
        start = time.time()
        end = start + duration_s
        sent = Sent()
        next_odom = next_frame = start
        while (now := time.time()) < end or (
            until is not None and now < start + STREAM_LIMIT_S and not until()
        ):
            if odom and now >= next_odom:
                self.send_odom(now)
                next_odom, sent.odom_s = now + 0.02, now
            if frames and now >= next_frame:
                self.send_frame(now)
                next_frame, sent.frame_s = now + 1 / 15, now
            self.graph.executor.spin_once(timeout_sec=0.002)
        return sent

    def call(self, service: str) -> Trigger.Response:
        return self.graph.call_trigger(f"virtual_borders/{service}")


def _teach(graph: Graph, **params: object) -> TeachNode:
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return graph.add(TeachNode(context=graph.context, parameter_overrides=overrides))


def _cells(msg: OccupancyGridMsg) -> npt.NDArray[np.int8]:
    return conv.grid_from_msg(msg).cells


def test_map_in_gives_posterior_mask_and_state(graph: Graph) -> None:
    probe = Probe(graph)
    _teach(graph)
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.posterior and probe.masks and probe.states))
    assert conv.grid_from_msg(probe.posterior[-1]) == _room()
    mask = conv.grid_from_msg(probe.masks[-1])
    assert mask.same_geometry(_room())
    assert int(np.count_nonzero(mask.cells)) == 0
    assert probe.states[-1] == "start"


SQUARE = Border(
    "sq",
    BorderKind.POLYGON,
    np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]),
    keep_off=(1.0, 1.0),
)


def _keep_off_cells(msg: OccupancyGridMsg) -> int:
    return int(np.count_nonzero(_cells(msg) == 100))


def test_borders_file_opens_its_store_and_undo_goes_through_it(
    graph: Graph, tmp_path: Path
) -> None:
    path = tmp_path / "borders.geojson"
    save_borders(path, [SQUARE], prior=_room())
    probe = Probe(graph)
    node = _teach(graph, borders_file=str(path))
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.masks))
    mask = conv.grid_from_msg(probe.masks[-1])
    inside, outside = mask.cell_at(1.0, 1.0), mask.cell_at(2.0, 1.7)
    assert inside is not None and outside is not None
    assert mask.cells[inside[1], inside[0]] == 100
    assert mask.cells[outside[1], outside[0]] == 0
    # 1 m x 1 m at 0.05 m: 400 cells inside, the 8-connected outline adds up to one ring more.
    assert 400 <= _keep_off_cells(probe.masks[-1]) <= 21 * 21
    assert conv.grid_from_msg(probe.posterior[-1]).cells[inside[1], inside[0]] == 100
    assert node.store is not None
    assert node.store.store.path == store_path_for(path)

    reply = probe.call("undo")  # undoes the store's last change: the import of the file
    assert reply.success, reply.message
    assert graph.spin_until(lambda: _keep_off_cells(probe.masks[-1]) == 0)
    assert load_borders(path) == []  # the GeoJSON mirror follows the store
    assert not probe.call("undo").success  # nothing left to undo


def test_previous_in_start_removes_the_newest_border_as_robot(graph: Graph, tmp_path: Path) -> None:
    path = tmp_path / "b.vbstore"
    with BorderStore.open(path, _room()) as store:
        store.add(SQUARE, expected_revision=0, author=Author.CLI)
    probe = Probe(graph)
    _teach(graph, borders_file=str(path))
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.masks) and _keep_off_cells(probe.masks[-1]) > 0)
    assert probe.call("previous").success
    assert graph.spin_until(lambda: _keep_off_cells(probe.masks[-1]) == 0)
    with BorderStore.open(path, _room()) as store:
        last = store.history()[-1]
        assert (last.kind, last.author, last.border_ids) == (
            ChangeKind.REMOVE,
            Author.ROBOT,
            ("sq",),
        )


def test_an_outside_change_is_republished(graph: Graph, tmp_path: Path) -> None:
    """A removal made by another program (the web page) reaches Nav2's mask: the node polls
    the store's revision every ``store_poll_s`` (0.25 s); not timed here."""
    path = tmp_path / "b.vbstore"
    with BorderStore.open(path, _room()) as store:
        store.add(SQUARE, expected_revision=0, author=Author.CLI)
    probe = Probe(graph)
    _teach(graph, borders_file=str(path))
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.masks) and _keep_off_cells(probe.masks[-1]) > 0)
    graph.spin_for(0.3)
    count = len(probe.masks)
    with BorderStore.open(path, _room()) as web:  # the web page removes it
        web.remove("sq", expected_revision=1, author=Author.WEB)
    assert graph.spin_until(lambda: len(probe.masks) > count, 10.0)
    assert _keep_off_cells(probe.masks[-1]) == 0


def test_a_store_for_another_map_is_refused_untouched(graph: Graph, tmp_path: Path) -> None:
    path = tmp_path / "b.vbstore"
    other = OccupancyGrid(np.zeros((45, 45), np.int8), RES_M, Pose2D(-0.5, -0.5, 0.0))
    with BorderStore.open(path, other) as store:
        store.add(SQUARE, expected_revision=0, author=Author.CLI)
    before = path.read_bytes()
    probe = Probe(graph)
    node = _teach(graph, borders_file=str(path))
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.masks))
    assert node.store is None
    assert _keep_off_cells(probe.masks[-1]) == 0
    assert not probe.call("undo").success
    assert probe.call("next").success  # teaching goes on, in memory
    graph.spin_for(0.5)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.vbstore"]


def test_pointer_colour_is_the_hue_ranges_parameter(graph: Graph) -> None:
    probe = Probe(graph)
    node = _teach(graph, **{"detector.hue_ranges": [45, 85]})
    hues = node.get_parameter("detector.hue_ranges")
    assert hues.type_ == Parameter.Type.INTEGER_ARRAY
    assert list(hues.value) == [45, 85]
    assert node.teaching.detector == DetectorConfig.green()
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: node.session is not None)
    session = node.session
    assert session is not None
    assert session.config.detector.hue_ranges == ((45, 85),)


def test_services_move_the_state_machine(graph: Graph) -> None:
    probe = Probe(graph)
    _teach(graph)
    reply = probe.call("next")
    assert not reply.success
    assert reply.message == "no map yet"
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: probe.states == ["start"])
    reply = probe.call("next")
    assert reply.success, reply.message
    assert graph.spin_until(lambda: probe.states[-1:] == ["record"])
    assert probe.call("previous").success
    assert graph.spin_until(lambda: probe.states[-1:] == ["start"])


def _started(graph: Graph, probe: Probe, **params: object) -> TeachNode:
    node = _teach(graph, **params)
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.states))
    return node


def test_bad_frames_are_dropped_good_frames_drive(graph: Graph) -> None:
    probe = Probe(graph)
    node = _started(graph, probe)
    assert probe.call("activate").success
    t0 = time.time()
    for i in range(5):  # an unknown encoding, then a depth image of the wrong size
        probe.send_odom(t0 + 0.05 * i)
        probe.send_frame(t0 + 0.05 * i, encoding="yuv422")
        graph.spin_for(0.05)
    for i in range(5, 10):
        probe.send_odom(t0 + 0.05 * i)
        probe.send_frame(t0 + 0.05 * i, depth_px=100)
        graph.spin_for(0.05)
    assert probe.cmds == []
    assert node.session is not None
    probe.stream(0.7, until=lambda: len(probe.cmds) >= 5)
    assert len(probe.cmds) >= 5
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for _, c in probe.cmds)  # no spot


def test_frames_without_amcl_pose_are_dropped(graph: Graph) -> None:
    probe = Probe(graph)
    _started(graph, probe)
    probe.call("activate")
    probe.amcl_sent = True  # never send AMCL's pose: no map -> odom
    probe.stream(0.6)
    assert probe.cmds == []


def test_inactive_publishes_nothing_and_deactivation_sends_one_zero(graph: Graph) -> None:
    probe = Probe(graph)
    _started(graph, probe)
    probe.stream(0.6)
    assert probe.cmds == []
    assert probe.active[-1:] == [False]
    assert probe.call("activate").success
    probe.stream(0.6, until=lambda: len(probe.cmds) >= 5)
    assert graph.spin_until(lambda: probe.active[-1:] == [True])
    assert len(probe.cmds) >= 5
    assert probe.call("deactivate").success
    graph.spin_for(0.1)
    count = len(probe.cmds)
    probe.stream(0.8)
    assert len(probe.cmds) == count  # nothing more while inactive
    assert probe.active[-1:] == [False]


def test_first_next_activates_when_allowed(graph: Graph) -> None:
    probe = Probe(graph)
    node = _started(graph, probe, activate_on_next=True)
    assert not node.active
    assert probe.call("next").success
    assert node.active


def _zero_after_silence(
    node: TeachNode, after: list[tuple[float, TwistStamped]], killed: str
) -> bool:
    """Whether a command stamped past the silenced input's last message has come."""
    if killed == "frames":
        last, margin = node.last_frame_stamp_s, 0.2
    else:
        last, margin = node.poses.newest_stamp_s or math.inf, 0.1
    return any(t > last + margin for t, _ in after)


@pytest.mark.parametrize("killed", ["frames", "odometry", "fault"])
def test_one_zero_velocity_follows_the_last_input(graph: Graph, killed: str) -> None:
    """Frames and odometry flow and the node commands (zeros: there is no spot); then one
    input stops, or a callback raises: exactly one zero follows, stamped (TwistStamped, the
    node's clock) no sooner than ``max_age_s`` after the last message of that input (the
    watchdog judges by stamps), then nothing. How soon after it comes is a matter of the
    machine's load: ``benchmarks/bench_watchdog.py`` measures it."""
    probe = Probe(graph, stamped=True)
    fault = {"fault_at_frame": 12} if killed == "fault" else {}
    node = _started(graph, probe, cmd_vel_stamped=True, **fault)
    probe.call("activate")
    if killed == "fault":
        probe.stream(1.6, until=lambda: not node.active)  # the 12th frame raises
        assert not node.active
        stamps = [t for t, _ in probe.stamped]
        assert 5 <= len(stamps) <= 12
        zero = probe.stamped[-1][1].twist
        assert (zero.linear.x, zero.angular.z) == (0.0, 0.0)
        assert stamps[-1] >= stamps[-2]  # after the last good frame's command
        return
    probe.stream(1.0, until=lambda: len(probe.stamped) >= 5)
    assert len(probe.stamped) >= 5  # commands flow (15 Hz frames)
    before = len(probe.stamped)
    sent = probe.stream(
        1.0,
        frames=killed != "frames",
        odom=killed != "odometry",
        until=lambda: _zero_after_silence(node, probe.stamped[before:], killed),
    )
    after = probe.stamped[before:]
    if killed == "frames":  # (the last frame's own command may still have been in flight)
        last_input = node.last_frame_stamp_s
        assert [t for t, _ in after if t > last_input + 0.2] == [after[-1][0]]
        earliest = 0.3
    else:  # frames newer than the last odometry wait for it (never processed), so the
        # frame watchdog may fire first: up to one frame period (1/15 s) before 0.3 s
        assert node.poses.newest_stamp_s is not None
        last_input = node.poses.newest_stamp_s
        assert sent.frame_s > last_input + 0.5  # frames kept coming
        assert [t for t, _ in after if t > last_input + 0.1] == [after[-1][0]]
        earliest = 0.3 - 1 / 15 - 0.01
    zero = after[-1][1].twist
    assert (zero.linear.x, zero.angular.z) == (0.0, 0.0)
    assert after[-1][0] - last_input >= earliest
    assert node.active


class _Log:
    """A stand-in for the node's logger that keeps what it was told."""

    def __init__(self) -> None:
        self.warnings: list[str] = []

    def warning(self, text: str) -> None:
        self.warnings.append(text)

    def info(self, text: str) -> None:
        pass

    def error(self, text: str) -> None:
        pass


def test_the_session_warnings_reach_the_node_log(
    graph: Graph, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A border that did not close (the session's warning) is logged by the node (issue 16)."""
    probe = Probe(graph)
    node = _teach(graph)
    log = _Log()
    monkeypatch.setattr(node, "get_logger", lambda: log)
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: node.session is not None)
    assert node.session is not None
    node.session.warn("border b1: the recording ended 0.70 m from its start")
    assert log.warnings == ["border b1: the recording ended 0.70 m from its start"]
