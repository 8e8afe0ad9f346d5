"""``vborders evaluate``: the paper's experiments, reproduced in simulation."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from virtual_borders.cli.options import out_dir
from virtual_borders.errors import ConfigError

if TYPE_CHECKING:
    from virtual_borders.evaluation.experiments import Progress
    from virtual_borders.evaluation.runs import JSONValue, RunResult, RunSpec
    from virtual_borders.teaching.device_kind import DeviceKind

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``vborders evaluate single-user | multi-user | sweep``."""
    parser = subparsers.add_parser(
        "evaluate",
        help="reproduce the paper's experiments in simulation",
        description=(
            "Reproduce the paper's evaluation with simulated persons: accuracy (Jaccard index "
            "against the ground truth) and teaching time. Writes runs.csv, summary.json and "
            "plots, and prints a table like the paper's Table I. Figures are simulated."
        ),
    )
    experiments = parser.add_subparsers(title="experiments", metavar="EXPERIMENT")

    single = experiments.add_parser(
        "single-user",
        help="ten lab maps, several runs each, the trained (expert) user",
        description="The ten lab maps, RUNS runs each, expert profile, varied start poses.",
    )
    single.add_argument("--runs", type=int, default=5, help="runs per map (default 5)")
    single.add_argument(
        "--maps", nargs="+", metavar="NAME", help="only these lab maps (default all ten)"
    )
    _device_option(single)
    _common(single, "evaluation/single-user")
    single.set_defaults(handler=_single_user)

    multi = experiments.add_parser(
        "multi-user",
        help="first-time users teaching the carpet",
        description="USERS novices drawn from the profile's distribution teach the carpet once.",
    )
    multi.add_argument("--users", type=int, default=15, help="number of users (default 15)")
    multi.add_argument(
        "--novice",
        type=Path,
        metavar="FIT_JSON",
        help="draw the users from the best model of a fit-novice result (fit.json) instead "
        "of the built-in novice profile",
    )
    _device_option(multi)
    _common(multi, "evaluation/multi-user")
    multi.set_defaults(handler=_multi_user)

    fit = experiments.add_parser(
        "fit-novice",
        help="fit the novice distribution to the paper's multi-user pointer figures",
        description=(
            "Coarse coordinate search over the novice distribution's few numbers (how much "
            "farther and wider than it does a novice believes the robot sees the dot, how much "
            "nearer they believe it stops, how fast they learn better; tremor, code errors, "
            "reaction time) until the "
            "pointer's multi-user means lie within the paper's band (66.4 +- 8.3 %, "
            "112 +- 24 s). Each candidate: USERS participants, fixed seeds. Writes fit.json "
            "after every candidate; check the best with multi-user --novice OUT/fit.json. Exit "
            "status 1 when no candidate lay in the band."
        ),
    )
    fit.add_argument("--users", type=int, default=3, help="users per candidate (default 3)")
    fit.add_argument(
        "--levels",
        nargs="+",
        metavar="NAME=V1,V2",
        help="the levels to try, in this order (default: the built-in coarse grid)",
    )
    fit.add_argument(
        "--start",
        nargs="+",
        metavar="NAME=V",
        help="start the search here instead of at today's novice (the other numbers as today)",
    )
    _common(fit, "evaluation/fit-novice", seed=1)
    fit.set_defaults(handler=_fit_novice)

    sweep = experiments.add_parser(
        "sweep",
        help="accuracy and time against one parameter",
        description=(
            "Vary one parameter, the rest fixed. NAME is an alias (tremor, "
            "localisation-noise, robot-speed, close-distance) or a dotted field of the run "
            "(e.g. profile.tremor_rad, teaching.follower.max_linear_mps)."
        ),
    )
    sweep.add_argument("--parameter", required=True, metavar="NAME")
    sweep.add_argument("--values", required=True, nargs="+", type=float, metavar="V")
    sweep.add_argument("--runs", type=int, default=3, help="runs per value (default 3)")
    sweep.add_argument("--scenario", default="carpet", help="scenario (default carpet)")
    _common(sweep, "evaluation/sweep")
    sweep.set_defaults(handler=_sweep)


def _device_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--device",
        choices=("pointer", "marker", "both"),
        default="pointer",
        help="the interaction device: the laser pointer (default), the paper's marker cards, "
        "or both on the same runs (runs.csv gains a device column)",
    )


def _devices(args: argparse.Namespace) -> list[DeviceKind]:
    from virtual_borders.teaching.device_kind import DeviceKind

    choice = str(args.device)
    if choice == "both":
        return [DeviceKind.POINTER, DeviceKind.MARKER]
    return [DeviceKind(choice)]


def _common(parser: argparse.ArgumentParser, default_out: str, seed: int = 0) -> None:
    parser.add_argument("--seed", type=int, default=seed, help=f"base seed (default {seed})")
    parser.add_argument(
        "--out", type=out_dir, default=default_out, help=f"output folder (default {default_out})"
    )
    parser.add_argument(
        "--jobs", type=int, default=1, help="parallel processes for the runs (default 1)"
    )
    parser.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="run the runs as tasks on the Dask distributed scheduler at ADDRESS "
        "(tcp://host:8786; needs the 'cluster' extra here and this package on every worker)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress display")


def _execute(
    args: argparse.Namespace,
    name: str,
    specs: list[RunSpec],
    extra: dict[str, JSONValue] | None = None,
) -> int:
    from dataclasses import asdict

    from virtual_borders.evaluation.report import (
        format_table,
        summarize,
        write_runs_csv,
        write_summary_json,
    )

    if args.jobs < 1:
        raise ConfigError("--jobs must be at least 1")
    if args.cluster is not None and args.jobs != 1:
        raise ConfigError("--jobs and --cluster exclude each other (the cluster has its workers)")
    if args.cluster is None:
        from virtual_borders.warmup import ensure_warm

        ensure_warm()  # once here, before the worker processes load the kernels from disk
    started = time.perf_counter()
    results = _run_with_progress(specs, args, name)
    wall = time.perf_counter() - started
    summary = summarize(results)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_runs_csv(out / "runs.csv", results)
    devices = sorted({r.device for r in results}, key=("pointer", "marker").index)
    by_device = {d: summarize([r for r in results if r.device == d]) for d in devices}
    info: dict[str, JSONValue] = {"wall_time_s": wall, **(extra or {})}
    if devices != ["pointer"]:
        info["devices"] = {d: asdict(s) for d, s in by_device.items()}
    write_summary_json(out / "summary.json", name, summary, info)
    _plots(out, name, results, args)
    if devices == ["pointer"]:
        print(format_table([(name, summary)]))
    else:
        print(format_table([(name, by_device[d]) for d in devices], devices))
    for failed in (r for r in results if r.error):
        print(f"failed: {failed.scenario} run {failed.run}: {failed.error}", file=sys.stderr)
    print(
        f"{summary.runs} runs ({summary.completed} completed); teaching time against border "
        f"length: {summary.slope_s_per_m:.1f} s/m, R² {summary.r2:.2f}; "
        f"{summary.wall_time_per_run_s:.1f} s of wall time per run. All figures are simulated."
    )
    print(f"wrote {out}/runs.csv, {out}/summary.json and plots")
    return 0


def _plots(out: Path, name: str, results: list[RunResult], args: argparse.Namespace) -> None:
    from virtual_borders.evaluation.plots import (
        plot_accuracy_per_map,
        plot_devices,
        plot_sweep,
        plot_time_vs_length,
    )

    if name == "sweep":
        plot_sweep(out / "sweep.png", results, args.parameter, args.values)
        return
    devices = sorted({r.device for r in results})
    if len(devices) > 1:
        plot_devices(out / "devices.png", results, name)
        for device in devices:
            mine = [r for r in results if r.device == device]
            plot_accuracy_per_map(out / f"accuracy-{device}.png", mine, f"{name}, {device}")
            plot_time_vs_length(out / f"time_vs_length-{device}.png", mine, f"{name}, {device}")
        return
    plot_accuracy_per_map(out / "accuracy.png", results, name)
    plot_time_vs_length(out / "time_vs_length.png", results, name)


def _run_with_progress(
    specs: list[RunSpec], args: argparse.Namespace, name: str
) -> list[RunResult]:
    """Run the specs (local processes or the cluster): a rich progress bar on a terminal
    (runs done, failed, time left), one line per run otherwise, nothing with --quiet."""
    from virtual_borders.evaluation.experiments import run_specs

    def run(progress: Progress | None) -> list[RunResult]:
        return run_specs(specs, args.jobs, progress, cluster=args.cluster)

    if args.quiet:
        return run(None)
    failed = 0
    if not sys.stderr.isatty():

        def line(done: int, total: int, result: RunResult) -> None:
            nonlocal failed
            failed += bool(result.error)
            what = (
                f"FAILED ({result.error})"
                if result.error
                else f"Jaccard {result.jaccard:.3f}, {result.teaching_time_s:.0f} s in Record"
            )
            print(
                f"[{done}/{total}, {failed} failed] {result.scenario} run {result.run}"
                f"{'' if result.device == 'pointer' else f' ({result.device})'}: {what}",
                file=sys.stderr,
            )

        return run(line)
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.progress import Progress as Bar

    where = f"on {args.cluster}" if args.cluster else f"{args.jobs} process(es)"
    columns = (
        TextColumn(f"{name}: runs {where}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} failed"),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )
    with Bar(*columns, transient=True) as bar:
        task = bar.add_task(name, total=len(specs), failed=0)

        def update(done: int, _total: int, result: RunResult) -> None:
            nonlocal failed
            failed += bool(result.error)
            bar.update(task, completed=done, failed=failed)

        return run(update)


def _single_user(args: argparse.Namespace) -> int:
    from virtual_borders.evaluation.experiments import single_user_specs, with_devices

    specs = with_devices(single_user_specs(args.runs, args.seed, args.maps), _devices(args))
    return _execute(args, "single-user", specs)


def _multi_user(args: argparse.Namespace) -> int:
    from virtual_borders.evaluation.experiments import multi_user_specs, with_devices

    base = population = None
    extra: dict[str, JSONValue] = {}
    if args.novice is not None:
        from dataclasses import asdict

        from virtual_borders.evaluation.fit_novice import load_fit

        model = load_fit(args.novice)
        base, population = model.profile(), model.population()
        extra["novice_model"] = asdict(model)
    users = multi_user_specs(args.users, args.seed, base=base, population=population)
    return _execute(args, "multi-user", with_devices(users, _devices(args)), extra)


def _fit_novice(args: argparse.Namespace) -> int:
    from virtual_borders.evaluation.experiments import run_specs
    from virtual_borders.evaluation.fit_novice import (
        Candidate,
        NoviceModel,
        fit_novice,
        parse_levels,
        write_fit,
    )
    from virtual_borders.warmup import ensure_warm

    if args.jobs < 1:
        raise ConfigError("--jobs must be at least 1")
    levels = parse_levels(args.levels) if args.levels else None
    start = NoviceModel.current()
    for name, values in (parse_levels(args.start) if args.start else {}).items():
        start = start.with_value(name, values[0])
    start.profile()  # a start the profile refuses is an error before any run
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    ensure_warm()
    tried: list[Candidate] = []

    def report(candidate: Candidate) -> None:
        tried.append(candidate)
        write_fit(out / "fit.json", tried, args.users, args.seed)
        if not args.quiet:
            m = candidate.model
            print(
                f"[{len(tried)}] beliefs +{m.reach_excess_m:g} m, +{m.angle_excess_rad:g} rad, "
                f"stop -{m.stop_short_m:g} m, learning {m.learning_rate:g}; tremor "
                f"{m.tremor_rad:g} rad, miscount {m.miscount_rate:g}, reaction "
                f"{m.reaction_time_s:g} s: "
                f"Jaccard {100 * candidate.jaccard_mean:.1f} %, {candidate.time_mean_s:.0f} s "
                f"(z {candidate.z_jaccard:+.2f}, {candidate.z_time:+.2f})"
                f"{' IN BAND' if candidate.in_band else ''}",
                flush=True,
            )

    result = fit_novice(
        args.users,
        args.seed,
        levels,
        start,
        evaluate=lambda specs: run_specs(specs, args.jobs, cluster=args.cluster),
        on_candidate=report,
    )
    best = result.best
    print(
        f"best: Jaccard {100 * best.jaccard_mean:.1f} %, {best.time_mean_s:.0f} s on "
        f"{best.runs} users ({'inside' if best.in_band else 'OUTSIDE'} the paper's band "
        f"66.4 +- 8.3 %, 112 +- 24 s); wrote {out}/fit.json. Figures are simulated."
    )
    return 0 if best.in_band else 1


def _sweep(args: argparse.Namespace) -> int:
    from virtual_borders.evaluation.experiments import sweep_specs

    specs = sweep_specs(args.parameter, args.values, args.runs, args.seed, args.scenario)
    extra: dict[str, JSONValue] = {"parameter": args.parameter, "values": list(args.values)}
    return _execute(args, "sweep", specs, extra)
