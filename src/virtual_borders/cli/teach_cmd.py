"""``vborders teach``: turn a recorded path and L* into a virtual border, offline.

Reads a map_server map and a path CSV (``t,x,y,yaw``: seconds, metres, radians, map frame),
makes the border (closed polygon or separating curve), applies it (to a new layer, or to the
layer of ``--borders FILE``) and writes the posterior map, the Nav2 keep-out mask and the
borders GeoJSON.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from virtual_borders.borders.model import BorderConfig
from virtual_borders.cli.options import add_config_options, config_from_args, out_dir

if TYPE_CHECKING:
    from virtual_borders.borders import BorderLayer, BorderResult

__all__ = ["register", "run_teach"]

#: The BorderConfig values ``teach`` takes as options (flags, defaults and help from it).
_BORDER_OPTIONS = (
    "close_distance_m",
    "min_polygon_length_m",
    "simplify_tolerance_m",
    "end_fit_length_m",
    "max_extension_m",
)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``teach`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "teach",
        help="make a virtual border from a recorded path and the last laser spot L*",
        description=(
            "Make a virtual border from a recorded path (the robot's poses while it followed "
            "the laser spot) and L*, the last spot, which marks the keep-off side. A path whose "
            "ends nearly meet becomes a closed polygon, any other a separating curve whose end "
            "segments are extended to the next obstacle or the map edge. Writes DIR/map.yaml + "
            "map.pgm (posterior), DIR/keepout.yaml + keepout.pgm (Nav2 keep-out mask: base 0, "
            "multiplier 1) and DIR/borders.geojson (or --borders FILE)."
        ),
    )
    parser.add_argument("--map", required=True, type=Path, metavar="MAP.yaml", help="prior map")
    parser.add_argument(
        "--path",
        required=True,
        type=Path,
        metavar="PATH.csv",
        help="taught path: header t,x,y,yaw (s, m, rad, map frame), one pose a line",
    )
    parser.add_argument(
        "--keep-off",
        required=True,
        nargs=2,
        type=float,
        metavar=("X", "Y"),
        help="L*, the last laser spot, in metres (map frame): the side to keep off",
    )
    parser.add_argument("--out", required=True, type=out_dir, metavar="DIR", help="output folder")
    parser.add_argument(
        "--borders",
        type=Path,
        metavar="FILE",
        help="add to the border layer in this GeoJSON file (created if missing) and rewrite it",
    )
    parser.add_argument("--id", dest="border_id", metavar="ID", help="border id (default: random)")
    add_config_options(parser, "border", BorderConfig(), _BORDER_OPTIONS)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(handler=run_teach)


def _summary(result: BorderResult, layer: BorderLayer, files: dict[str, Path]) -> dict[str, Any]:
    border = result.border
    return {
        "id": border.id,
        "kind": border.kind.value,
        "length_m": border.length_m,
        "keep_off_area_m2": result.keep_off_area_m2,
        "free_share": result.free_share,
        "keep_off": list(border.keep_off),
        "points": len(border.points),
        "borders": list(layer.ids()),
        "files": {key: str(path) for key, path in files.items()},
    }


def run_teach(args: argparse.Namespace) -> int:
    """Handler of ``vborders teach``."""
    from virtual_borders.borders import (
        BorderLayer,
        export_layer,
        load_borders,
        load_path_csv,
        make_border,
    )
    from virtual_borders.maps.io import load_map

    config = config_from_args(args, "border", BorderConfig())
    prior = load_map(args.map)
    poses = load_path_csv(args.path)
    previous = []
    if args.borders is not None and args.borders.exists():
        previous = load_borders(args.borders, expect_map=prior)
    layer = BorderLayer(prior, previous, config)
    border = make_border(
        poses[:, 1:4], args.keep_off, prior.resolution, config, border_id=args.border_id
    )
    result = layer.add(border)
    files = export_layer(layer, args.out, borders_path=args.borders)
    summary = _summary(result, layer, files)
    if args.json:
        print(json.dumps(summary))
        return 0
    print(
        f"border {border.id}: {border.kind.value}, length {border.length_m:.2f} m, "
        f"keep-off area {result.keep_off_area_m2:.2f} m² "
        f"({100 * result.free_share:.1f} % of the free space)"
    )
    print(f"layer: {len(layer)} border(s): {', '.join(layer.ids())}")
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0
