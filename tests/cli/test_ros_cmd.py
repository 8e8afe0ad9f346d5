"""``vborders ros sim``'s options come from :class:`SimNodeConfig` (issue 16: no defaults
repeated by hand), and registering them does not load the ROS 2 wheels."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import pytest

from virtual_borders.cli.app import build_parser
from virtual_borders.cli.options import config_from_args
from virtual_borders.errors import ConfigError
from virtual_borders.ros.sim_config import SimNodeConfig
from virtual_borders.teaching.device_kind import DeviceKind


def _config(*argv: str) -> SimNodeConfig:
    args = build_parser(only="ros").parse_args(["ros", "sim", *argv])
    return config_from_args(args, "sim", SimNodeConfig(realistic=not args.ideal))


def test_no_options_give_the_dataclass_defaults() -> None:
    assert _config() == SimNodeConfig()


def test_each_option_sets_its_field() -> None:
    got = _config(
        "--scenario", "lab-01", "--seed", "3", "--profile", "novice", "--start-index", "2",
        "--max-duration-s", "90", "--camera-rate-hz", "30", "--exit-when-done",
    )  # fmt: skip
    want = replace(
        SimNodeConfig(),
        scenario="lab-01",
        seed=3,
        profile="novice",
        start_index=2,
        max_duration_s=90.0,
        camera_rate_hz=30.0,
        exit_when_done=True,
    )
    assert got == want


def test_device_is_chosen_by_its_value_and_a_bad_one_is_refused(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert _config("--device", "marker").device is DeviceKind.MARKER
    assert _config().device is DeviceKind.POINTER
    with pytest.raises(SystemExit):
        _config("--device", "pen")
    assert "invalid choice: 'pen'" in capsys.readouterr().err


def test_ideal_is_the_opposite_of_realistic_and_allows_another_speed() -> None:
    assert _config("--ideal", "--speed", "2") == SimNodeConfig(realistic=False, speed=2.0)
    with pytest.raises(ConfigError, match="--speed needs --ideal"):
        _config("--speed", "2")


def test_the_help_shows_the_dataclass_defaults() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "virtual_borders.cli", "ros", "sim", "--help"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert f"(default {SimNodeConfig().max_duration_s} s)" in out
    assert f"(default {SimNodeConfig().camera_rate_hz} Hz)" in out
    assert "(default carpet)" in out


def test_registering_ros_does_not_import_rclpy() -> None:
    code = (
        "import sys; from virtual_borders.cli.app import build_parser; "
        "build_parser(only='ros'); print('rclpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
