"""The device option of the experiments: paired specs, the device column, Table I rows."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from virtual_borders.cli import main
from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.experiments import multi_user_specs, with_devices
from virtual_borders.evaluation.report import format_table, summarize, write_runs_csv
from virtual_borders.evaluation.runs import RunResult
from virtual_borders.teaching.devices import DeviceKind


def _result(device: str, jaccard: float, run: int = 0) -> RunResult:
    return RunResult(
        scenario="carpet",
        run=run,
        seed=run,
        start_index=0,
        jaccard=jaccard,
        border_length_m=6.5,
        taught_length_m=6.4,
        teaching_time_s=40.0 + run,
        total_time_s=60.0,
        borders_expected=1,
        borders_taught=1,
        completed=True,
        wall_time_s=1.0,
        device=device,
    )


def test_with_devices_pairs_every_run() -> None:
    base = multi_user_specs(3, seed=5)
    both = with_devices(base, [DeviceKind.POINTER, DeviceKind.MARKER])
    assert [s.device for s in both] == [DeviceKind.POINTER] * 3 + [DeviceKind.MARKER] * 3
    assert [(s.seed, s.profile) for s in both[:3]] == [(s.seed, s.profile) for s in both[3:]]
    with pytest.raises(ConfigError):
        with_devices(base, [])


def test_device_column_only_when_not_all_pointer(tmp_path: Path) -> None:
    write_runs_csv(tmp_path / "p.csv", [_result("pointer", 0.8)])
    with (tmp_path / "p.csv").open() as handle:
        assert "device" not in next(csv.reader(handle))
    write_runs_csv(tmp_path / "b.csv", [_result("pointer", 0.8), _result("marker", 0.7)])
    with (tmp_path / "b.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["device"] for r in rows] == ["pointer", "marker"]


def test_table_has_the_papers_four_rows() -> None:
    pointer = summarize([_result("pointer", 0.8), _result("pointer", 0.9, 1)])
    marker = summarize([_result("marker", 0.7), _result("marker", 0.6, 1)])
    table = format_table([("multi-user", pointer), ("multi-user", marker)], ["pointer", "marker"])
    assert "paper, real robot, pointer" in table and "66.4 +- 8.3" in table
    assert "paper, real robot, marker" in table and "65.2 +- 5.2" in table
    assert "this project, simulated, marker" in table and "65.0 +- 7.1" in table


@pytest.mark.slow
def test_multi_user_both_devices(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["evaluate", "multi-user", "--users", "1", "--device", "both"]
    assert main([*argv, "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "simulated, pointer" in out and "simulated, marker" in out
    with (tmp_path / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["device"] for r in rows] == ["pointer", "marker"]
    assert rows[0]["seed"] == rows[1]["seed"]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["devices"]) == {"pointer", "marker"}
    assert (tmp_path / "devices.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_multi_user_novices_hold_cards_differently_and_marker_runs_record_it() -> None:
    from virtual_borders.evaluation.runs import spec_parameters

    specs = multi_user_specs(3, seed=5)
    assert len({s.cards.swap_s for s in specs}) == 3
    (marker,) = with_devices(specs[:1], [DeviceKind.MARKER])
    assert "cards.swap_s" in spec_parameters(marker)
    assert "cards.swap_s" not in spec_parameters(specs[0])


@pytest.mark.slow
def test_single_user_both_devices_on_one_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["evaluate", "single-user", "--runs", "1", "--maps", "lab-01", "--device", "both"]
    assert main([*argv, "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "single-user" in out and "paper, real robot, marker" in out
    assert "86.6 +- 2.8" in out  # the paper's single-user marker row
    with (tmp_path / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["device"], r["scenario"]) for r in rows] == [
        ("pointer", "lab-01"),
        ("marker", "lab-01"),
    ]
    assert rows[0]["seed"] == rows[1]["seed"] and rows[0]["start_index"] == rows[1]["start_index"]
