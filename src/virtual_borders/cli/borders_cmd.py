"""``vborders borders list|remove|undo``: inspect and edit a border layer's GeoJSON file.

``remove`` and ``undo`` recompute the posterior from the prior map (``--map``), write it and
the Nav2 keep-out mask to ``--out``, then rewrite FILE atomically (last, so a failure before
leaves it as it was).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from virtual_borders.cli.options import out_dir

if TYPE_CHECKING:
    from virtual_borders.borders import Border

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``borders list``, ``borders remove`` and ``borders undo`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "borders",
        help="list, remove or undo taught borders in a borders GeoJSON file",
        description="List, remove or undo the taught borders of a borders GeoJSON file.",
    )
    commands = parser.add_subparsers(title="borders commands", metavar="COMMAND")
    listing = commands.add_parser(
        "list",
        help="list the borders of FILE",
        description="List the borders of FILE in the order they are applied.",
    )
    listing.add_argument("file", type=Path, metavar="FILE", help="borders GeoJSON file")
    listing.add_argument("--json", action="store_true", help="print one JSON object")
    listing.set_defaults(handler=run_list)
    remove = commands.add_parser(
        "remove",
        help="remove border ID and recompute the map",
        description=(
            "Remove border ID from FILE, recompute the posterior from the prior map and write "
            "DIR/map.yaml + map.pgm and DIR/keepout.yaml + keepout.pgm; FILE is rewritten."
        ),
    )
    remove.add_argument("file", type=Path, metavar="FILE", help="borders GeoJSON file")
    remove.add_argument("border_id", metavar="ID", help="id of the border to remove")
    _add_map_out(remove)
    remove.set_defaults(handler=run_remove)
    undo = commands.add_parser(
        "undo",
        help="remove the last border and recompute the map",
        description=(
            "Remove the last-taught border from FILE, recompute the posterior and write "
            "DIR/map.yaml + map.pgm and DIR/keepout.yaml + keepout.pgm; FILE is rewritten."
        ),
    )
    undo.add_argument("file", type=Path, metavar="FILE", help="borders GeoJSON file")
    _add_map_out(undo)
    undo.set_defaults(handler=run_undo)
    parser.set_defaults(handler=lambda _args: _print_help(parser))


def _print_help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _add_map_out(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--map", required=True, type=Path, metavar="MAP.yaml", help="the prior map (no borders)"
    )
    parser.add_argument("--out", required=True, type=out_dir, metavar="DIR", help="output folder")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _describe(border: Border) -> dict[str, Any]:
    created = dt.datetime.fromtimestamp(border.created_s, tz=dt.UTC)
    return {
        "id": border.id,
        "kind": border.kind.value,
        "length_m": border.length_m,
        "keep_off": list(border.keep_off),
        "points": len(border.points),
        "created": created.isoformat().replace("+00:00", "Z"),
    }


def run_list(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders list``."""
    from virtual_borders.borders import load_borders

    borders = load_borders(args.file)
    rows = [_describe(b) for b in borders]
    if args.json:
        print(json.dumps({"file": str(args.file), "borders": rows}))
        return 0
    print(f"{args.file}: {len(rows)} border(s)")
    for row in rows:
        kx, ky = row["keep_off"]
        print(
            f"  {row['id']}  {row['kind']:<10}  {row['length_m']:7.2f} m  "
            f"L* ({kx:.2f}, {ky:.2f})  {row['points']} points  {row['created']}"
        )
    return 0


def _edit(args: argparse.Namespace, border_id: str | None) -> int:
    from virtual_borders.borders import BorderLayer, export_layer, load_borders
    from virtual_borders.maps.io import load_map

    prior = load_map(args.map)
    layer = BorderLayer(prior, load_borders(args.file, expect_map=prior))
    removed = layer.remove(border_id) if border_id is not None else layer.undo()
    files = export_layer(layer, args.out, borders_path=args.file)
    if args.json:
        out = {
            "removed": _describe(removed),
            "borders": list(layer.ids()),
            "files": {key: str(path) for key, path in files.items()},
        }
        print(json.dumps(out))
        return 0
    print(f"removed border {removed.id} ({removed.kind.value}, {removed.length_m:.2f} m)")
    print(f"layer: {len(layer)} border(s) left: {', '.join(layer.ids()) or 'none'}")
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0


def run_remove(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders remove``."""
    return _edit(args, args.border_id)


def run_undo(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders undo``."""
    return _edit(args, None)
