"""``vborders plan``: text and JSON output, path.csv and plan.png, borders, exit statuses."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from PIL import Image

from tests.navigation.nav_cases import (
    DEPOT_YAML,
    GOAL,
    INSIDE_CARPET,
    START,
    carpet,
    depot,
    ring_grid,
)
from virtual_borders.borders import save_borders
from virtual_borders.cli import main
from virtual_borders.maps.io import save_map

PLAN = ["plan", "--map", str(DEPOT_YAML)]
FROM_TO = ["--from", str(START[0]), str(START[1]), "--to", str(GOAL[0]), str(GOAL[1])]


@pytest.fixture
def carpet_file(tmp_path: Path) -> Path:
    path = tmp_path / "borders.geojson"
    save_borders(path, [carpet()], depot())
    return path


def test_plan_prints_length_and_cost(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*PLAN, *FROM_TO]) == 0
    out = capsys.readouterr().out
    assert "length 10.000 m, cost 10.000" in out


def test_plan_json_has_the_documented_fields(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*PLAN, *FROM_TO, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["found"] is True and doc["left_keep_off"] is False
    assert doc["length_m"] == pytest.approx(10.0) and doc["cost"] == pytest.approx(10.0)
    assert "without_borders" not in doc


def test_plan_out_writes_path_csv_and_png(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert main([*PLAN, *FROM_TO, "--out", str(out)]) == 0
    with (out / "path.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["x", "y"]
    assert len(rows) == 202
    assert [float(v) for v in rows[1]] == pytest.approx([2.025, 7.525])
    assert [float(v) for v in rows[-1]] == pytest.approx([12.025, 7.525])
    with Image.open(out / "plan.png") as img:
        assert img.format == "PNG" and img.width > 400
    assert "wrote" in capsys.readouterr().out


def test_plan_with_borders_compares_prior_and_posterior(
    tmp_path: Path, carpet_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    args = [*PLAN, *FROM_TO, "--borders", str(carpet_file), "--json", "--out", str(out)]
    assert main(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["found"] is True and doc["length_m"] == pytest.approx(11.74, abs=0.05)
    assert doc["without_borders"]["length_m"] == pytest.approx(10.0)
    with Image.open(out / "plan.png") as two:
        assert main([*PLAN, *FROM_TO, "--out", str(tmp_path / "one")]) == 0
        with Image.open(tmp_path / "one" / "plan.png") as one:
            assert two.width > 1.8 * one.width  # the two panels, without / with


def test_plan_text_with_borders_reports_the_detour(
    carpet_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*PLAN, *FROM_TO, "--borders", str(carpet_file)]) == 0
    out = capsys.readouterr().out
    assert "with virtual borders: length 11.74" in out
    assert "without virtual borders: length 10.000 m" in out
    assert "detour: +1.74" in out


def test_start_inside_keep_off_leaves(
    carpet_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    start = ["--from", str(INSIDE_CARPET[0]), str(INSIDE_CARPET[1])]
    goal = ["--to", str(GOAL[0]), str(GOAL[1])]
    assert main([*PLAN, *start, *goal, "--borders", str(carpet_file), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["found"] is True and doc["left_keep_off"] is True
    assert doc["without_borders"]["left_keep_off"] is False


def test_goal_in_keep_off_is_an_error(
    carpet_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    goal = ["--to", str(INSIDE_CARPET[0]), str(INSIDE_CARPET[1])]
    args = [*PLAN, "--from", "2", "7.5", *goal, "--borders", str(carpet_file)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "keep-off" in err and "Traceback" not in err


def test_no_path_exits_1_with_a_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    save_map(ring_grid(), tmp_path / "ring.yaml")
    args = [
        "plan",
        "--map",
        str(tmp_path / "ring.yaml"),
        "--from",
        "0.4",
        "0.4",
        "--to",
        "1.5",
        "1.5",
    ]
    assert main([*args, "--json", "--out", str(tmp_path / "o")]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["found"] is False and doc["length_m"] is None and "no path" in doc["reason"]
    assert (tmp_path / "o" / "path.csv").read_text() == "x,y\n"
    assert main(args) == 1
    assert "no path" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--from", "-5", "1", "--to", "12", "7.5"], "outside the map"),
        ([*FROM_TO, "--robot-radius", "-1"], "robot_radius_m"),
        ([*FROM_TO, "--borders", "/nonexistent/b.geojson"], "b.geojson"),
    ],
)
def test_bad_input_is_one_error_line(
    extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*PLAN, *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and message in err and err.count("\n") == 1


def test_missing_map_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--map", str(tmp_path / "no.yaml"), *FROM_TO]) == 2
    assert capsys.readouterr().err.startswith("error:")


def test_help_explains_outputs(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "path.csv" in out and "plan.png" in out and "--borders" in out and "Exit status" in out


@pytest.mark.parametrize(
    "flags",
    [
        ["--robot-radius", "0.3", "--cost-scaling", "3", "--unknown", "free"],
        ["--robot-radius-m", "0.3", "--cost-scaling-factor", "3", "--unknown-is", "free"],
    ],
    ids=["older flags", "generated flags"],
)
def test_config_options_old_and_generated_names_agree(flags: list[str]) -> None:
    from virtual_borders.cli.app import build_parser
    from virtual_borders.cli.plan_cmd import _configs
    from virtual_borders.navigation import CostmapConfig, PlannerConfig

    args = build_parser(only="plan").parse_args([*PLAN, *FROM_TO, *flags, "--cost-weight", "1"])
    costmap, planner = _configs(args)
    assert costmap == CostmapConfig(robot_radius_m=0.3, cost_scaling_factor=3.0, unknown_is="free")
    assert planner == PlannerConfig(cost_weight=1.0)
    defaults = build_parser(only="plan").parse_args([*PLAN, *FROM_TO])
    assert _configs(defaults) == (CostmapConfig(), PlannerConfig())


def test_config_options_help_shows_the_dataclass_defaults(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from virtual_borders.navigation import CostmapConfig, PlannerConfig

    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"(default {CostmapConfig().robot_radius_m} m)" in text
    assert f"(default {PlannerConfig().cost_weight})" in text
    assert "--unknown-is {lethal,free,no_information}" in text
    assert "inscribed radius of the robot in metres" in text


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--robot-radius-m", "-1"], "robot_radius_m must be a finite number >= 0"),
        (["--robot-radius-m", "nan"], "not a number: 'nan'"),
        (["--lethal-threshold", "0"], "lethal_threshold must be an integer in 1..100"),
    ],
)
def test_bad_config_option_values_are_one_error_line(
    capsys: pytest.CaptureFixture[str], flags: list[str], message: str
) -> None:
    try:
        status = main([*PLAN, *FROM_TO, *flags])
    except SystemExit as stop:
        status = int(str(stop.code))
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
