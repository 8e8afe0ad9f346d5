"""Experiment definitions (cheap) and one CI-sized run of each experiment (a few runs)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from virtual_borders.cli import main
from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.experiments import (
    multi_user_specs,
    set_parameter,
    single_user_specs,
    sweep_specs,
)
from virtual_borders.evaluation.runs import RunSpec


def test_single_user_covers_ten_maps_with_different_starts() -> None:
    specs = single_user_specs(runs=5, seed=0)
    assert sorted({s.scenario for s in specs}) == [f"lab-{i:02d}" for i in range(1, 11)]
    assert len(specs) == 50
    assert len({(s.scenario, s.start_index) for s in specs}) == 50
    assert single_user_specs(runs=5, seed=0) == specs
    assert [s.seed for s in single_user_specs(runs=5, seed=1)] != [s.seed for s in specs]


@pytest.mark.parametrize("maps", [["lab-03"], ["lab-10", "lab-03"]])
def test_a_subset_of_maps_repeats_those_maps_runs_of_the_whole_experiment(
    maps: list[str],
) -> None:
    whole = {(s.scenario, s.run): s for s in single_user_specs(runs=2, seed=0)}
    subset = single_user_specs(runs=2, seed=0, scenarios=maps)
    assert [s.scenario for s in subset] == [m for m in maps for _ in range(2)]
    assert subset == [whole[(s.scenario, s.run)] for s in subset]


def test_multi_user_draws_distinct_novices() -> None:
    specs = multi_user_specs(users=15, seed=0)
    assert {s.scenario for s in specs} == {"carpet"}
    assert len({s.profile for s in specs}) == 15


def test_set_parameter_by_alias_and_dotted_path() -> None:
    spec = set_parameter(RunSpec(scenario="carpet"), "robot-speed", 0.15)
    assert spec.teaching.follower.max_linear_mps == 0.15
    spec = set_parameter(spec, "teaching.borders.close_distance_m", 0.3)
    assert spec.teaching.borders.close_distance_m == 0.3
    with pytest.raises(ConfigError, match="unknown parameter"):
        set_parameter(spec, "teaching.nothing", 1.0)
    with pytest.raises(ConfigError):
        set_parameter(spec, "robot-speed", -1.0)


def test_sweep_uses_the_same_seeds_for_every_value() -> None:
    specs = sweep_specs("tremor", [0.0, 0.01], runs=2)
    assert [s.seed for s in specs[:2]] == [s.seed for s in specs[2:]]
    assert [s.profile.tremor_rad for s in specs] == [0.0, 0.0, 0.01, 0.01]


@pytest.mark.parametrize(
    ("argv", "scenarios"),
    [
        (["single-user", "--maps", "lab-01", "--runs", "1"], {"lab-01"}),
        (["multi-user", "--users", "1"], {"carpet"}),
    ],
)
def test_ci_sized_experiment_writes_its_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], scenarios: set[str]
) -> None:
    assert main(["evaluate", *argv, "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "paper, real robot" in out and "simulated" in out
    with (tmp_path / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {r["scenario"] for r in rows} == scenarios
    assert all(0.0 <= float(r["jaccard"]) <= 1.0 for r in rows)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["runs"] == 1
    for name in ("accuracy.png", "time_vs_length.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_experiment_arguments_are_one_error_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "single-user", "--runs", "0", "--quiet"]) == 2
    assert capsys.readouterr().err.startswith("error:")
    assert main(["evaluate", "sweep", "--parameter", "nope", "--values", "1", "--quiet"]) == 2
