"""The config <-> ROS parameter adapter on a real rclpy node (the walk itself is tested in
tests/test_configtree.py)."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from tests.config_cases import Outer
from virtual_borders import configtree, ros
from virtual_borders.detection.camera import CameraMount
from virtual_borders.detection.config import DetectorConfig
from virtual_borders.errors import ConfigError
from virtual_borders.ros import params
from virtual_borders.ros.params import declare_config, flatten_config, read_config
from virtual_borders.teaching import TeachingConfig

pytestmark = pytest.mark.ros


def test_the_walk_is_re_exported_for_existing_callers() -> None:
    assert params.flatten_config is configtree.flatten_config
    assert params.rebuild_config is configtree.rebuild_config
    assert params.ParamSpec is configtree.ParamSpec
    assert ros.flatten_config is configtree.flatten_config


@pytest.fixture
def context() -> Iterator[Context]:
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    ctx.try_shutdown()


def test_declare_and_read_on_a_node(context: Context) -> None:
    overrides: list[Parameter[float | list[float]]] = [
        Parameter("follower.max_linear_mps", value=0.15),
        Parameter("inner.weights", value=[0.5, 0.25]),
        Parameter("mount.z_m", value=0.9),
    ]
    node = Node("params_test", context=context, parameter_overrides=overrides)
    try:
        specs = declare_config(node, Outer())
        declare_config(node, CameraMount(), "mount.")
        assert node.get_parameter("blink.settle_s").value == 0.7
        assert node.get_parameter("inner.limit_m").value is None
        cfg = read_config(node, Outer())
        assert cfg.follower.max_linear_mps == 0.15
        assert cfg.inner.weights == (0.5, 0.25)
        assert cfg.inner.limit_m is None
        mount = read_config(node, CameraMount(), "mount.")
        assert mount.z_m == 0.9
        assert mount.pitch_rad == pytest.approx(CameraMount().pitch_rad)
        assert math.isclose(mount.translation[2], 0.9)
        assert len(specs) == len(flatten_config(Outer()))
    finally:
        node.destroy_node()


def _node(context: Context, name: str, **overrides: Sequence[float]) -> Node:
    parameters = [Parameter(k, value=v) for k, v in overrides.items()]
    return Node(name, context=context, parameter_overrides=parameters)


def test_grouped_tuples_are_flat_arrays_on_a_node(context: Context) -> None:
    node = _node(context, "grouped_test", **{"inner.corners_m": [0.0, 1.0, 2.0]})
    try:
        declare_config(node, Outer())
        ranges = node.get_parameter("inner.ranges")
        assert ranges.type_ == Parameter.Type.INTEGER_ARRAY
        assert list(ranges.value) == [1, 2, 5, 9]
        assert node.get_parameter("inner.offset_m").type_ == Parameter.Type.DOUBLE_ARRAY
        cfg = read_config(node, Outer())
        assert cfg.inner.ranges == ((1, 2), (5, 9))
        assert cfg.inner.corners_m == ((0.0, 1.0, 2.0),)
    finally:
        node.destroy_node()


def test_hue_ranges_default_is_the_red_pairs_flattened(context: Context) -> None:
    node = _node(context, "hue_default_test")
    try:
        declare_config(node, TeachingConfig())
        hues = node.get_parameter("detector.hue_ranges")
        assert hues.type_ == Parameter.Type.INTEGER_ARRAY
        assert list(hues.value) == [0, 8, 168, 179]
        assert read_config(node, TeachingConfig()) == TeachingConfig()
    finally:
        node.destroy_node()


def test_green_pointer_hues_on_a_node(context: Context) -> None:
    node = _node(context, "hue_green_test", **{"detector.hue_ranges": [45, 85]})
    try:
        default = TeachingConfig()
        declare_config(node, default)
        cfg = read_config(node, default)
        assert cfg.detector.hue_ranges == ((45, 85),)
        assert cfg.detector == DetectorConfig.green()
        assert cfg.follower is default.follower  # only the detector changed
    finally:
        node.destroy_node()


def test_hue_ranges_of_odd_length_name_the_parameter(context: Context) -> None:
    node = _node(context, "hue_odd_test", **{"detector.hue_ranges": [0, 8, 168]})
    try:
        declare_config(node, TeachingConfig())
        with pytest.raises(ConfigError, match=r"parameter detector.hue_ranges = \[0, 8, 168\]"):
            read_config(node, TeachingConfig())
    finally:
        node.destroy_node()
