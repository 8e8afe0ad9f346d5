"""A GeoJSON borders file kept in step with its store: ``F.geojson`` <-> ``F.vbstore``.

GeoJSON stays what people read, exchange and keep in git; the store beside it is the truth.
:func:`open_geojson` maps a borders path to its store:

* ``X.vbstore`` is a store, opened as it is (no GeoJSON);
* any other path ``F`` (``house.borders.geojson``) has its store ``F`` with the suffix
  ``.vbstore`` (``house.borders.vbstore``), created on first use. The store **imports** F when
  F holds borders the store did not write: on first use, and after F was edited outside (by
  hand, ``git pull``, ``git checkout``), before the next change or at the next open. The import
  is one change (kind ``IMPORT``, author ``FILE``), so ``undo`` brings back what the store had.
* After every change F is **re-exported** (atomically), stamped with the store id and revision
  (``virtual_borders.store`` in the file). F counts as the store's own when its stamp names
  this store, a revision not older than the last completed export, and its borders are those
  of that revision; any other content is an outside edit. A writer killed after its commit but
  before the export leaves F one revision behind, which the next writer brings up to date.

An F that does not load (corrupt, another map) is refused with its
:class:`~virtual_borders.errors.BordersFileError` before anything is written.
"""

from __future__ import annotations

from pathlib import Path

from virtual_borders.atomic import write_text_atomic
from virtual_borders.borders.geojson import (
    BordersDocument,
    StoreStamp,
    geojson_text,
    load_borders_document,
)
from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig
from virtual_borders.errors import BordersFileError
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store.errors import StaleRevisionError
from virtual_borders.store.model import Author, Change
from virtual_borders.store.store import BorderStore, LockedStore

__all__ = ["STORE_SUFFIX", "GeoJsonMirror", "open_geojson", "store_path_for"]

#: The file suffix of a border store.
STORE_SUFFIX = ".vbstore"
_IMPORT_ATTEMPTS = 10


def store_path_for(borders_path: Path | str) -> Path:
    """The store of a borders path: ``X.vbstore`` itself, ``F.geojson`` -> ``F.vbstore``."""
    path = Path(borders_path)
    return path if path.suffix == STORE_SUFFIX else path.with_suffix(STORE_SUFFIX)


def _same(a: tuple[Border, ...], b: tuple[Border, ...]) -> bool:
    return len(a) == len(b) and all(x.same_as(y) for x, y in zip(a, b, strict=True))


class GeoJsonMirror:
    """Keeps the GeoJSON file ``path`` in step with a store (see the module docstring)."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)

    def _load(self, prior: OccupancyGrid) -> BordersDocument | None:
        if not self.path.exists():
            return None
        return load_borders_document(self.path, expect_map=prior)

    def _is_own(self, locked: LockedStore, doc: BordersDocument) -> bool:
        stamp = doc.stamp
        current = locked.snapshot().revision
        if stamp is None or stamp.store_id != locked.store.store_id:
            return False
        if not locked.exported_revision <= stamp.revision <= current:
            return False
        return _same(doc.borders, locked.borders_at(stamp.revision))

    def absorb(self, store: BorderStore) -> Change | None:
        """Import F when it was edited outside the store; returns the import, or None."""
        for _ in range(_IMPORT_ATTEMPTS):
            with store.exclusive() as locked:
                doc = self._load(store.prior)
                snap = locked.snapshot()
                if doc is None or self._is_own(locked, doc) or _same(doc.borders, snap.borders):
                    return None
            try:
                change = store.replace_all(
                    doc.borders, expected_revision=snap.revision, author=Author.FILE, _hooks=False
                )
            except StaleRevisionError:
                continue  # another writer changed the store meanwhile: look again
            self.export(store)
            return change
        return None

    def export(self, store: BorderStore) -> None:
        """Write F for the store's current revision (unless F holds an outside edit that the
        next change will import), and record the export."""
        with store.exclusive() as locked:
            snap = locked.snapshot()
            try:
                doc = self._load(store.prior)
            except BordersFileError:
                return  # broken outside: the next change refuses it with this error
            outside = doc is not None and not self._is_own(locked, doc)
            if outside and doc is not None and not _same(doc.borders, snap.borders):
                return
            text = geojson_text(
                snap.borders, store.prior, stamp=StoreStamp(store.store_id, snap.revision)
            )
            try:
                unchanged = self.path.read_text(encoding="utf-8") == text
            except (OSError, UnicodeDecodeError):
                unchanged = False
            if not unchanged:
                try:
                    write_text_atomic(self.path, text)
                except OSError as exc:
                    raise BordersFileError(
                        self.path,
                        f"revision {snap.revision} is in the store {store.path}, but this "
                        f"export of it cannot be written: {exc.strerror or exc}",
                    ) from None
            locked.mark_exported(snap.revision)

    def attach(self, store: BorderStore) -> None:
        """Absorb outside edits before every change of ``store`` and export after it."""
        store.before_change = self.absorb
        store.after_change = self.export


def open_geojson(
    borders_path: Path | str,
    prior: OccupancyGrid,
    *,
    config: BorderConfig = DEFAULT_CONFIG,
    create: bool = True,
) -> BorderStore:
    """The store of ``borders_path`` (see the module docstring), with its GeoJSON mirror
    attached: outside edits of F are imported now and before every change, F is re-exported
    after every change. ``create=False`` refuses a missing store
    (:class:`~virtual_borders.store.StoreNotFoundError`)."""
    path = Path(borders_path)
    store_file = store_path_for(path)
    if store_file == path:
        return BorderStore.open(path, prior, config=config, create=create)
    if not store_file.exists() and path.exists():
        load_borders_document(path, expect_map=prior)  # refuse a bad F before creating anything
    store = BorderStore.open(store_file, prior, config=config, create=create)
    try:
        mirror = GeoJsonMirror(path)
        mirror.absorb(store)
        mirror.export(store)
        mirror.attach(store)
    except BaseException:
        store.close()
        raise
    return store
