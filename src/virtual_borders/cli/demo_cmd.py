"""``vborders demo``: a whole simulated teaching session, start to finish."""

from __future__ import annotations

import argparse
import json
import sys

from virtual_borders.cli.options import out_dir

__all__ = ["register"]

DEFAULT_SCENARIO = "demo"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``vborders demo``."""
    parser = subparsers.add_parser(
        "demo",
        help="a simulated person teaches borders with a laser pointer (no hardware)",
        description=(
            "Run a whole teaching session in the simulator: a person guides the robot with a "
            "laser pointer and blink codes; frames are rendered, the spot is detected, the "
            "robot follows it and records its path. Writes the posterior map, the Nav2 "
            "keep-out mask, borders.geojson, teaching.png and navigation.png, and prints a "
            "summary. The default scenario holds a carpet (closed polygon) and a separating "
            "curve in the paper's lab."
        ),
    )
    parser.add_argument(
        "--scenario",
        default=DEFAULT_SCENARIO,
        help=f"scenario name ('vborders sim scenarios'; default {DEFAULT_SCENARIO})",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulation (default 0)")
    parser.add_argument(
        "--out", type=out_dir, default="demo-output", help="output folder (default demo-output)"
    )
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.set_defaults(handler=_demo)


def _demo(args: argparse.Namespace) -> int:
    from virtual_borders.evaluation.demo import run_demo
    from virtual_borders.sim import load_scenario
    from virtual_borders.teaching import TeachingLog
    from virtual_borders.warmup import ensure_warm

    scenario = load_scenario(args.scenario)  # fail early, before any work, on a bad name
    ensure_warm()  # a first compile of the kernels is announced, not a silent pause
    show = not args.json and sys.stderr.isatty()
    if show:
        from rich.progress import BarColumn, Progress, TextColumn

        with Progress(
            TextColumn("[bold]teaching[/bold] {task.description}"),
            BarColumn(),
            TextColumn("{task.fields[state]}"),
            transient=True,
        ) as bar:
            task = bar.add_task(scenario.name, total=None, state="")

            def on_frame(log: TeachingLog) -> None:
                if log.states and len(log.states) % 15 == 0:
                    state, t = log.states[-1].value, log.times_s[-1]
                    bar.update(task, state=f"{state:<9} t={t:6.1f} s (simulated)")

            result = run_demo(args.scenario, args.seed, args.out, on_frame)
    else:
        if not args.json:
            print(f"teaching {scenario.name} in simulation ...", file=sys.stderr)
        result = run_demo(args.scenario, args.seed, args.out)
    if args.json:
        print(json.dumps(result.as_json()))
        return 0
    _print_summary(result)
    return 0


def _print_summary(result: object) -> None:
    from virtual_borders.evaluation.demo import DemoResult

    assert isinstance(result, DemoResult)
    print(f"scenario {result.scenario} (simulated person, robot and camera)")
    print("state changes (time, state, LED, beep):")
    for t, state, led, beep in result.events:
        print(f"  {t:7.1f} s  {state:<9} LED {led:<6} beep {beep or '-'}")
    print("borders taught:")
    if not result.borders:
        print("  none")
    for b in result.borders:
        print(
            f"  {b.kind:<10} {b.length_m:5.2f} m  {b.teaching_time_s:5.1f} s in Record  "
            f"keep-off {b.keep_off_area_m2:5.2f} m²  Jaccard {100 * b.jaccard:5.1f} %"
        )
    print(f"overall Jaccard index against the ground truth: {100 * result.jaccard:.1f} %")
    print(
        f"navigation to one goal: {result.plan_before_m:.2f} m before, "
        f"{result.plan_after_m:.2f} m after teaching"
    )
    if not result.completed:
        print("note: the simulated person did not finish within the time limit")
    out = {p.parent for p in result.files.values()}
    print("wrote " + ", ".join(sorted(p.name for p in result.files.values())) + f" in {out.pop()}")
