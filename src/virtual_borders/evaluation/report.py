"""Summaries, files and the paper's Table I for an experiment's runs."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.atomic import write_text_atomic
from virtual_borders.evaluation.runs import JSONValue, ParamValue, RunResult

__all__ = [
    "PAPER",
    "PAPER_MARKER",
    "PaperFigures",
    "Summary",
    "format_table",
    "summarize",
    "write_runs_csv",
    "write_summary_json",
]


@dataclass(frozen=True)
class PaperFigures:
    """Figures reported by Sprute et al. (IRC 2019), Table I and Sec. V."""

    jaccard_mean: float
    jaccard_sd: float
    time_mean_s: float
    time_sd_s: float


#: The paper's real-robot results, for the comparison table.
PAPER: dict[str, PaperFigures] = {
    "single-user": PaperFigures(0.846, 0.035, 79.0, 7.0),
    "multi-user": PaperFigures(0.664, 0.083, 112.0, 24.0),
}

#: The paper's Table I rows for the marker-based baseline (Sprute et al. 2017).
PAPER_MARKER: dict[str, PaperFigures] = {
    "single-user": PaperFigures(0.866, 0.028, 85.0, 5.0),
    "multi-user": PaperFigures(0.652, 0.052, 129.0, 23.0),
}

RUN_COLUMNS = (
    "scenario",
    "run",
    "seed",
    "start_index",
    "jaccard",
    "border_length_m",
    "taught_length_m",
    "teaching_time_s",
    "total_time_s",
    "borders_expected",
    "borders_taught",
    "polygons_not_closed",
    "not_closed_warnings",
    "area_warnings",
    "completed",
    "wall_time_s",
    "error",
)


@dataclass(frozen=True)
class Summary:
    """Mean and sample standard deviation of accuracy and time, and the time-length fit.

    ``slope_s_per_m`` and ``r2`` come from a least-squares line of teaching time against the
    ground-truth border length; NaN when the lengths do not vary. ``polygons_not_closed`` is
    the runs' total of ground-truth polygons taught as separating curves.
    """

    runs: int
    completed: int
    jaccard_mean: float
    jaccard_sd: float
    time_mean_s: float
    time_sd_s: float
    slope_s_per_m: float
    intercept_s: float
    r2: float
    wall_time_per_run_s: float
    polygons_not_closed: int = 0


def _sd(values: npt.NDArray[np.float64]) -> float:
    return float(np.std(values, ddof=1)) if values.size > 1 else 0.0


def summarize(runs: Sequence[RunResult]) -> Summary:
    """Summary statistics of ``runs``.

    The Jaccard index counts every run, finished or not (a run that taught nothing scores 0:
    that is the honest accuracy). Teaching time and its fit against the border length count
    the completed runs only, since an abandoned run has no teaching time to speak of.
    """
    if not runs:
        return Summary(0, 0, *(math.nan,) * 7, math.nan)
    jac = np.array([r.jaccard for r in runs], dtype=np.float64)
    done = [r for r in runs if r.completed] or list(runs)
    times = np.array([r.teaching_time_s for r in done], dtype=np.float64)
    lengths = np.array([r.border_length_m for r in done], dtype=np.float64)
    slope = intercept = r2 = math.nan
    if lengths.size > 1 and np.ptp(lengths) > 0:
        slope, intercept = (float(c) for c in np.polyfit(lengths, times, 1))
        residual = times - (slope * lengths + intercept)
        total = float(np.sum((times - times.mean()) ** 2))
        r2 = 1.0 - float(np.sum(residual**2)) / total if total > 0 else math.nan
    return Summary(
        runs=len(runs),
        completed=sum(r.completed for r in runs),
        jaccard_mean=float(jac.mean()),
        jaccard_sd=_sd(jac),
        time_mean_s=float(times.mean()),
        time_sd_s=_sd(times),
        slope_s_per_m=slope,
        intercept_s=intercept,
        r2=r2,
        wall_time_per_run_s=float(np.mean([r.wall_time_s for r in runs])),
        polygons_not_closed=sum(r.polygons_not_closed for r in runs),
    )


def write_runs_csv(path: Path, runs: Sequence[RunResult]) -> None:
    """One row per run: the scores, then every parameter that produced the run. When not
    every run used the laser pointer, a ``device`` column (pointer, marker) comes first."""
    parameter_names = sorted({k for r in runs for k in r.parameters})
    columns: tuple[str, ...] = RUN_COLUMNS
    if any(r.device != "pointer" for r in runs):
        columns = ("device", *RUN_COLUMNS)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*columns, *parameter_names])
    for r in runs:
        row = asdict(r)
        writer.writerow(
            [_cell(row[c]) for c in columns]
            + [_cell(r.parameters.get(p, "")) for p in parameter_names]
        )
    write_text_atomic(path, buffer.getvalue())


def _cell(value: ParamValue | object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def write_summary_json(
    path: Path,
    experiment: str,
    summary: Summary,
    extra: Mapping[str, JSONValue] | None = None,
) -> None:
    """``summary.json``: the summary's fields, the paper's figures and anything extra."""
    fields: dict[str, JSONValue] = dict(asdict(summary))
    payload: dict[str, JSONValue] = {"experiment": experiment, "simulated": True, **fields}
    if experiment in PAPER:
        payload["paper"] = asdict(PAPER[experiment])
    if extra:
        payload.update(extra)
    text = json.dumps(payload, indent=2, allow_nan=True).replace("NaN", "null")
    write_text_atomic(path, text + "\n")


def format_table(rows: Sequence[tuple[str, Summary]], devices: Sequence[str] | None = None) -> str:
    """The paper's Table I layout with this project's simulated figures beside the paper's.

    With ``devices`` (one per row: ``pointer`` or ``marker``) the source column names the
    device and each row is followed by the paper's row for that device."""
    width = 34 if devices is not None else 22
    header = (
        f"{'experiment':<14} {'source':<{width}} {'Jaccard index (%)':>18} "
        f"{'teaching time (s)':>18}"
    )
    lines = [header, "-" * len(header)]
    for i, (name, summary) in enumerate(rows):
        device = devices[i] if devices is not None else None
        ours = "this project, simulated" + (f", {device}" if device else "")
        lines.append(
            f"{name:<14} {ours:<{width}} "
            f"{_pm(100 * summary.jaccard_mean, 100 * summary.jaccard_sd):>18} "
            f"{_pm(summary.time_mean_s, summary.time_sd_s, 0):>18}"
        )
        table = PAPER_MARKER if device == "marker" else PAPER
        if name in table:
            p = table[name]
            theirs = "paper, real robot" + (f", {device}" if device else "")
            lines.append(
                f"{'':<14} {theirs:<{width}} "
                f"{_pm(100 * p.jaccard_mean, 100 * p.jaccard_sd):>18} "
                f"{_pm(p.time_mean_s, p.time_sd_s, 0):>18}"
            )
    return "\n".join(lines)


def _pm(mean: float, sd: float, digits: int = 1) -> str:
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.{digits}f} +- {sd:.{digits}f}"
