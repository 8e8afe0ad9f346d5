"""``vborders ros ...``: help, bad arguments and bad parameters give one error line, exit 2."""

from __future__ import annotations

import pytest

from virtual_borders.cli import main

pytestmark = pytest.mark.ros


def test_ros_help_lists_both_commands(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ros"]) == 2
    out = capsys.readouterr().out
    assert "teach" in out
    assert "sim" in out


@pytest.mark.parametrize(
    ("command", "words"),
    [
        ("teach", ("keepout_filter_mask", "--borders-file", "NAME:=VALUE", "ROS_DOMAIN_ID")),
        ("sim", ("--scenario", "--speed", "cmd_vel", "--exit-when-done")),
    ],
)
def test_sub_command_help(
    command: str, words: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as info:
        main(["ros", command, "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for word in words:
        assert word in out


def test_bad_sim_speed_is_one_error_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ros", "sim", "--speed", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("error: speed must lie in (0, 20]")


@pytest.mark.parametrize(
    ("param", "words"),
    [
        ("follower.max_linear_mps:=fast", ("follower.max_linear_mps",)),
        ("detector.hue_ranges:=[0, 8, 168]", ("detector.hue_ranges", "groups of 2")),
    ],
)
def test_bad_parameter_type_is_one_error_line(
    capsys: pytest.CaptureFixture[str], ros_env: dict[str, str], param: str, words: tuple[str, ...]
) -> None:
    assert main(["ros", "teach", "-p", param]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert len(err) == 1
    for word in words:
        assert word in err[0]


def test_bad_config_value_is_one_error_line(
    capsys: pytest.CaptureFixture[str], ros_env: dict[str, str]
) -> None:
    assert main(["ros", "teach", "-p", "frame_timeout_s:=-1.0"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert err == ["error: frame_timeout_s must be positive"]
