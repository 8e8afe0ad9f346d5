"""Summaries, the runs file and Table I, on runs with known figures."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from virtual_borders.evaluation.report import (
    format_table,
    summarize,
    write_runs_csv,
    write_summary_json,
)
from virtual_borders.evaluation.runs import RunResult


def run(jaccard: float, length: float, time_s: float, scenario: str = "lab-01") -> RunResult:
    return RunResult(
        scenario=scenario,
        run=0,
        seed=1,
        start_index=0,
        jaccard=jaccard,
        border_length_m=length,
        taught_length_m=length,
        teaching_time_s=time_s,
        total_time_s=time_s + 20,
        borders_expected=1,
        borders_taught=1,
        completed=True,
        wall_time_s=2.0,
        parameters={"profile.tremor_rad": 0.004},
    )


def test_summary_of_known_runs() -> None:
    runs = [run(0.8, 2.0, 10.0), run(0.9, 4.0, 20.0), run(0.85, 6.0, 30.0)]
    s = summarize(runs)
    assert s.jaccard_mean == pytest.approx(0.85)
    assert s.jaccard_sd == pytest.approx(0.05)
    assert s.time_mean_s == pytest.approx(20.0)
    assert s.time_sd_s == pytest.approx(10.0)
    assert s.slope_s_per_m == pytest.approx(5.0)
    assert s.intercept_s == pytest.approx(0.0, abs=1e-9)
    assert s.r2 == pytest.approx(1.0)


def test_summary_without_length_spread_has_no_fit() -> None:
    s = summarize([run(0.8, 2.0, 10.0), run(0.7, 2.0, 12.0)])
    assert math.isnan(s.slope_s_per_m) and math.isnan(s.r2)
    assert summarize([]).runs == 0


def test_runs_csv_and_summary_json(tmp_path: Path) -> None:
    runs = [run(0.8, 2.0, 10.0), run(0.9, 4.0, 20.0, "lab-02")]
    write_runs_csv(tmp_path / "runs.csv", runs)
    with (tmp_path / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["scenario"] for r in rows] == ["lab-01", "lab-02"]
    assert {"run", "jaccard", "border_length_m", "teaching_time_s", "profile.tremor_rad"} <= set(
        rows[0]
    )
    assert float(rows[1]["jaccard"]) == pytest.approx(0.9)
    assert [r["polygons_not_closed"] for r in rows] == ["0", "0"]
    assert [r["not_closed_warnings"] for r in rows] == ["0", "0"]
    write_summary_json(tmp_path / "summary.json", "single-user", summarize(runs))
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("jaccard_mean", "jaccard_sd", "time_mean_s", "time_sd_s", "slope_s_per_m", "r2"):
        assert key in summary
    assert summary["simulated"] is True
    assert summary["paper"]["jaccard_mean"] == pytest.approx(0.846)


def test_table_puts_the_paper_beside_the_simulation() -> None:
    table = format_table([("single-user", summarize([run(0.8, 2.0, 10.0), run(0.9, 4.0, 20.0)]))])
    assert "85.0 +- 7.1" in table
    assert "84.6 +- 3.5" in table
    assert "simulated" in table


def test_abandoned_runs_count_for_accuracy_but_not_for_time() -> None:
    abandoned = run(0.0, 8.0, 0.0)
    abandoned = RunResult(**{**abandoned.__dict__, "completed": False})
    s = summarize([run(0.8, 2.0, 10.0), run(0.9, 4.0, 20.0), abandoned])
    assert s.jaccard_mean == pytest.approx(1.7 / 3)
    assert s.time_mean_s == pytest.approx(15.0)
    assert s.slope_s_per_m == pytest.approx(5.0)
    assert s.completed == 2


def test_polygons_not_closed_are_a_column_and_summed(tmp_path: Path) -> None:
    open_one = RunResult(**{**run(0.5, 4.0, 20.0).__dict__, "polygons_not_closed": 2})
    warned = RunResult(**{**run(0.7, 4.0, 20.0).__dict__, "not_closed_warnings": 1})
    large = RunResult(**{**run(0.9, 4.0, 20.0).__dict__, "area_warnings": 2})
    write_runs_csv(tmp_path / "runs.csv", [open_one, warned, large])
    with (tmp_path / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["polygons_not_closed"] for r in rows] == ["2", "0", "0"]
    assert [r["not_closed_warnings"] for r in rows] == ["0", "1", "0"]
    assert [r["area_warnings"] for r in rows] == ["0", "0", "2"]
    assert summarize([open_one, warned, run(0.9, 4.0, 20.0)]).polygons_not_closed == 2
