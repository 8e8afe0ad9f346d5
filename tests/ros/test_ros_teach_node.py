"""The teach node in-process over DDS: map in, posterior and mask out, persistence, services,
bad frames dropped, the frame watchdog."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

from virtual_borders.borders import Border, BorderKind, load_borders, save_borders
from virtual_borders.detection.camera import kinect_camera_info
from virtual_borders.detection.config import DetectorConfig
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.ros.teach_node import TeachNode

from .conftest import Graph

pytestmark = pytest.mark.ros

RES_M = 0.05


def _room() -> OccupancyGrid:
    """A 3 m x 2.5 m room at 0.05 m with walls; origin (-0.5, -0.5)."""
    cells = np.zeros((50, 60), np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    return OccupancyGrid(cells, RES_M, Pose2D(-0.5, -0.5, 0.0))


class Probe:
    """Publishers of a robot's drivers and recorders of the node's outputs."""

    def __init__(self, graph: Graph) -> None:
        node = graph.probe
        self.graph = graph
        self.map = node.create_publisher(OccupancyGridMsg, "map", LATCHED_QOS)
        self.color = node.create_publisher(Image, "camera/color/image_raw", SENSOR_QOS)
        self.depth = node.create_publisher(Image, "camera/depth/image_raw", SENSOR_QOS)
        self.info = node.create_publisher(CameraInfoMsg, "camera/color/camera_info", SENSOR_QOS)
        self.pose = node.create_publisher(PoseWithCovarianceStamped, "pose", SENSOR_QOS)
        self.cmds: list[tuple[float, Twist]] = []
        self.states: list[str] = []
        self.posterior: list[OccupancyGridMsg] = []
        self.masks: list[OccupancyGridMsg] = []
        node.create_subscription(Twist, "cmd_vel", self._cmd, COMMAND_QOS)
        node.create_subscription(
            String, "virtual_borders/state", lambda m: self.states.append(m.data), LATCHED_QOS
        )
        node.create_subscription(
            OccupancyGridMsg, "virtual_borders/map", self.posterior.append, LATCHED_QOS
        )
        node.create_subscription(
            OccupancyGridMsg, "keepout_filter_mask", self.masks.append, LATCHED_QOS
        )

    def _cmd(self, msg: Twist) -> None:
        self.cmds.append((time.monotonic(), msg))

    def send_frame(self, t_s: float, *, encoding: str = "bgr8", depth_px: int = 120) -> None:
        info = kinect_camera_info(160, 120)
        bgr = np.full((120, 160, 3), 70, np.uint8)
        color = conv.color_to_image(bgr, info.frame_id, t_s)
        color.encoding = encoding
        depth = np.full((depth_px, 160), 1500, np.uint16)
        self.info.publish(conv.camera_info_to_msg(info, t_s))
        self.pose.publish(conv.pose_to_msg(Pose2D(1.0, 1.0, 0.0), "map", t_s))
        self.depth.publish(conv.depth_to_image(depth, info.frame_id, t_s))
        self.color.publish(color)

    def call(self, service: str) -> Any:
        client = self.graph.probe.create_client(Trigger, f"virtual_borders/{service}")
        assert self.graph.spin_until(client.service_is_ready, 5.0)
        future = client.call_async(Trigger.Request())
        assert self.graph.spin_until(future.done, 5.0)
        return future.result()


def _teach(graph: Graph, **params: Any) -> TeachNode:
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return graph.add(TeachNode(context=graph.context, parameter_overrides=overrides))  # type: ignore[no-any-return]


def _cells(msg: OccupancyGridMsg) -> np.ndarray[Any, np.dtype[np.int8]]:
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


def test_borders_file_is_loaded_and_saved_at_every_change(graph: Graph, tmp_path: Path) -> None:
    path = tmp_path / "borders.geojson"
    square = Border(
        "sq",
        BorderKind.POLYGON,
        np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]),
        keep_off=(1.0, 1.0),
    )
    save_borders(path, [square], prior=_room())
    probe = Probe(graph)
    _teach(graph, borders_file=str(path))
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.masks))
    mask = conv.grid_from_msg(probe.masks[-1])
    inside, outside = mask.cell_at(1.0, 1.0), mask.cell_at(2.0, 1.7)
    assert inside is not None and outside is not None
    assert mask.cells[inside[1], inside[0]] == 100
    assert mask.cells[outside[1], outside[0]] == 0
    # 1 m x 1 m at 0.05 m: 400 cells inside, the 8-connected outline adds up to one ring more.
    assert 400 <= int(np.count_nonzero(mask.cells == 100)) <= 21 * 21
    assert conv.grid_from_msg(probe.posterior[-1]).cells[inside[1], inside[0]] == 100

    reply = probe.call("undo")
    assert reply.success
    assert graph.spin_until(lambda: int(np.count_nonzero(_cells(probe.masks[-1]))) == 0)
    assert load_borders(path) == []
    assert not probe.call("undo").success


def test_pointer_colour_is_the_hue_ranges_parameter(graph: Graph) -> None:
    probe = Probe(graph)
    node = _teach(graph, **{"detector.hue_ranges": [45, 85]})
    hues = node.get_parameter("detector.hue_ranges")
    assert hues.type_ == Parameter.Type.INTEGER_ARRAY
    assert list(hues.value) == [45, 85]
    assert node.teaching.detector == DetectorConfig.green()
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: node.session is not None)
    assert node.session.config.detector.hue_ranges == ((45, 85),)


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


def test_bad_frames_are_dropped_good_frames_drive_and_the_watchdog_stops(graph: Graph) -> None:
    probe = Probe(graph)
    node = _teach(graph)
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: bool(probe.states))
    t0 = time.time()
    for i in range(5):  # an unknown encoding, then a depth image of the wrong size
        probe.send_frame(t0 + 0.05 * i, encoding="yuv422")
        graph.spin_for(0.05)
    for i in range(5, 10):
        probe.send_frame(t0 + 0.05 * i, depth_px=100)
        graph.spin_for(0.05)
    graph.spin_for(0.5)
    assert probe.cmds == []
    assert node.session is not None
    for i in range(10, 20):
        probe.send_frame(t0 + 0.05 * i)
        graph.spin_for(0.05)
    last_frame = time.monotonic()
    assert graph.spin_until(lambda: bool(probe.cmds) and probe.cmds[-1][0] > last_frame + 0.2)
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for _, c in probe.cmds)  # no spot
    late = [t for t, _ in probe.cmds if t > last_frame + 0.2]
    assert len(late) == 1  # the watchdog's one zero, 0.3 s after the last frame
