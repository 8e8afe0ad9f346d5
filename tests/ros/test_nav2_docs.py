"""docs/nav2/: the parameter files a Nav2 user includes load with PyYAML, name the topics the
node publishes, and the node's own example parameters are accepted by the node."""

from __future__ import annotations

from pathlib import Path

import pytest
import rclpy
import yaml
from rclpy.context import Context

from virtual_borders.ros.layer_out import MASK_TOPIC
from virtual_borders.ros.teach_node import CMD_TOPIC, TeachNode
from virtual_borders.teaching.poses import PoseSource

pytestmark = pytest.mark.ros

DOCS = Path(__file__).resolve().parents[2] / "docs" / "nav2"


def _section(data: object, *keys: str) -> dict[str, object]:
    """The mapping at ``data[keys[0]][keys[1]]...`` (each level must be a mapping)."""
    for key in keys:
        assert isinstance(data, dict), key
        data = data[key]
    assert isinstance(data, dict)
    return data


def _load(name: str, *keys: str) -> dict[str, object]:
    """The mapping at ``keys`` in the YAML file ``name`` of docs/nav2."""
    return _section(yaml.safe_load((DOCS / name).read_text(encoding="utf-8")), *keys)


def test_keepout_params_name_the_mask_the_node_publishes() -> None:
    params = _load("keepout_params.yaml")
    info = _section(params, "costmap_filter_info_server", "ros__parameters")
    assert info["type"] == 0
    assert (info["base"], info["multiplier"]) == (0.0, 1.0)
    assert info["mask_topic"] == "/" + MASK_TOPIC  # the node's relative name at the root
    assert info["filter_info_topic"] == "/costmap_filter_info"
    manager = _section(params, "lifecycle_manager_costmap_filters", "ros__parameters")
    assert manager["node_names"] == ["costmap_filter_info_server"]
    assert manager["autostart"] is True
    for costmap in ("global_costmap", "local_costmap"):
        costmap_params = _section(params, costmap, costmap, "ros__parameters")
        plugins = costmap_params["plugins"]
        assert isinstance(plugins, list)
        # after the inflation layer: the keep-out cells are not inflated (see the file)
        assert plugins.index("keepout_filter") > plugins.index("inflation_layer")
        keepout = _section(costmap_params, "keepout_filter")
        assert keepout["plugin"] == "nav2_costmap_2d::KeepoutFilter"
        assert keepout["filter_info_topic"] == info["filter_info_topic"]


def test_twist_mux_gives_the_teaching_node_priority_over_nav2() -> None:
    topics = _load("twist_mux.yaml", "twist_mux", "ros__parameters", "topics")
    teaching, navigation = _section(topics, "teaching"), _section(topics, "navigation")
    assert teaching["topic"] == CMD_TOPIC
    priority, other = teaching["priority"], navigation["priority"]
    assert isinstance(priority, int) and isinstance(other, int)
    assert priority > other


def test_the_node_reads_the_example_parameters(ros_env: dict[str, str]) -> None:
    context = Context()
    args = ["vborders", "--ros-args", "--params-file", str(DOCS / "vborders_params.yaml")]
    rclpy.init(args=args, context=context, domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    try:
        node = TeachNode(context=context)
        expected = _load("vborders_params.yaml", "virtual_borders", "ros__parameters")
        assert isinstance(expected["pose_source"], str)
        assert node.settings.pose_source is PoseSource(expected["pose_source"])
        assert node.settings.max_age_s == expected["max_age_s"]
        assert node.teaching.follower.max_linear_mps == expected["follower.max_linear_mps"]
        assert node.mount.z_m == expected["mount.z_m"]
        assert node.mount.pitch_rad == expected["mount.pitch_rad"]
        assert node.device.kind.value == expected["device"]
        assert node.device.marker.markers.side_m == expected["marker.markers.side_m"]
        assert node.device.marker.events.hold_s == expected["marker.events.hold_s"]
        node.destroy_node()
    finally:
        context.try_shutdown()
