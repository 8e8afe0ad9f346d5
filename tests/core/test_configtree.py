"""The generic walk between nested frozen config dataclasses and flat dotted names."""

from __future__ import annotations

import array
import subprocess
import sys
import typing
from dataclasses import dataclass, replace

import pytest

from tests.config_cases import Colour, Inner, Outer
from virtual_borders.configtree import (
    ParamSpec,
    field_docs,
    find_leaf,
    flatten_config,
    rebuild_config,
    unit_of,
)
from virtual_borders.control import FollowerConfig
from virtual_borders.detection.camera import CameraMount
from virtual_borders.detection.config import DetectorConfig
from virtual_borders.errors import ConfigError
from virtual_borders.interaction.feedback import TeachingState
from virtual_borders.teaching import TeachingConfig


@dataclass(frozen=True)
class WithState:
    """A config whose enum leaf is one of the core's own enums."""

    state: TeachingState = TeachingState.START


def _flat(config: object, prefix: str = "") -> dict[str, object]:
    return {s.name: s.value for s in flatten_config(config, prefix)}


def _custom_teaching() -> TeachingConfig:
    """A TeachingConfig with a leaf of every group and the pointer colour changed."""
    base = TeachingConfig()
    return replace(
        base,
        detector=DetectorConfig.green(),
        follower=replace(base.follower, max_linear_mps=0.1),
        borders=replace(base.borders, close_distance_m=0.4),
        frame_timeout_s=0.6,
        use_blink_codes=False,
    )


@pytest.mark.parametrize("config", [TeachingConfig(), _custom_teaching()])
def test_flatten_then_rebuild_gives_an_equal_teaching_config(config: TeachingConfig) -> None:
    rebuilt = rebuild_config(TeachingConfig(), _flat(config), strict=True)
    assert rebuilt == config
    assert _flat(rebuilt) == _flat(config)


def test_rebuild_with_the_defaults_returns_the_default_itself() -> None:
    base = TeachingConfig()
    assert rebuild_config(base, _flat(base)) is base
    assert rebuild_config(base, {}) is base


@pytest.mark.parametrize(
    ("name", "value", "expected"),
    [
        ("follower.max_linear_mps", 0.1, 0.1),
        ("borders.close_distance_m", 0.3, 0.3),
        ("frame_timeout_s", 2, 2.0),
        ("use_blink_codes", False, False),
        ("detector.min_value", 200.0, 200),
        ("detector.search_window_px", None, None),
        ("detector.hue_ranges", [45, 85], ((45, 85),)),
    ],
)
def test_a_changed_leaf_changes_exactly_that_field(
    name: str, value: object, expected: object
) -> None:
    base = TeachingConfig()
    cfg = rebuild_config(base, {name: value}, strict=True)
    group, _, leaf = name.rpartition(".")
    owner = getattr(cfg, group) if group else cfg
    assert getattr(owner, leaf) == expected
    before, after = _flat(base), _flat(cfg)
    assert {n for n in before if before[n] != after[n]} == {name}
    untouched = {"detector", "follower", "blink", "borders"} - {group}
    assert all(getattr(cfg, g) is getattr(base, g) for g in untouched)


def test_flatten_names_every_leaf_with_dots() -> None:
    specs = {s.name: s for s in flatten_config(Outer())}
    assert specs["inner.gain_per_s"].value == 1.5
    assert specs["inner.sizes_px"].value == [3, 5]
    assert specs["inner.limit_m"].optional
    assert specs["follower.max_linear_mps"].value == 0.25
    assert specs["blink.next_pulses"].value == 2
    assert specs["colour"].value == "red"
    assert isinstance(specs["timeout_s"].value, float)
    assert len([n for n in specs if n.startswith("follower.")]) == len(
        FollowerConfig.__dataclass_fields__
    )
    assert "inner.lookup" not in specs  # a dict is not a supported leaf
    assert "_private" not in specs


def test_flatten_skips_non_init_fields_and_prefixes() -> None:
    names = [s.name for s in flatten_config(CameraMount(), "mount.")]
    assert names == [
        "mount.x_m",
        "mount.y_m",
        "mount.z_m",
        "mount.roll_rad",
        "mount.pitch_rad",
        "mount.yaw_rad",
    ]


def test_rebuild_replaces_only_named_leaves() -> None:
    base = Outer()
    cfg = rebuild_config(
        base,
        {
            "follower.max_linear_mps": 0.1,
            "inner.sizes_px": [1, 2, 3],
            "inner.limit_m": 2.0,
            "colour": "blue",
            "timeout_s": 3,
            "unknown.name": 5,
        },
    )
    assert cfg.follower.max_linear_mps == 0.1
    assert cfg.follower.stop_distance_m == FollowerConfig().stop_distance_m
    assert cfg.inner.sizes_px == (1, 2, 3)
    assert cfg.inner.limit_m == 2.0
    assert cfg.colour is Colour.BLUE
    assert cfg.timeout_s == 3.0
    assert cfg.blink is base.blink  # untouched groups are not rebuilt
    assert rebuild_config(base, {}) is base


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"inner.gain_per_s": "fast"}, "inner.gain_per_s"),
        ({"enabled": 1}, "enabled"),
        ({"inner.window_px": True}, "inner.window_px"),
        ({"inner.window_px": 2.5}, r"inner.window_px = 2.5: not a whole number"),
        ({"inner.window_px": 0}, "window_px must be positive"),
        ({"blink.previous_pulses": 2}, "different pulse counts"),
        ({"colour": "green"}, "colour"),
        ({"name": None}, "must be set"),
        ({"inner.sizes_px": "35"}, r"inner.sizes_px = '35': not a list"),
        ({"inner.sizes_px": [1, True]}, "inner.sizes_px"),
        ({"inner.weights": [0.5, "x"]}, "inner.weights"),
        ({"inner.offset_m": [1.0]}, r"inner.offset_m = \[1.0\]: needs exactly 2 values, got 1"),
        ({"inner.ranges": [1, 2, 3]}, r"inner.ranges = \[1, 2, 3\]: 3 values do not split"),
        ({"inner.corners_m": [0.0, 1.0]}, "inner.corners_m"),
    ],
)
def test_bad_values_raise_config_error(values: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        rebuild_config(Outer(), values)


@pytest.mark.parametrize(
    ("name", "prefix", "match"),
    [
        ("nothing", "", r"'nothing' is not one of blink, colour, enabled, follower, inner, name,"),
        ("inner.nothing", "", r"'inner.nothing': 'nothing' is not one of corners_m, gain_per_s,"),
        ("inner.lookup", "", r"'lookup' is not one of"),  # not a supported leaf
        ("_private", "", r"'_private' is not one of"),
        ("inner", "", r"'inner' is a group of corners_m, gain_per_s"),
        ("timeout_s.x", "", r"'timeout_s' is a value, not a group"),
        ("inner.gain_per_s", "outer.", r"does not start with 'outer.'"),
    ],
)
def test_unknown_names_list_the_valid_names_at_that_level(
    name: str, prefix: str, match: str
) -> None:
    with pytest.raises(ConfigError, match=match):
        find_leaf(Outer(), name, prefix)
    with pytest.raises(ConfigError, match=match):
        rebuild_config(Outer(), {name: 1}, prefix, strict=True)
    assert rebuild_config(Outer(), {name: 1}, prefix) == Outer()  # not strict: ignored


def test_find_leaf_gives_the_spec_flatten_gives() -> None:
    specs = {s.name: s for s in flatten_config(TeachingConfig(), "core.")}
    leaf = find_leaf(TeachingConfig(), "core.detector.hue_ranges", "core.")
    assert leaf == specs["core.detector.hue_ranges"]
    assert (leaf.kind, leaf.item, leaf.group, leaf.length) == (tuple, int, 2, None)


def test_optional_leaves() -> None:
    specs = {s.name: s for s in flatten_config(Outer())}
    assert specs["inner.limit_m"] == ParamSpec(
        "inner.limit_m", None, float, optional=True, description=specs["inner.limit_m"].description
    )
    cfg = rebuild_config(Outer(), {"inner.limit_m": 2})
    assert cfg.inner.limit_m == 2.0
    assert isinstance(cfg.inner.limit_m, float)
    assert rebuild_config(cfg, {"inner.limit_m": None}).inner.limit_m is None
    detector = rebuild_config(DetectorConfig(), {"search_window_px": None})
    assert detector.search_window_px is None
    assert _flat(detector)["search_window_px"] is None
    with pytest.raises(ConfigError, match="search_window_px must be >= 8 or None"):
        rebuild_config(DetectorConfig(), {"search_window_px": 4})


def test_tuples_flat_fixed_and_grouped() -> None:
    specs = {s.name: s for s in flatten_config(Outer())}
    assert (specs["inner.sizes_px"].item, specs["inner.sizes_px"].length) == (int, None)
    assert specs["inner.weights"].value == []
    assert (specs["inner.offset_m"].value, specs["inner.offset_m"].length) == ([0.0, 0.5], 2)
    assert (specs["inner.ranges"].value, specs["inner.ranges"].group) == ([1, 2, 5, 9], 2)
    assert specs["inner.corners_m"].optional and specs["inner.corners_m"].group == 3
    cfg = rebuild_config(
        Outer(),
        {
            "inner.sizes_px": array.array("q", [4]),  # rclpy gives integer arrays as array('q')
            "inner.weights": (0.5, 1),
            "inner.offset_m": [1, 2],
            "inner.ranges": [],
            "inner.corners_m": [0, 0, 0, 1.5, 2.5, 0],
        },
    )
    assert cfg.inner.sizes_px == (4,)
    assert cfg.inner.weights == (0.5, 1.0)
    assert cfg.inner.offset_m == (1.0, 2.0)
    assert cfg.inner.ranges == ()
    assert cfg.inner.corners_m == ((0.0, 0.0, 0.0), (1.5, 2.5, 0.0))
    assert rebuild_config(Outer(), _flat(cfg)) == cfg


def test_hue_ranges_are_flat_pairs() -> None:
    spec = find_leaf(DetectorConfig(), "hue_ranges")
    assert spec.value == [0, 8, 168, 179]
    green = rebuild_config(DetectorConfig(), {"hue_ranges": [45, 85]})
    assert green == DetectorConfig.green()
    assert green.hue_ranges == ((45, 85),)
    with pytest.raises(ConfigError, match=r"detector.hue_ranges = \[0, 8, 168\]"):
        rebuild_config(TeachingConfig(), {"detector.hue_ranges": [0, 8, 168]})
    with pytest.raises(ConfigError, match=r"hue range \(85, 45\) must satisfy"):
        rebuild_config(TeachingConfig(), {"detector.hue_ranges": [85, 45]})


def test_enums_by_value() -> None:
    assert find_leaf(Outer(), "colour").value == "red"
    assert rebuild_config(Outer(), {"colour": "blue"}).colour is Colour.BLUE

    assert find_leaf(WithState(), "state").kind is TeachingState
    assert rebuild_config(WithState(), {"state": "record"}).state is TeachingState.RECORD
    with pytest.raises(ConfigError, match="parameter state = 'flying'"):
        rebuild_config(WithState(), {"state": "flying"})


def test_not_a_dataclass_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="Inner is a class, not a dataclass instance"):
        flatten_config(Inner)
    with pytest.raises(ConfigError, match="dict is not a dataclass instance"):
        rebuild_config({}, {})


def test_the_walk_imports_no_ros() -> None:
    code = (
        "import sys, virtual_borders.configtree, virtual_borders.evaluation.experiments\n"
        "bad = [m for m in sys.modules if m.split('.')[0] == 'rclpy'"
        " or m.startswith('virtual_borders.ros')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


@dataclass(frozen=True)
class Documented:
    """A config with a documented field, a Literal leaf and an undocumented one.

    Attributes:
        reach_m: how far the arm reaches, in metres; a long description that
            continues on a second line.
        mode: how it moves.
    """

    reach_m: float = 0.5
    mode: typing.Literal["slow", "fast"] = "slow"
    count: int = 3


def test_descriptions_come_from_the_attributes_docstring() -> None:
    specs = {s.name: s for s in flatten_config(Documented())}
    assert specs["reach_m"].description == (
        "how far the arm reaches, in metres; a long description that continues on a second line."
    )
    assert specs["mode"].description == "how it moves."
    assert "Documented.count" in specs["count"].description  # no entry: the generic text
    assert field_docs(FollowerConfig)["max_linear_mps"]


def test_literal_leaves_have_choices_and_refuse_others() -> None:
    spec = find_leaf(Documented(), "mode")
    assert (spec.kind, spec.value, spec.choices) == (str, "slow", ("slow", "fast"))
    assert rebuild_config(Documented(), {"mode": "fast"}).mode == "fast"
    with pytest.raises(ConfigError, match=r"parameter mode = 'medium': not one of slow, fast"):
        rebuild_config(Documented(), {"mode": "medium"})


@pytest.mark.parametrize(
    ("name", "unit"),
    [
        ("follower.max_linear_mps", "m/s"),
        ("reach_m", "m"),
        ("timeout_s", "s"),
        ("tremor_rad", "rad"),
        ("window_px", "px"),
        ("cost_scaling_factor", None),
    ],
)
def test_unit_of_reads_the_suffix(name: str, unit: str | None) -> None:
    assert unit_of(name) == unit
