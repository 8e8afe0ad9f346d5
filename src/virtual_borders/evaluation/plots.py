"""The paper's evaluation figures as PNG (matplotlib, Agg backend, no screen needed)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from virtual_borders.atomic import write_bytes_atomic
from virtual_borders.evaluation.report import PAPER, PAPER_MARKER, summarize
from virtual_borders.evaluation.runs import RunResult

__all__ = ["plot_accuracy_per_map", "plot_devices", "plot_sweep", "plot_time_vs_length"]

_NOTE = "simulated person and robot"


def _save(fig: Figure, path: Path) -> None:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    write_bytes_atomic(path, buffer.getvalue())


def plot_accuracy_per_map(path: Path, runs: Sequence[RunResult], title: str) -> None:
    """Jaccard index per scenario: each run as a dot, mean and sd as a bar (paper, left)."""
    names = sorted({r.scenario for r in runs})
    fig, ax = plt.subplots(figsize=(max(4.0, 0.7 * len(names) + 2), 3.6))
    for i, name in enumerate(names):
        values = np.array([100 * r.jaccard for r in runs if r.scenario == name])
        ax.bar(i, values.mean(), color="#9ecae1", edgecolor="#3182bd", width=0.6)
        ax.errorbar(
            i,
            values.mean(),
            yerr=values.std(ddof=1) if values.size > 1 else 0,
            color="#08519c",
            capsize=4,
        )
        ax.scatter(np.full(values.size, i), values, color="#08306b", s=12, zorder=3)
    mean = 100 * summarize(runs).jaccard_mean
    ax.axhline(mean, color="#de2d26", linestyle="--", linewidth=1, label=f"mean {mean:.1f} %")
    ax.set_xticks(range(len(names)), names, rotation=45 if len(names) > 3 else 0, ha="right")
    ax.set_ylim(0, 100)
    ax.set_ylabel("Jaccard index (%)")
    ax.set_title(f"{title}: accuracy per map ({_NOTE})", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    _save(fig, path)


def plot_time_vs_length(path: Path, runs: Sequence[RunResult], title: str) -> None:
    """Teaching time in Record against border length, with the fitted line and R² (right)."""
    summary = summarize(runs)
    done = [r for r in runs if r.completed] or list(runs)
    lengths = np.array([r.border_length_m for r in done])
    times = np.array([r.teaching_time_s for r in done])
    fig, ax = plt.subplots(figsize=(4.8, 3.6))
    ax.scatter(lengths, times, color="#08519c", s=16, label=f"completed runs ({len(done)})")
    if np.isfinite(summary.slope_s_per_m):
        xs = np.linspace(0, lengths.max() * 1.05, 50)
        ax.plot(
            xs,
            summary.slope_s_per_m * xs + summary.intercept_s,
            color="#de2d26",
            label=f"{summary.slope_s_per_m:.1f} s/m, R² = {summary.r2:.2f}",
        )
    ax.set_xlabel("border length (m)")
    ax.set_ylabel("teaching time in Record (s)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_title(f"{title}: teaching time ({_NOTE})", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    _save(fig, path)


def plot_sweep(
    path: Path, runs: Sequence[RunResult], parameter: str, values: Sequence[float]
) -> None:
    """Accuracy and teaching time against one parameter: mean with a +- sd band."""
    per_value = len(runs) // max(1, len(values))
    groups = [runs[i * per_value : (i + 1) * per_value] for i in range(len(values))]
    xs = np.asarray(values, dtype=float)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.4, 3.4))
    for ax, label, per_run in (
        (ax1, "Jaccard index (%)", [[100.0 * r.jaccard for r in g] for g in groups]),
        (ax2, "teaching time (s)", [[r.teaching_time_s for r in g] for g in groups]),
    ):
        data = [np.array(values, dtype=np.float64) for values in per_run]
        mean = np.array([d.mean() for d in data])
        sd = np.array([d.std(ddof=1) if d.size > 1 else 0.0 for d in data])
        ax.plot(xs, mean, marker="o", color="#08519c")
        ax.fill_between(xs, mean - sd, mean + sd, color="#9ecae1", alpha=0.6)
        ax.set_xlabel(parameter)
        ax.set_ylabel(label)
    ax1.set_ylim(0, 100)
    fig.suptitle(f"sweep of {parameter} ({_NOTE})", fontsize=9)
    _save(fig, path)


def plot_devices(path: Path, runs: Sequence[RunResult], title: str) -> None:
    """Accuracy and teaching time per device (pointer, marker), simulated beside the paper's
    rows for ``title`` (``single-user`` / ``multi-user``): mean bars with sd whiskers."""
    devices = [d for d in ("pointer", "marker") if any(r.device == d for r in runs)]
    papers = {"pointer": PAPER.get(title), "marker": PAPER_MARKER.get(title)}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.4, 3.4))
    for i, device in enumerate(devices):
        summary = summarize([r for r in runs if r.device == device])
        paper = papers[device]
        for ax, ours, ours_sd, theirs, theirs_sd in (
            (
                ax1,
                100 * summary.jaccard_mean,
                100 * summary.jaccard_sd,
                None if paper is None else 100 * paper.jaccard_mean,
                None if paper is None else 100 * paper.jaccard_sd,
            ),
            (
                ax2,
                summary.time_mean_s,
                summary.time_sd_s,
                None if paper is None else paper.time_mean_s,
                None if paper is None else paper.time_sd_s,
            ),
        ):
            label = "simulated" if i == 0 else None
            ax.bar(3 * i, ours, yerr=ours_sd, color="#9ecae1", edgecolor="#3182bd", label=label)
            if theirs is not None:
                label = "paper, real robot" if i == 0 else None
                ax.bar(3 * i + 1, theirs, yerr=theirs_sd, color="#fdae6b", label=label)
    for ax, ylabel in ((ax1, "Jaccard index (%)"), (ax2, "teaching time in Record (s)")):
        ax.set_xticks([3 * i + 0.5 for i in range(len(devices))], devices)
        ax.set_ylabel(ylabel)
        ax.legend(loc="lower right", fontsize=8)
    ax1.set_ylim(0, 100)
    fig.suptitle(f"{title}: pointer and marker ({_NOTE})", fontsize=9)
    _save(fig, path)
