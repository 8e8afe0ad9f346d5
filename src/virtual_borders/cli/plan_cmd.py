"""``vborders plan``: a global plan on a map, with and without virtual borders.

Exit status: 0 when a path is found, 1 when the goal cannot be reached (the reason is
printed), 2 for bad input (an unreadable map or borders file, a point outside the map, a goal
in a keep-off area or an obstacle).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

from virtual_borders.cli.options import add_config_options, config_from_args, out_dir
from virtual_borders.navigation.costmap import CostmapConfig
from virtual_borders.navigation.planner import PlannerConfig

if TYPE_CHECKING:
    from virtual_borders.borders import Border
    from virtual_borders.navigation import Costmap, Outline, PlanPanel, PlanResult

__all__ = ["register", "run_plan"]

EXIT_OK = 0
EXIT_NO_PATH = 1

#: The config values ``plan`` takes as options (flags, defaults, units and help from the
#: dataclasses; the older flags --robot-radius, --inflation-radius, --cost-scaling and
#: --unknown keep working).
_COSTMAP_OPTIONS = (
    "robot_radius_m",
    "inflation_radius_m",
    "cost_scaling_factor",
    "unknown_is",
    "lethal_threshold",
)
_PLANNER_OPTIONS = ("cost_weight", "allow_unknown", "coarse_factor", "corridor_margin_m")

_DESCRIPTION = """\
Plan the cheapest path from --from to --to on MAP's Nav2-style inflated costmap (lethal 254
at obstacles, 253 within the robot radius, exponential decay out to the inflation radius).
With --borders the plan runs on the posterior map (the borders applied in order, keep-off
areas lethal) and is compared with the plan on the prior map. A start inside a keep-off or
lethal area first leaves it by the shortest way out. Coordinates are map-frame metres.

Prints the length (m) and cost (weighted metres); --json prints one object with found,
length_m, cost, left_keep_off and reason (and "without_borders" with --borders). --out DIR
writes DIR/path.csv (header x,y, map-frame metres) and DIR/plan.png (the costmap, borders and
path; two panels, without / with virtual borders, when --borders is given).

Exit status: 0 path found, 1 no path (the reason is printed), 2 bad input."""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``plan`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "plan",
        help="plan a path on a map's costmap, with and without virtual borders",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--map", required=True, type=Path, metavar="MAP.yaml", help="ROS map_server YAML"
    )
    parser.add_argument(
        "--from",
        dest="start",
        required=True,
        nargs=2,
        type=float,
        metavar=("X", "Y"),
        help="start, map-frame metres",
    )
    parser.add_argument(
        "--to",
        dest="goal",
        required=True,
        nargs=2,
        type=float,
        metavar=("X", "Y"),
        help="goal, map-frame metres",
    )
    parser.add_argument(
        "--borders",
        type=Path,
        metavar="FILE",
        help="borders GeoJSON (vborders borders ...): plan on the posterior map",
    )
    parser.add_argument(
        "--out", type=out_dir, metavar="DIR", help="write path.csv and plan.png here"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    add_config_options(
        parser,
        "costmap",
        CostmapConfig(),
        _COSTMAP_OPTIONS,
        aliases={
            "robot_radius_m": ["--robot-radius"],
            "inflation_radius_m": ["--inflation-radius"],
            "cost_scaling_factor": ["--cost-scaling"],
            "unknown_is": ["--unknown"],
        },
    )
    add_config_options(parser, "planner", PlannerConfig(), _PLANNER_OPTIONS)
    parser.set_defaults(handler=run_plan)


def _configs(args: argparse.Namespace) -> tuple[CostmapConfig, PlannerConfig]:
    """The costmap and planner configurations the options ask for (ConfigError if bad)."""
    costmap = config_from_args(args, "costmap", CostmapConfig())
    return costmap, config_from_args(args, "planner", PlannerConfig())


def _outline(border: Border) -> Outline:
    from virtual_borders.borders import BorderKind
    from virtual_borders.navigation import Outline

    return Outline(border.points, closed=border.kind is BorderKind.POLYGON)


def _summary(result: PlanResult) -> dict[str, object]:
    """The JSON fields of one plan (lengths and costs rounded; null when there is no path)."""
    return {
        "found": result.found,
        "length_m": round(result.length_m, 4) if result.found else None,
        "cost": round(result.cost, 4) if result.found else None,
        "left_keep_off": result.left_keep_off,
        "reason": result.reason,
        "points": len(result.path_xy),
    }


def _line(label: str, result: PlanResult) -> str:
    if not result.found:
        return f"{label}: no path ({result.reason})"
    return f"{label}: length {result.length_m:.3f} m, cost {result.cost:.3f} ({result.reason})"


def _path_csv(result: PlanResult) -> str:
    rows = ["x,y"] + [f"{x:.6f},{y:.6f}" for x, y in result.path_xy]
    return "\n".join(rows) + "\n"


def run_plan(args: argparse.Namespace) -> int:
    """Handler of ``vborders plan``."""
    from virtual_borders.atomic import write_text_atomic
    from virtual_borders.borders import BorderLayer, load_borders
    from virtual_borders.maps.io import load_map
    from virtual_borders.navigation import PlanPanel, build_costmap, plan_path, save_plan_figure

    cost_config, plan_config = _configs(args)
    prior = load_map(args.map)
    start, goal = tuple(args.start), tuple(args.goal)
    panels: list[PlanPanel] = []
    without: PlanResult | None = None
    if args.borders is not None:
        layer = BorderLayer(prior, load_borders(args.borders, expect_map=prior))
        costmap: Costmap = build_costmap(layer.posterior, cost_config, layer.keep_off_mask())
        result = plan_path(costmap, start, goal, plan_config)
        prior_costmap = build_costmap(prior, cost_config)
        without = plan_path(prior_costmap, start, goal, plan_config)
        outlines = [_outline(b) for b in layer.borders]
        panels = [
            PlanPanel("without virtual borders", prior_costmap, without),
            PlanPanel("with virtual borders", costmap, result, outlines),
        ]
    else:
        costmap = build_costmap(prior, cost_config)
        result = plan_path(costmap, start, goal, plan_config)
        panels = [PlanPanel("costmap and path", costmap, result)]
    written: list[str] = []
    if args.out is not None:
        write_text_atomic(args.out / "path.csv", _path_csv(result))
        save_plan_figure(args.out / "plan.png", panels, start, goal)
        written = [str(args.out / "path.csv"), str(args.out / "plan.png")]
    _report(args.json, result, without, written)
    return EXIT_OK if result.found else EXIT_NO_PATH


def _report(
    as_json: bool, result: PlanResult, without: PlanResult | None, written: list[str]
) -> None:
    """Print the outcome as text or one JSON object."""
    if as_json:
        doc = _summary(result)
        if without is not None:
            doc["without_borders"] = _summary(without)
        if written:
            doc["files"] = written
        print(json.dumps(doc, allow_nan=False))
        return
    print(_line("with virtual borders" if without is not None else "path", result))
    if without is not None:
        print(_line("without virtual borders", without))
        if result.found and without.found and math.isfinite(without.length_m):
            print(f"detour: {result.length_m - without.length_m:+.3f} m")
    for name in written:
        print(f"wrote {name}")
