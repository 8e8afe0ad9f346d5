"""Runs on a Dask distributed cluster (an in-process LocalCluster on loopback) give the same
runs.csv as local processes; a failed run or a dead worker is retried once, then recorded."""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from virtual_borders.cli import main
from virtual_borders.evaluation import cluster as cluster_module
from virtual_borders.evaluation.cluster import ATTEMPTS, failed_result
from virtual_borders.evaluation.experiments import run_specs, single_user_specs
from virtual_borders.evaluation.report import write_runs_csv
from virtual_borders.evaluation.runs import RunResult, RunSpec, spec_parameters

distributed = pytest.importorskip("distributed")

WALL_COLUMNS = {"wall_time_s"}
TRIES_ENV = "VBORDERS_TEST_TRIES_DIR"


def fake_run(spec: RunSpec) -> RunResult:
    """A stand-in for a teaching run: its numbers are a function of the spec alone."""
    return RunResult(
        scenario=spec.scenario,
        run=spec.run,
        seed=spec.seed,
        start_index=spec.start_index,
        jaccard=(spec.seed % 997) / 997,
        border_length_m=1.0 + spec.start_index,
        taught_length_m=0.5 + spec.run,
        teaching_time_s=float(spec.seed % 61),
        total_time_s=100.0,
        borders_expected=1,
        borders_taught=1,
        completed=True,
        wall_time_s=float(os.getpid() % 7),  # differs between workers: not compared
        parameters=spec_parameters(spec),
    )


def _tries(spec: RunSpec) -> int:
    """Count this try of ``spec`` in a file (shared by threads and processes)."""
    marker = Path(os.environ[TRIES_ENV]) / f"{spec.seed}"
    with marker.open("a") as handle:
        handle.write("x")
    return len(marker.read_text())


def flaky_run(spec: RunSpec) -> RunResult:
    """Fails on its first try of run 1 and on every try of run 2."""
    tries = _tries(spec)
    if spec.run == 2 or (spec.run == 1 and tries == 1):
        raise RuntimeError(f"simulated failure of run {spec.run}, try {tries}")
    return fake_run(spec)


def dying_run(spec: RunSpec) -> RunResult:
    """Kills its worker process on the first try of run 0."""
    if spec.run == 0 and _tries(spec) == 1:
        os._exit(3)
    return fake_run(spec)


def _specs(n: int = 6) -> list[RunSpec]:
    base = single_user_specs(1, seed=5, scenarios=["lab-01"])[0]
    return [replace(base, run=i, seed=1000 + 17 * i, start_index=i % 3) for i in range(n)]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return [
            {k: v for k, v in row.items() if k not in WALL_COLUMNS}
            for row in csv.DictReader(handle)
        ]


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    with (
        distributed.LocalCluster(
            n_workers=2,
            processes=False,
            threads_per_worker=1,
            protocol="tcp://",
            host="127.0.0.1",
            dashboard_address=None,
        ) as local,
    ):
        yield str(local.scheduler_address)


@pytest.fixture
def tries_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "tries"
    folder.mkdir()
    monkeypatch.setenv(TRIES_ENV, str(folder))
    return folder


def test_cluster_runs_csv_equals_the_local_one_row_for_row(cluster: str, tmp_path: Path) -> None:
    specs = _specs()
    seen: list[int] = []
    on_cluster = run_specs(
        specs, cluster=cluster, run=fake_run, progress=lambda d, t, r: seen.append(d)
    )
    local = run_specs(specs, jobs=2, run=fake_run)
    write_runs_csv(tmp_path / "cluster.csv", on_cluster)
    write_runs_csv(tmp_path / "local.csv", local)
    assert _rows(tmp_path / "cluster.csv") == _rows(tmp_path / "local.csv")
    assert [r.run for r in on_cluster] == list(range(len(specs)))  # in spec order
    assert seen == list(range(1, len(specs) + 1))


@pytest.mark.parametrize("where", ["cluster", "local-1", "local-2"])
def test_a_failed_run_is_retried_once_then_recorded_as_failed(
    cluster: str, tries_dir: Path, where: str
) -> None:
    specs = _specs(4)
    if where == "cluster":
        results = run_specs(specs, cluster=cluster, run=flaky_run)
    else:
        results = run_specs(specs, jobs=int(where[-1]), run=flaky_run)
    assert [r.run for r in results] == [0, 1, 2, 3]  # nothing dropped
    assert [r.error == "" for r in results] == [True, True, False, True]
    assert results[1] == replace(fake_run(specs[1]), wall_time_s=results[1].wall_time_s)
    failed = results[2]
    assert failed == failed_result(specs[2], failed.error)
    assert failed.error == "RuntimeError: simulated failure of run 2, try 2"
    assert not failed.completed and failed.jaccard == 0.0 and failed.borders_taught == 0
    assert failed.borders_expected == 1 and failed.border_length_m > 0
    tries = {int(p.name): len(p.read_text()) for p in tries_dir.iterdir()}
    assert tries == {specs[0].seed: 1, specs[1].seed: 2, specs[2].seed: ATTEMPTS, specs[3].seed: 1}


def test_a_failed_run_is_a_row_of_runs_csv(tmp_path: Path) -> None:
    spec = _specs(1)[0]
    write_runs_csv(tmp_path / "runs.csv", [fake_run(spec), failed_result(spec, "Boom: x")])
    rows = _rows(tmp_path / "runs.csv")
    assert [r["error"] for r in rows] == ["", "Boom: x"]
    assert [r["completed"] for r in rows] == ["True", "False"]


@pytest.mark.slow  # starts two worker processes: 15-40 s on a busy 2-core machine
def test_a_dead_worker_is_retried(tries_dir: Path) -> None:
    with distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
    ) as local:
        results = run_specs(_specs(3), cluster=str(local.scheduler_address), run=dying_run)
    assert [r.error for r in results] == ["", "", ""]
    assert [r.run for r in results] == [0, 1, 2]


def test_an_unreachable_scheduler_is_one_error_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT_S", 1.0)
    assert (
        main(
            [
                "evaluate",
                "single-user",
                "--runs",
                "1",
                "--maps",
                "lab-01",
                "--quiet",
                "--cluster",
                "tcp://127.0.0.1:9",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err


def test_jobs_and_cluster_exclude_each_other(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["evaluate", "single-user", "--runs", "1", "--jobs", "2", "--cluster", "tcp://x:1"]
    assert main(argv) == 2
    assert "--jobs and --cluster exclude each other" in capsys.readouterr().err


def _table(out: str) -> str:
    """The printed Table (the lines before the wall-time sentence)."""
    return re.split(r"\n\d+ runs", out, maxsplit=1)[0]


@pytest.mark.slow
def test_evaluate_on_the_cluster_prints_the_same_table_as_jobs_2(
    cluster: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["evaluate", "single-user", "--runs", "1", "--maps", "lab-01", "--quiet"]
    assert main([*argv, "--jobs", "2", "--out", str(tmp_path / "local")]) == 0
    local = capsys.readouterr().out
    assert main([*argv, "--cluster", cluster, "--out", str(tmp_path / "cluster")]) == 0
    remote = capsys.readouterr().out
    assert _table(remote) == _table(local) and "Jaccard" in _table(local)
    assert _rows(tmp_path / "cluster" / "runs.csv") == _rows(tmp_path / "local" / "runs.csv")
