"""``vborders map``: look at and convert ROS map_server maps (YAML + image).

* ``vborders map info MAP.yaml [--json]``: size, resolution, origin and cell counts.
* ``vborders map convert IN.yaml OUT.yaml [--mode ...]``: re-save a map in another mode,
  thresholds, ``negate`` or image format.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict

from virtual_borders.maps.formats import IMAGE_FORMATS, MAP_MODES

if TYPE_CHECKING:
    from virtual_borders.maps.grid import OccupancyGrid
    from virtual_borders.maps.io import MapMetadata

__all__ = ["MapReport", "map_info", "register"]


class MapReport(TypedDict):
    """What ``map info`` reports (``--json``): cells, metres per cell, origin [x m, y m, yaw
    rad], cell counts by value and the map_server YAML's reading settings."""

    width: int
    height: int
    resolution: float
    origin: list[float]
    free: int
    occupied: int
    unknown: int
    image: str
    mode: str
    negate: bool
    occupied_thresh: float
    free_thresh: float


def map_info(grid: OccupancyGrid, meta: MapMetadata) -> MapReport:
    """The facts ``map info`` prints: JSON-ready (metres, radians, cell counts)."""
    counts = grid.counts()
    return {
        "width": grid.width,
        "height": grid.height,
        "resolution": grid.resolution,
        "origin": [grid.origin.x, grid.origin.y, grid.origin.yaw],
        "free": counts.free,
        "occupied": counts.occupied,
        "unknown": counts.unknown,
        "image": str(meta.image),
        "mode": meta.mode,
        "negate": meta.negate,
        "occupied_thresh": meta.occupied_thresh,
        "free_thresh": meta.free_thresh,
    }


def _info_text(info: MapReport) -> str:
    width_m = info["width"] * info["resolution"]
    height_m = info["height"] * info["resolution"]
    x, y, yaw = info["origin"]
    cells = info["width"] * info["height"]
    area = info["resolution"] ** 2
    lines = [
        f"image:      {info['image']}",
        f"size:       {info['width']} x {info['height']} cells "
        f"({width_m:.3f} m x {height_m:.3f} m)",
        f"resolution: {info['resolution']} m/cell",
        f"origin:     x {x} m, y {y} m, yaw {yaw} rad",
        f"mode:       {info['mode']} (negate {int(info['negate'])}, occupied_thresh "
        f"{info['occupied_thresh']}, free_thresh {info['free_thresh']})",
    ]
    for key in ("free", "occupied", "unknown"):
        n = info[key]
        lines.append(f"{key + ':':<11} {n} cells ({100.0 * n / cells:.1f} %, {n * area:.2f} m^2)")
    return "\n".join(lines)


def _run_info(args: argparse.Namespace) -> int:
    from virtual_borders.maps.io import load_map_with_metadata

    grid, meta = load_map_with_metadata(Path(args.map))
    info = map_info(grid, meta)
    print(json.dumps(info) if args.json else _info_text(info))
    return 0


def _run_convert(args: argparse.Namespace) -> int:
    from virtual_borders.maps.image import parse_map_mode
    from virtual_borders.maps.io import load_map_with_metadata, save_map

    grid, meta = load_map_with_metadata(Path(args.input))
    mode = parse_map_mode(args.mode) if args.mode is not None else meta.mode
    image_format = args.image_format or ("png" if mode == "scale" else "pgm")
    written = save_map(
        grid,
        Path(args.output),
        mode=mode,
        occupied_thresh=meta.occupied_thresh
        if args.occupied_thresh is None
        else args.occupied_thresh,
        free_thresh=meta.free_thresh if args.free_thresh is None else args.free_thresh,
        negate=meta.negate if args.negate is None else args.negate == "1",
        image_format=image_format,
    )
    print(f"wrote {args.output} and {written.image} ({written.mode}, {grid.width} x {grid.height})")
    return 0


def _add_info(maps: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    info = maps.add_parser(
        "info",
        help="print a map's size, resolution, origin and free/occupied/unknown counts",
        description=(
            "Load a ROS map_server map (YAML + image, Nav2's rules) and print its size in "
            "cells and metres, resolution (m/cell), origin (x, y in metres, yaw in radians) "
            "and how many cells are free (0..64), occupied (65..100) and unknown (-1)."
        ),
    )
    info.add_argument("map", metavar="MAP.yaml", help="map_server YAML file")
    info.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (keys width, height, resolution, origin [x, y, yaw], "
        "free, occupied, unknown, image, mode, negate, occupied_thresh, free_thresh)",
    )
    info.set_defaults(handler=_run_info)


def _add_convert(maps: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    convert = maps.add_parser(
        "convert",
        help="re-save a map in another mode, thresholds or image format",
        description=(
            "Load IN.yaml and write OUT.yaml plus its image (OUT.<format>) so that Nav2's "
            "map_server loads the same cells. Settings not given are kept from IN.yaml. "
            "Converting to trinary thresholds in-between values: v <= 100*free_thresh is "
            "free, v >= 100*occupied_thresh occupied, the rest unknown."
        ),
    )
    convert.add_argument("input", metavar="IN.yaml", help="map_server YAML file to read")
    convert.add_argument("output", metavar="OUT.yaml", help="map_server YAML file to write")
    convert.add_argument(
        "--mode", choices=MAP_MODES, default=None, help="map mode to write (default: IN's)"
    )
    convert.add_argument(
        "--image-format",
        choices=IMAGE_FORMATS,
        default=None,
        help="image format (default: png for scale mode, which needs alpha; pgm otherwise)",
    )
    convert.add_argument(
        "--occupied-thresh",
        type=float,
        default=None,
        metavar="FRACTION",
        help="occupancy fraction in [0, 1] above which a cell is occupied (default: IN's)",
    )
    convert.add_argument(
        "--free-thresh",
        type=float,
        default=None,
        metavar="FRACTION",
        help="occupancy fraction in [0, 1] below which a cell is free (default: IN's)",
    )
    convert.add_argument(
        "--negate",
        choices=("0", "1"),
        default=None,
        help="1: white is occupied, black free (default: IN's)",
    )
    convert.set_defaults(handler=_run_convert)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``map info`` and ``map convert`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "map",
        help="inspect and convert ROS map_server maps",
        description="Inspect and convert ROS map_server maps (YAML + PGM/PNG/BMP image).",
    )
    maps = parser.add_subparsers(title="map commands", metavar="COMMAND")
    _add_info(maps)
    _add_convert(maps)
    parser.set_defaults(handler=lambda _args: _print_help(parser))


def _print_help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2
