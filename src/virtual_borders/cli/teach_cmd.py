"""``vborders teach``: turn a recorded path and L* into a virtual border, offline.

Reads a map_server map and a path CSV (``t,x,y,yaw``: seconds, metres, radians, map frame),
makes the border (closed polygon or separating curve), applies it (to a new layer, or through
the border store of ``--borders FILE``, see :mod:`virtual_borders.store`) and writes the
posterior map and the Nav2 keep-out mask of the result to ``--out DIR`` in the layout of
:mod:`virtual_borders.store.derived` (``DIR/map.yaml``, ``DIR/keepout.yaml``, stamped with the
store revision), and without ``--borders`` the border to ``DIR/borders.geojson``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from virtual_borders.borders.model import BorderConfig
from virtual_borders.cli.options import add_config_options, config_from_args, out_dir

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    from virtual_borders.borders import BorderResult
    from virtual_borders.borders.model import Border
    from virtual_borders.maps.grid import OccupancyGrid
    from virtual_borders.store import StoreSnapshot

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
            "segments are extended to the next obstacle or the map edge. Writes DIR/map.yaml "
            "(posterior), DIR/keepout.yaml (Nav2 keep-out mask: base 0, multiplier 1), each "
            "with its image, and DIR/borders.geojson (or adds to the store of --borders FILE)."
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
        help=(
            "add the border to this map's store: F.geojson works through its store F.vbstore "
            "(created, and F imported, on first use; F re-exported after the change)"
        ),
    )
    parser.add_argument(
        "--expect-revision",
        type=int,
        metavar="N",
        help="with --borders: refuse unless the store is at revision N (default: as read now)",
    )
    parser.add_argument("--id", dest="border_id", metavar="ID", help="border id (default: random)")
    parser.add_argument("--name", help="the border's name (default: its id)")
    parser.add_argument("--note", help="a note kept with the border")
    add_config_options(parser, "border", BorderConfig(), _BORDER_OPTIONS)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(handler=run_teach)


def _summary(
    result: BorderResult, ids: tuple[str, ...], files: dict[str, str]
) -> dict[str, object]:
    border = result.border
    return {
        "id": border.id,
        "kind": border.kind.value,
        "length_m": border.length_m,
        "keep_off_area_m2": result.keep_off_area_m2,
        "free_share": result.free_share,
        "keep_off": list(border.keep_off),
        "points": len(border.points),
        "borders": list(ids),
        "files": files,
    }


def _teach_alone(args: argparse.Namespace, border: Border, prior: OccupancyGrid) -> StoreSnapshot:
    """No ``--borders``: a layer of this one border, written to DIR with DIR/borders.geojson."""
    import secrets

    from virtual_borders.store import StoreSnapshot

    snap = StoreSnapshot(f"single-{secrets.token_hex(8)}", 0, (border,), prior, args.config)
    snap.layer()  # refuse a border that cannot be applied before writing anything
    return snap


def _teach_into_store(
    args: argparse.Namespace, poses: npt.NDArray[np.float64], prior: OccupancyGrid
) -> tuple[StoreSnapshot, Border, int]:
    """``--borders F``: the border is added to F's store (see :mod:`virtual_borders.store`)."""
    from virtual_borders.store import Author, StoreSnapshot, open_geojson

    with open_geojson(args.borders, prior, config=args.config) as store:
        expected = store.revision if args.expect_revision is None else args.expect_revision
        border = _make(args, poses, prior)
        change = store.add(border, expected_revision=expected, author=Author.CLI)
        snap = store.snapshot()
        if snap.get(border.id) is None:  # another writer removed it already: show its revision
            borders = store.borders_at(change.revision)
            snap = StoreSnapshot(store.store_id, change.revision, borders, prior, args.config)
        return snap, border, change.revision


def _make(args: argparse.Namespace, poses: npt.NDArray[np.float64], prior: OccupancyGrid) -> Border:
    from virtual_borders.borders import make_border

    return make_border(
        poses[:, 1:4],
        args.keep_off,
        prior.resolution,
        args.config,
        border_id=args.border_id,
        name=args.name or "",
        note=args.note or "",
    )


def run_teach(args: argparse.Namespace) -> int:
    """Handler of ``vborders teach``."""
    from virtual_borders.borders import area_warning, load_path_csv, not_closed_warning
    from virtual_borders.maps.io import load_map
    from virtual_borders.store import write_derived

    args.config = config_from_args(args, "border", BorderConfig())
    prior = load_map(args.map)
    poses = load_path_csv(args.path)
    if args.borders is None:
        border = _make(args, poses, prior)
        snap = _teach_alone(args, border, prior)
        revision = 0
    else:
        snap, border, revision = _teach_into_store(args, poses, prior)
    derived = write_derived(snap, args.out, borders=args.borders is None)
    files = {"map": str(derived.map), "keepout": str(derived.keepout)}
    files["borders"] = str(derived.borders if derived.borders is not None else args.borders)
    layer = snap.layer()
    result = next(r for r in layer.results if r.border.id == border.id)
    summary = _summary(result, snap.ids(), files)
    summary["revision"] = revision  # the revision that added the border
    warning = area_warning(result)
    summary["warning"] = None if warning is None else warning.message
    not_closed = not_closed_warning(border, args.config)
    summary["not_closed_warning"] = not_closed
    if args.json:
        print(json.dumps(summary))
        return 0
    print(
        f"border {border.id}: {border.kind.value}, length {border.length_m:.2f} m, "
        f"keep-off area {result.keep_off_area_m2:.2f} m² "
        f"({100 * result.free_share:.1f} % of the free space)"
    )
    if warning is not None:
        print(f"warning: {warning.message}")
    if not_closed is not None:
        print(f"warning: {not_closed}")
    at = f" at revision {revision}" if args.borders is not None else ""
    print(f"layer: {len(layer)} border(s){at}: {', '.join(layer.ids())}")
    print("wrote " + ", ".join(files.values()))
    return 0
