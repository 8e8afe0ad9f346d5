"""The map files derived from a store revision, written so that they never disagree with it.

One layout, in one output folder ``DIR``, for every command that writes them (``vborders
teach``, ``borders remove/undo/redo/import/export`` and ``serve``)::

    DIR/map.yaml            the posterior (map_server YAML); image: map.r<REV>.pgm
    DIR/keepout.yaml        the Nav2 keep-out mask;           image: keepout.r<REV>.pgm
    DIR/borders.geojson     the borders of that revision (when asked for)
    DIR/map.r<REV>.pgm, DIR/keepout.r<REV>.pgm     the images, never rewritten once written

Each YAML carries two keys more than map_server's: ``store_id`` and ``store_revision``, the
store and revision it was made from (Nav2's ``map_io`` reads only the keys it knows, so it
ignores them; so does :func:`virtual_borders.maps.io.load_map`). A revision's images are
written under names of their own first, then its YAMLs are switched atomically (each a rename)
to name them, then the GeoJSON: a reader of ``keepout.yaml`` always gets the image of the
revision the YAML names, and every file is of a revision the store has committed (they are
written after the commit). Writers of one folder take turns (``fcntl.flock`` on
``DIR/.vborders.lock``) and never replace a newer revision of the same store by an older one.
The images of the :data:`KEEP_REVISIONS` newest revisions stay (for readers that read a YAML
just before it switched); older ones are removed.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

from virtual_borders.atomic import write_text_atomic
from virtual_borders.borders.export import save_keepout_mask
from virtual_borders.borders.geojson import StoreStamp, save_borders
from virtual_borders.maps.grid import FREE, OCCUPIED, UNKNOWN
from virtual_borders.maps.io import save_map
from virtual_borders.store.model import StoreSnapshot

__all__ = [
    "BORDERS_NAME",
    "KEEPOUT_NAME",
    "KEEP_REVISIONS",
    "MAP_NAME",
    "DerivedFiles",
    "Stamp",
    "read_stamp",
    "write_derived",
]

MAP_NAME = "map.yaml"
KEEPOUT_NAME = "keepout.yaml"
BORDERS_NAME = "borders.geojson"
#: How many revisions' images stay in the folder.
KEEP_REVISIONS = 3
_LOCK_NAME = ".vborders.lock"
_REV_FILE = re.compile(r"^(map|keepout)\.r(\d+)\.(pgm|yaml)$")


@dataclass(frozen=True)
class Stamp:
    """The store and revision a derived YAML was made from."""

    store_id: str
    revision: int


@dataclass(frozen=True)
class DerivedFiles:
    """The files of one output folder and the revision they show.

    Attributes:
        map: the posterior's YAML. keepout: the keep-out mask's YAML.
        borders: the GeoJSON, or None when it was not asked for.
        stamp: what the YAMLs show now.
        written: False when the folder already showed this revision (or a newer one).
    """

    map: Path
    keepout: Path
    borders: Path | None
    stamp: Stamp
    written: bool


def read_stamp(yaml_path: Path | str) -> Stamp | None:
    """The stamp of a derived YAML, or None (no file, no stamp, unreadable)."""
    try:
        doc = yaml.safe_load(Path(yaml_path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    if not isinstance(doc, dict):
        return None
    store_id, revision = doc.get("store_id"), doc.get("store_revision")
    if not isinstance(store_id, str) or not isinstance(revision, int):
        return None
    return Stamp(store_id, revision)


@contextlib.contextmanager
def _folder_lock(out: Path) -> Iterator[None]:
    with (out / _LOCK_NAME).open("a") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def _stamped_yaml(rev_yaml: Path, stamp: Stamp) -> str:
    text = rev_yaml.read_text(encoding="utf-8")
    extra = yaml.safe_dump({"store_id": stamp.store_id, "store_revision": stamp.revision})
    return text.rstrip("\n") + "\n" + extra


def _collect_garbage(out: Path, newest: int) -> None:
    revisions: set[int] = set()
    entries = []
    for entry in out.iterdir():
        match = _REV_FILE.match(entry.name)
        if match is not None:
            revisions.add(int(match[2]))
            entries.append((entry, int(match[2]), match[3]))
    keep = set(sorted(revisions | {newest})[-KEEP_REVISIONS:])
    for entry, revision, ext in entries:
        if ext == "yaml" or revision not in keep:
            with contextlib.suppress(FileNotFoundError):
                entry.unlink()


def _up_to_date(out: Path, stamp: Stamp, want_borders: bool) -> bool:
    names = [MAP_NAME, KEEPOUT_NAME]
    for name in names:
        found = read_stamp(out / name)
        if found is None or found.store_id != stamp.store_id or found.revision < stamp.revision:
            return False
    if not want_borders:
        return True
    found = _geojson_stamp(out / BORDERS_NAME)
    return (
        found is not None and found.store_id == stamp.store_id and found.revision >= stamp.revision
    )


def _geojson_stamp(path: Path) -> Stamp | None:
    try:
        marker = json.loads(path.read_text(encoding="utf-8")).get("virtual_borders", {})
        store = marker.get("store") or {}
        return Stamp(str(store["id"]), int(store["revision"]))
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return None


def write_derived(
    snapshot: StoreSnapshot, out_dir: Path | str, *, borders: bool = True
) -> DerivedFiles:
    """Write the posterior, the keep-out mask and (with ``borders``) the GeoJSON of
    ``snapshot`` into ``out_dir`` as the module docstring lays out; nothing when the folder
    already shows this revision of this store or a newer one."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stamp = Stamp(snapshot.store_id, snapshot.revision)
    paths = (out / MAP_NAME, out / KEEPOUT_NAME, out / BORDERS_NAME if borders else None)
    with _folder_lock(out):
        current = read_stamp(out / KEEPOUT_NAME)
        newer = current is not None and current.store_id == stamp.store_id
        if (newer and current is not None and current.revision > stamp.revision) or _up_to_date(
            out, stamp, borders
        ):
            return DerivedFiles(*paths, stamp=current or stamp, written=False)
        layer = snapshot.layer()
        posterior = layer.posterior
        rev = snapshot.revision
        cells = posterior.cells
        trinary = bool(((cells == UNKNOWN) | (cells == FREE) | (cells == OCCUPIED)).all())
        map_rev = out / f"map.r{rev}.yaml"
        keepout_rev = out / f"keepout.r{rev}.yaml"
        save_map(posterior, map_rev, mode="trinary" if trinary else "raw")
        save_keepout_mask(layer, keepout_rev)
        write_text_atomic(out / KEEPOUT_NAME, _stamped_yaml(keepout_rev, stamp))
        write_text_atomic(out / MAP_NAME, _stamped_yaml(map_rev, stamp))
        if borders:
            save_borders(
                out / BORDERS_NAME,
                snapshot.borders,
                snapshot.prior,
                stamp=StoreStamp(snapshot.store_id, rev),
            )
        _collect_garbage(out, rev)
    return DerivedFiles(*paths, stamp=stamp, written=True)
