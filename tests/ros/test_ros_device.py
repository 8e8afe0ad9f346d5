"""The teach node's ``device`` and ``marker.*`` parameters (:mod:`virtual_borders.ros.device`)."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter

from virtual_borders.errors import ConfigError
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.teach_node import TeachNode
from virtual_borders.teaching.devices import DeviceKind, MarkerDevice, MarkerDeviceConfig

from .conftest import Graph
from .test_ros_teach_node import Probe, _room

pytestmark = pytest.mark.ros


def _teach(graph: Graph, **params: object) -> TeachNode:
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    node = TeachNode(context=graph.context, parameter_overrides=overrides)
    graph.add(node)
    return node


def test_pointer_is_the_default_and_the_marker_parameters_exist(graph: Graph) -> None:
    node = _teach(graph)
    assert node.device.kind is DeviceKind.POINTER
    assert node.device.make() is None
    assert node.get_parameter("device").value == "pointer"
    assert node.get_parameter("marker.markers.side_m").value == 0.15
    assert node.get_parameter("marker.markers.dictionary").value == "DICT_4X4_50"
    assert node.get_parameter("marker.events.hold_s").value == 1.0
    assert node.device.marker == MarkerDeviceConfig()


def test_device_marker_gives_the_session_a_marker_device(graph: Graph) -> None:
    node = _teach(
        graph,
        device="marker",
        **{"marker.markers.side_m": 0.12, "marker.markers.next_id": 7, "marker.events.hold_s": 0.5},
    )
    assert node.device.kind is DeviceKind.MARKER
    cards = node.device.marker
    assert (cards.markers.side_m, cards.markers.next_id, cards.events.hold_s) == (0.12, 7, 0.5)
    device = node.device.make()
    assert isinstance(device, MarkerDevice)
    assert device.config == cards
    assert node.device.make() is not device  # a fresh decoder for every session
    assert "follow 0, next 7, previous 2, side 0.12 m" in node.device.describe()


def test_a_marker_node_processes_frames_through_its_device(graph: Graph) -> None:
    probe = Probe(graph)
    node = _teach(graph, device="marker")
    probe.map.publish(conv.grid_to_msg(_room()))
    assert graph.spin_until(lambda: node.session is not None)
    before = node.last_frame_stamp_s  # -1: no frame processed yet
    probe.stream(1.0, until=lambda: node.last_frame_stamp_s > before)
    assert node.last_frame_stamp_s > before  # a frame of the stream went through the session
    assert probe.states[-1] == "start"  # no card: nothing happened, nothing failed


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"device": "laser"}, "device"),
        ({"device": "marker", "marker.markers.next_id": 0}, "must differ"),
        ({"marker.events.hold_s": 0.0}, "hold_s"),
    ],
)
def test_bad_device_parameters_are_config_errors(
    graph: Graph, params: dict[str, object], message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        _teach(graph, **params)
