"""``vborders borders ...``: inspect and edit the border store of a map.

``FILE`` is a borders path: ``F.geojson`` works through its store ``F.vbstore`` (created, and
F imported, on first use; F re-exported after every change; see
:mod:`virtual_borders.store.mirror`), ``X.vbstore`` is a store. Every change (``remove``,
``undo``, ``redo``, ``rename``, ``import``) is made against the revision the command read (or
``--expect-revision N``): when another writer changed the store meanwhile it is refused (one
``error:`` line, exit 2) and nothing changes. With ``--out DIR`` the posterior and the keep-out
mask of the new revision are written there (:mod:`virtual_borders.store.derived`).
``list``, ``history`` and ``export`` change nothing.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict

from virtual_borders.cli.options import out_dir

if TYPE_CHECKING:
    from virtual_borders.borders.model import Border
    from virtual_borders.store import BorderStore, Change, ChangeKind, StoreSnapshot

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``borders list|remove|undo|redo|rename|history|import|export`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "borders",
        help="list, edit, undo/redo, import and export the borders of a map's store",
        description=(
            "The border store of a map. FILE is F.geojson (kept in step with its store "
            "F.vbstore, created on first use) or X.vbstore."
        ),
    )
    commands = parser.add_subparsers(title="borders commands", metavar="COMMAND")
    listing = commands.add_parser("list", help="list the borders of FILE in order")
    _file(listing)
    listing.add_argument("--json", action="store_true", help="print one JSON object")
    listing.set_defaults(handler=run_list)
    history = commands.add_parser("history", help="list the changes: what, who, when")
    _file(history)
    history.add_argument("--limit", type=int, metavar="N", help="only the newest N changes")
    history.add_argument("--json", action="store_true", help="print one JSON object")
    history.set_defaults(handler=run_history)
    remove = commands.add_parser("remove", help="remove border ID")
    _file(remove)
    remove.add_argument("border_id", metavar="ID", help="id of the border to remove")
    _add_change_options(remove)
    remove.set_defaults(handler=run_remove)
    for name, text, handler in (
        ("undo", "reverse the last change of any kind (a removed border comes back)", run_undo),
        ("redo", "re-apply the change the last undo reversed", run_redo),
    ):
        sub = commands.add_parser(name, help=text, description=text)
        _file(sub)
        _add_change_options(sub)
        sub.set_defaults(handler=handler)
    rename = commands.add_parser("rename", help="give border ID a name (and a note)")
    _file(rename)
    rename.add_argument("border_id", metavar="ID", help="id of the border")
    rename.add_argument("name", metavar="NAME", help='its new name ("" for its id)')
    rename.add_argument("--note", help="its new note (default: unchanged)")
    _add_change_options(rename)
    rename.set_defaults(handler=run_rename)
    imp = commands.add_parser("import", help="replace the borders of FILE by those of SOURCE")
    _file(imp)
    imp.add_argument("source", type=Path, metavar="SOURCE", help="a borders GeoJSON file")
    _add_change_options(imp)
    imp.set_defaults(handler=run_import)
    export = commands.add_parser(
        "export",
        help="write DIR/borders.geojson, map.yaml (posterior), keepout.yaml; change nothing",
    )
    export.add_argument("--map", required=True, type=Path, metavar="MAP.yaml", help="prior map")
    export.add_argument("--borders", required=True, type=Path, metavar="FILE", help="borders")
    export.add_argument("--out", required=True, type=out_dir, metavar="DIR", help="output folder")
    export.add_argument("--json", action="store_true", help="print one JSON object")
    export.set_defaults(handler=run_export)
    parser.set_defaults(handler=lambda _args: _print_help(parser))


def _print_help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _file(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, metavar="FILE", help="F.geojson or X.vbstore")


def _add_change_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--map", required=True, type=Path, metavar="MAP.yaml", help="the prior map (no borders)"
    )
    parser.add_argument(
        "--out",
        type=out_dir,
        metavar="DIR",
        help="write map.yaml + keepout.yaml of the result here",
    )
    parser.add_argument(
        "--expect-revision",
        type=int,
        metavar="N",
        help="refuse the change unless the store is at revision N (default: as read now)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _iso(seconds: float) -> str:
    return dt.datetime.fromtimestamp(seconds, tz=dt.UTC).isoformat().replace("+00:00", "Z")


class _BorderRow(TypedDict):
    """One border of ``borders list --json`` (metres, map frame; ``created`` ISO-8601 UTC)."""

    id: str
    name: str
    note: str
    kind: str
    length_m: float
    keep_off: list[float]
    points: int
    created: str


class _ChangeRow(TypedDict):
    """One change of ``borders history --json``."""

    revision: int
    kind: str
    borders: list[str]
    author: str
    time: str
    target_revision: int | None
    state: str | None


def _describe(border: Border) -> _BorderRow:
    return {
        "id": border.id,
        "name": border.name,
        "note": border.note,
        "kind": border.kind.value,
        "length_m": border.length_m,
        "keep_off": list(border.keep_off),
        "points": len(border.points),
        "created": _iso(border.created_s),
    }


def _read(file: Path) -> tuple[int | None, tuple[Border, ...], tuple[Change, ...]]:
    """Revision (None: a plain GeoJSON file), borders and history; writes nothing."""
    from virtual_borders.borders.geojson import load_borders_document
    from virtual_borders.store import read_store, store_path_for

    store_file = store_path_for(file)
    if store_file.exists() or store_file == file:
        contents = read_store(store_file)
        return contents.revision, contents.borders, contents.history
    doc = load_borders_document(file)
    return None, doc.borders, ()


def _table(rows: list[list[str]], right: set[int]) -> list[str]:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return [
        "  ".join(
            cell.rjust(widths[i]) if i in right else cell.ljust(widths[i])
            for i, cell in enumerate(row)
        ).rstrip()
        for row in rows
    ]


def run_list(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders list``."""
    revision, borders, _ = _read(args.file)
    rows = [_describe(b) for b in borders]
    if args.json:
        print(json.dumps({"file": str(args.file), "revision": revision, "borders": rows}))
        return 0
    at = "" if revision is None else f" at revision {revision}"
    print(f"{args.file}: {len(rows)} border(s){at}")
    if rows:
        table = [["id", "name", "kind", "length", "L*", "points", "created"]]
        for r in rows:
            kx, ky = r["keep_off"]
            name = r["name"] if r["name"] != r["id"] else ""
            table.append(
                [
                    r["id"],
                    name,
                    r["kind"],
                    f"{r['length_m']:.2f} m",
                    f"({kx:.2f}, {ky:.2f})",
                    str(r["points"]),
                    r["created"],
                ]
            )
        for line in _table(table, right={3, 5}):
            print("  " + line)
    return 0


def _change_row(change: Change) -> _ChangeRow:
    return {
        "revision": change.revision,
        "kind": change.kind.value,
        "borders": list(change.border_ids),
        "author": change.author.value,
        "time": _iso(change.time_s),
        "target_revision": change.target_revision,
        "state": None if change.state is None else change.state.value,
    }


def run_history(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders history``."""
    revision, _, changes = _read(args.file)
    if args.limit is not None:
        changes = changes[-args.limit :] if args.limit > 0 else ()
    from virtual_borders.store import ChangeState

    rows = [_change_row(c) for c in changes]
    if args.json:
        print(json.dumps({"file": str(args.file), "revision": revision, "changes": rows}))
        return 0
    if revision is None:
        print(f"{args.file}: no store yet, no history")
        return 0
    print(f"{args.file}: revision {revision}, {len(rows)} change(s) shown")
    if rows:
        table = [["rev", "change", "by", "time", "borders"]]
        for r, change in zip(rows, changes, strict=True):
            what = r["kind"]
            if r["target_revision"] is not None:
                what += f" of {r['target_revision']}"
            if change.state in (ChangeState.UNDONE, ChangeState.DROPPED):
                what += f" ({r['state']})"
            shown = ", ".join(r["borders"][:5]) + (", ..." if len(r["borders"]) > 5 else "")
            table.append([str(r["revision"]), what, r["author"], r["time"], shown])
        for line in _table(table, right={0}):
            print("  " + line)
    return 0


def _open(args: argparse.Namespace) -> BorderStore:
    from virtual_borders.maps.io import load_map
    from virtual_borders.store import open_geojson

    return open_geojson(args.file, load_map(args.map))


def _finish(args: argparse.Namespace, store: BorderStore, change: Change) -> int:
    from virtual_borders.store import write_derived

    snap: StoreSnapshot = store.snapshot()
    files = {}
    if args.out is not None:
        derived = write_derived(snap, args.out, borders=False)
        files = {"map": str(derived.map), "keepout": str(derived.keepout)}
    if args.json:
        out = {
            "change": _change_row(change),
            "revision": snap.revision,
            "borders": list(snap.ids()),
            "files": files,
        }
        print(json.dumps(out))
        return 0
    ids = ", ".join(change.border_ids) or "no border"
    print(f"revision {change.revision}: {change.kind.value} {ids}")
    print(f"layer: {len(snap.borders)} border(s): {', '.join(snap.ids()) or 'none'}")
    if files:
        print("wrote " + ", ".join(files.values()))
    return 0


def _run_change(args: argparse.Namespace, what: ChangeKind) -> int:
    from virtual_borders.store import Author, ChangeKind

    with _open(args) as store:
        expected = store.revision if args.expect_revision is None else args.expect_revision
        cli = Author.CLI
        if what is ChangeKind.REMOVE:
            change = store.remove(args.border_id, expected_revision=expected, author=cli)
        elif what is ChangeKind.UNDO:
            change = store.undo(expected_revision=expected, author=cli)
        elif what is ChangeKind.REDO:
            change = store.redo(expected_revision=expected, author=cli)
        elif what is ChangeKind.RENAME:
            change = store.rename(
                args.border_id, args.name, args.note, expected_revision=expected, author=cli
            )
        else:  # ChangeKind.IMPORT
            from virtual_borders.borders.geojson import load_borders

            borders = load_borders(args.source, expect_map=store.prior)
            change = store.replace_all(borders, expected_revision=expected, author=cli)
        return _finish(args, store, change)


def run_remove(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders remove``."""
    from virtual_borders.store import ChangeKind

    return _run_change(args, ChangeKind.REMOVE)


def run_undo(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders undo``."""
    from virtual_borders.store import ChangeKind

    return _run_change(args, ChangeKind.UNDO)


def run_redo(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders redo``."""
    from virtual_borders.store import ChangeKind

    return _run_change(args, ChangeKind.REDO)


def run_rename(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders rename``."""
    from virtual_borders.store import ChangeKind

    return _run_change(args, ChangeKind.RENAME)


def run_import(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders import``."""
    from virtual_borders.store import ChangeKind

    return _run_change(args, ChangeKind.IMPORT)


def run_export(args: argparse.Namespace) -> int:
    """Handler of ``vborders borders export``: reads the store (or the GeoJSON when there is no
    store yet) and writes the files of its revision; changes nothing else."""
    import secrets

    from virtual_borders.borders.geojson import load_borders_document
    from virtual_borders.maps.io import load_map
    from virtual_borders.store import StoreSnapshot, read_store, store_path_for, write_derived

    prior = load_map(args.map)
    store_file = store_path_for(args.borders)
    if store_file.exists() or store_file == args.borders:
        snap = read_store(store_file).snapshot(prior)
    else:
        doc = load_borders_document(args.borders, expect_map=prior)
        stamp = doc.stamp
        store_id = stamp.store_id if stamp is not None else f"file-{secrets.token_hex(8)}"
        revision = stamp.revision if stamp is not None else 0
        snap = StoreSnapshot(store_id, revision, doc.borders, prior)
    snap.layer()  # a layer that does not fit the map fails here, before anything is written
    files = write_derived(snap, args.out)
    written = {"map": str(files.map), "keepout": str(files.keepout), "borders": str(files.borders)}
    out = {"revision": snap.revision, "borders": list(snap.ids()), "files": written}
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"revision {snap.revision}: {len(snap.borders)} border(s)")
    print("wrote " + ", ".join(written.values()))
    return 0
