"""One border store per map: an SQLite file that every writer (CLI, web page, robot) changes.

Schema (SQLite from the standard library, WAL journal, ``synchronous=FULL``)::

    meta(key TEXT PRIMARY KEY, value TEXT)     schema_version, store_id, map (width, height,
                                               resolution, origin), prior_sha256, config,
                                               revision, exported (GeoJSON mirror state)
    borders(position INTEGER PRIMARY KEY,      the borders of the current revision, in the
            id TEXT UNIQUE, data TEXT)         order they are applied (data: border JSON)
    changes(revision INTEGER PRIMARY KEY,      one row per revision: kind, author, time_s,
            kind, author, time_s, border_ids,  border_ids (JSON list), target (the revision an
            target, state, removed, added)     undo/redo reverses), state (undo stack), and the
                                               delta: ``removed``/``added`` are JSON lists of
                                               [position, border] in the state before/after

**Revisions and compare-and-swap.** A new store is at revision 0 with no border. Every change
is one ``BEGIN IMMEDIATE`` transaction (so writers in any process on the machine take turns;
others wait up to ``busy_timeout_s``): it checks that the store is still at the caller's
``expected_revision`` (else :class:`StaleRevisionError`, nothing changed), builds the new
border list, validates it through :class:`~virtual_borders.borders.BorderLayer` (an invalid
layer is refused with :class:`ChangeRefusedError`, nothing changed), then writes the borders,
the history row and ``revision + 1`` and commits them together. A killed writer leaves the
store at the revision before or after its change, never between.

**History, undo and redo** (as in an editor, one stack for all writers). Editing changes (add,
remove, rename, update, import) are pushed on the undo stack (``state`` ``done``). ``undo``
reverses the newest ``done`` change of any kind and any writer, whatever it was (a removed
border comes back at its old place), and marks it ``undone``; ``redo`` re-applies the oldest
``undone`` one. A new editing change clears the redo stack (``undone`` becomes ``dropped``).
Undo and redo are themselves revisions (kinds ``UNDO``/``REDO``, ``target`` the change they
reverse/re-apply) and need ``expected_revision`` like any change. Because every row stores the
delta it applied, :meth:`BorderStore.borders_at` rebuilds any earlier revision exactly.

**Opening.** :meth:`BorderStore.open` creates a missing store atomically (built under a
temporary name, then hard-linked into place, so two processes racing to create it end up with
one) and refuses, without writing anything, a file that is not a border store
(:class:`StoreCorruptError`), a store made for another prior map
(:class:`StoreMapMismatchError`: width, height, resolution, origin and a SHA-256 of the cells)
or one made with other drawing settings (:class:`StoreConfigMismatchError`:
``end_fit_length_m`` and ``max_extension_m``; the classification settings may differ).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import secrets
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from virtual_borders.atomic import TEMP_SUFFIX, clean_stale_temps
from virtual_borders.borders.layer import BorderLayer
from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig, BorderKind
from virtual_borders.errors import BorderError
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store.errors import (
    ChangeRefusedError,
    NothingToRedoError,
    NothingToUndoError,
    StaleRevisionError,
    StoreConfigMismatchError,
    StoreCorruptError,
    StoreError,
    StoreMapMismatchError,
    StoreNotFoundError,
    UnknownBorderError,
)
from virtual_borders.store.model import Author, Change, ChangeKind, ChangeState, StoreSnapshot

__all__ = [
    "SCHEMA_VERSION",
    "BorderStore",
    "LockedStore",
    "StoreContents",
    "border_from_json",
    "border_to_json",
    "map_identity",
    "read_store",
]

SCHEMA_VERSION = 1
#: How long a writer waits for another one to finish its change, seconds.
DEFAULT_BUSY_TIMEOUT_S = 30.0

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE borders (position INTEGER PRIMARY KEY, id TEXT NOT NULL UNIQUE, data TEXT NOT NULL);
CREATE TABLE changes (
    revision INTEGER PRIMARY KEY,
    kind TEXT NOT NULL,
    author TEXT NOT NULL,
    time_s REAL NOT NULL,
    border_ids TEXT NOT NULL,
    target INTEGER,
    state TEXT,
    removed TEXT NOT NULL,
    added TEXT NOT NULL
);
CREATE INDEX changes_state ON changes (state, revision);
"""

#: A delta: [(position, border), ...].
Slots = list[tuple[int, Border]]


# -- encoding --------------------------------------------------------------------------------
def border_to_json(border: Border) -> dict[str, Any]:
    """The store's JSON object of a border (exact: floats round-trip)."""
    return {
        "id": border.id,
        "kind": border.kind.value,
        "points": border.points.tolist(),
        "keep_off": list(border.keep_off),
        "created_s": border.created_s,
        "name": border.name,
        "note": border.note,
    }


def border_from_json(obj: dict[str, Any]) -> Border:
    """The border of :func:`border_to_json`'s object."""
    return Border(
        id=obj["id"],
        kind=BorderKind(obj["kind"]),
        points=np.asarray(obj["points"], dtype=np.float64),
        keep_off=(obj["keep_off"][0], obj["keep_off"][1]),
        created_s=obj["created_s"],
        name=obj.get("name", ""),
        note=obj.get("note", ""),
    )


def map_identity(prior: OccupancyGrid) -> tuple[dict[str, Any], str]:
    """The map geometry (width, height, resolution, origin) and the SHA-256 of its cells."""
    o = prior.origin
    geometry = {
        "width": prior.width,
        "height": prior.height,
        "resolution": prior.resolution,
        "origin": [o.x, o.y, o.yaw],
    }
    cells = np.ascontiguousarray(prior.cells, dtype=np.int8)
    digest = hashlib.sha256(f"{cells.shape}".encode() + cells.tobytes()).hexdigest()
    return geometry, digest


def _config_json(config: BorderConfig) -> dict[str, float]:
    return {"end_fit_length_m": config.end_fit_length_m, "max_extension_m": config.max_extension_m}


def _dump_slots(slots: Slots) -> str:
    return json.dumps([[pos, border_to_json(b)] for pos, b in slots])


def _load_slots(text: str) -> Slots:
    return [(int(pos), border_from_json(obj)) for pos, obj in json.loads(text)]


def _apply_delta(borders: Sequence[Border], removed: Slots, added: Slots) -> list[Border]:
    """``borders`` without ``removed`` (by id), then with ``added`` inserted at their positions
    (ascending). Raises ValueError when the delta does not fit."""
    gone = {b.id for _, b in removed}
    if not gone <= {b.id for b in borders}:
        raise ValueError(f"borders {sorted(gone)} are not all in the store")
    result = [b for b in borders if b.id not in gone]
    for pos, border in sorted(added, key=lambda s: s[0]):
        if not 0 <= pos <= len(result):
            raise ValueError(f"position {pos} outside 0..{len(result)}")
        result.insert(pos, border)
    return result


@dataclass(frozen=True)
class _Plan:
    """What a change will do: computed inside the transaction from the current borders."""

    kind: ChangeKind
    border_ids: tuple[str, ...]
    removed: Slots
    added: Slots
    target: int | None = None
    target_state: ChangeState | None = None  # the new state of ``target``


class BorderStore:
    """The border store of one prior map; see the module docstring.

    Use :meth:`open` (or :func:`virtual_borders.store.open_geojson` for a GeoJSON path). One
    object may be shared by the threads of a process; every other process opens its own.
    ``close()`` (or a ``with`` block) releases the database.
    """

    def __init__(
        self,
        path: Path,
        conn: sqlite3.Connection,
        prior: OccupancyGrid,
        config: BorderConfig,
        store_id: str,
    ) -> None:
        self._path = path
        self._conn = conn
        self._prior = prior
        self._config = config
        self._store_id = store_id
        self._lock = threading.RLock()
        self._cache: StoreSnapshot | None = None
        #: Called (inside the store's lock) after every committed change; the GeoJSON mirror.
        self.after_change: Callable[[BorderStore], object] | None = None
        #: Called before every change, in its own transaction (the mirror's import of edits).
        self.before_change: Callable[[BorderStore], object] | None = None

    # -- opening -----------------------------------------------------------------------------
    @classmethod
    def open(
        cls,
        path: Path | str,
        prior: OccupancyGrid,
        *,
        config: BorderConfig = DEFAULT_CONFIG,
        create: bool = True,
        busy_timeout_s: float = DEFAULT_BUSY_TIMEOUT_S,
    ) -> BorderStore:
        """Open the store at ``path`` for ``prior``, creating it (empty, revision 0) when it is
        missing and ``create`` is true. Refuses (and never modifies) a file that is not a store
        or a store made for another map or other drawing settings; see the module docstring.
        """
        file = Path(path)
        if not file.exists():
            if not create:
                raise StoreNotFoundError(file, "no border store here")
            _create(file, prior, config)
        conn = _connect(file, busy_timeout_s)
        try:
            store_id = _check(file, conn, prior, config)
        except BaseException:
            conn.close()
            raise
        return cls(file, conn, prior, config, store_id)

    def close(self) -> None:
        """Release the database (the object cannot be used afterwards)."""
        with self._lock:
            self._conn.close()

    def __enter__(self) -> BorderStore:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # -- reading -----------------------------------------------------------------------------
    @property
    def path(self) -> Path:
        """The store file."""
        return self._path

    @property
    def prior(self) -> OccupancyGrid:
        """The map the store is for."""
        return self._prior

    @property
    def config(self) -> BorderConfig:
        """The border settings every layer of this store is built with."""
        return self._config

    @property
    def store_id(self) -> str:
        """The store's unique id (32 hex digits), stamped into exported files."""
        return self._store_id

    @property
    def revision(self) -> int:
        """The current revision (one small query; cheap enough to poll)."""
        with self._lock:
            return _meta_int(self._conn, "revision")

    def snapshot(self) -> StoreSnapshot:
        """The current revision's borders (cached: the same object until the next change)."""
        with self._lock, self._read():
            return self._snapshot_in_txn()

    def _snapshot_in_txn(self) -> StoreSnapshot:
        revision = _meta_int(self._conn, "revision")
        cached = self._cache
        if cached is not None and cached.revision == revision:
            return cached
        borders = self._current_borders()
        snap = StoreSnapshot(self._store_id, revision, tuple(borders), self._prior, self._config)
        self._cache = snap
        return snap

    def history(self, *, limit: int | None = None) -> tuple[Change, ...]:
        """The changes, oldest first; with ``limit`` only the newest ``limit`` of them."""
        sql = "SELECT revision, kind, border_ids, author, time_s, target, state FROM changes"
        with self._lock:
            if limit is None:
                rows = self._conn.execute(sql + " ORDER BY revision").fetchall()
            else:
                rows = self._conn.execute(
                    sql + " ORDER BY revision DESC LIMIT ?", (max(0, limit),)
                ).fetchall()[::-1]
        return tuple(_change_from_row(row) for row in rows)

    def borders_at(self, revision: int) -> tuple[Border, ...]:
        """The borders of an earlier (or the current) ``revision``, rebuilt from the history.

        Raises :class:`StoreError` for a revision the store does not have.
        """
        with self._lock, self._read():
            return self._borders_at_in_txn(revision)

    def _borders_at_in_txn(self, revision: int) -> tuple[Border, ...]:
        current = _meta_int(self._conn, "revision")
        if not 0 <= revision <= current:
            raise StoreError(self._path, f"no revision {revision} (store is at {current})")
        borders = self._current_borders()
        rows = self._conn.execute(
            "SELECT removed, added FROM changes WHERE revision > ? ORDER BY revision DESC",
            (revision,),
        ).fetchall()
        for removed, added in rows:
            borders = _apply_delta(borders, _load_slots(added), _load_slots(removed))
        return tuple(borders)

    def can_undo(self) -> bool:
        """True when there is a change that :meth:`undo` would reverse."""
        with self._lock:
            return self._stack_top(ChangeState.DONE) is not None

    def can_redo(self) -> bool:
        """True when there is an undone change that :meth:`redo` would re-apply."""
        with self._lock:
            return self._stack_top(ChangeState.UNDONE) is not None

    # -- changes -----------------------------------------------------------------------------
    def add(self, border: Border, *, expected_revision: int, author: Author) -> Change:
        """Append ``border`` (applied after every other one)."""

        def plan(borders: list[Border]) -> _Plan:
            if any(b.id == border.id for b in borders):
                raise ChangeRefusedError(self._path, f"a border with id {border.id} exists")
            return _Plan(ChangeKind.ADD, (border.id,), [], [(len(borders), border)])

        return self._change(expected_revision, author, plan)

    def remove(self, border_id: str, *, expected_revision: int, author: Author) -> Change:
        """Remove border ``border_id`` (undo puts it back at its place)."""

        def plan(borders: list[Border]) -> _Plan:
            pos = self._position(borders, border_id)
            return _Plan(ChangeKind.REMOVE, (border_id,), [(pos, borders[pos])], [])

        return self._change(expected_revision, author, plan)

    def rename(
        self,
        border_id: str,
        name: str,
        note: str | None = None,
        *,
        expected_revision: int,
        author: Author,
    ) -> Change:
        """Give border ``border_id`` a new ``name`` (``""``: its id) and, unless ``note`` is
        None, a new note (``""`` clears it)."""

        def plan(borders: list[Border]) -> _Plan:
            pos = self._position(borders, border_id)
            old = borders[pos]
            new = self._replaced(old, name=name, note=old.note if note is None else note)
            return _Plan(ChangeKind.RENAME, (border_id,), [(pos, old)], [(pos, new)])

        return self._change(expected_revision, author, plan)

    def replace_points(
        self,
        border_id: str,
        points: Sequence[Sequence[float]] | np.ndarray,
        *,
        expected_revision: int,
        author: Author,
    ) -> Change:
        """Give border ``border_id`` new ``points`` (N, 2, map metres; same kind, same L*):
        moving a vertex. The layer must stay valid."""

        def plan(borders: list[Border]) -> _Plan:
            pos = self._position(borders, border_id)
            old = borders[pos]
            new = self._replaced(old, points=points)
            return _Plan(ChangeKind.UPDATE, (border_id,), [(pos, old)], [(pos, new)])

        return self._change(expected_revision, author, plan)

    def replace_all(
        self,
        borders: Sequence[Border],
        *,
        expected_revision: int,
        author: Author,
        _hooks: bool = True,
    ) -> Change:
        """Replace every border by ``borders`` (an import; undo brings the old set back)."""
        new = list(borders)

        def plan(current: list[Border]) -> _Plan:
            ids = tuple(dict.fromkeys([b.id for b in current] + [b.id for b in new]))
            return _Plan(ChangeKind.IMPORT, ids, list(enumerate(current)), list(enumerate(new)))

        return self._change(expected_revision, author, plan, hooks=_hooks)

    def undo(self, *, expected_revision: int, author: Author) -> Change:
        """Reverse the newest change still in effect, of any kind and any writer."""

        def plan(_borders: list[Border]) -> _Plan:
            top = self._stack_top(ChangeState.DONE)
            if top is None:
                raise NothingToUndoError(self._path, "nothing to undo")
            revision, ids, removed, added = top
            return _Plan(
                ChangeKind.UNDO, ids, added, removed, revision, target_state=ChangeState.UNDONE
            )

        return self._change(expected_revision, author, plan)

    def redo(self, *, expected_revision: int, author: Author) -> Change:
        """Re-apply the change the last undo reversed (none after a new change)."""

        def plan(_borders: list[Border]) -> _Plan:
            top = self._stack_top(ChangeState.UNDONE)
            if top is None:
                raise NothingToRedoError(self._path, "nothing to redo")
            revision, ids, removed, added = top
            return _Plan(
                ChangeKind.REDO, ids, removed, added, revision, target_state=ChangeState.DONE
            )

        return self._change(expected_revision, author, plan)

    # -- internals ---------------------------------------------------------------------------
    @contextlib.contextmanager
    def _read(self) -> Iterator[None]:
        """A read transaction: every query inside sees one committed revision."""
        try:
            self._conn.execute("BEGIN")
        except sqlite3.DatabaseError as exc:
            raise StoreError(self._path, f"cannot read: {exc}") from None
        try:
            yield
        finally:
            self._conn.execute("COMMIT")

    @contextlib.contextmanager
    def exclusive(self) -> Iterator[LockedStore]:
        """Hold the store's write lock: no writer (in any process) changes it until the block
        ends. For writing files that must follow the revisions in order (the GeoJSON mirror,
        the derived maps); make changes with the change methods, never inside this block."""
        with self._write_transaction():
            yield LockedStore(self)

    @contextlib.contextmanager
    def _write_transaction(self) -> Iterator[sqlite3.Connection]:
        """A ``BEGIN IMMEDIATE`` transaction (waits for other writers), committed on success
        and rolled back on any exception."""
        with self._lock:
            try:
                self._conn.execute("BEGIN IMMEDIATE")
            except sqlite3.OperationalError as exc:
                raise StoreError(self._path, f"cannot start a change: {exc}") from None
            try:
                yield self._conn
            except BaseException:
                self._conn.execute("ROLLBACK")
                raise
            self._conn.execute("COMMIT")

    def _current_borders(self) -> list[Border]:
        rows = self._conn.execute("SELECT data FROM borders ORDER BY position").fetchall()
        return [border_from_json(json.loads(data)) for (data,) in rows]

    def _position(self, borders: list[Border], border_id: str) -> int:
        for i, border in enumerate(borders):
            if border.id == border_id:
                return i
        raise UnknownBorderError(self._path, border_id, tuple(b.id for b in borders))

    def _replaced(self, old: Border, **fields: Any) -> Border:
        try:
            return dataclasses.replace(old, **fields)
        except BorderError as exc:
            raise ChangeRefusedError(self._path, str(exc)) from None

    def _stack_top(self, state: ChangeState) -> tuple[int, tuple[str, ...], Slots, Slots] | None:
        order = "DESC" if state is ChangeState.DONE else "ASC"
        row = self._conn.execute(
            "SELECT revision, border_ids, removed, added FROM changes WHERE state = ? "
            f"ORDER BY revision {order} LIMIT 1",
            (state.value,),
        ).fetchone()
        if row is None:
            return None
        revision, ids, removed, added = row
        return int(revision), tuple(json.loads(ids)), _load_slots(removed), _load_slots(added)

    def _validated(self, borders: list[Border]) -> BorderLayer:
        try:
            return BorderLayer(self._prior, borders, self._config)
        except BorderError as exc:
            raise ChangeRefusedError(
                self._path, f"the change does not fit the map: {exc}"
            ) from None

    def _change(
        self,
        expected_revision: int,
        author: Author,
        make: Callable[[list[Border]], _Plan],
        *,
        hooks: bool = True,
    ) -> Change:
        if not isinstance(author, Author):
            raise StoreError(self._path, f"author must be an Author, got {author!r}")
        with self._lock:
            if hooks and self.before_change is not None:
                self.before_change(self)
            with self._write_transaction() as conn:
                current = _meta_int(conn, "revision")
                if current != expected_revision:
                    raise StaleRevisionError(self._path, expected_revision, current)
                borders = self._current_borders()
                plan = make(borders)
                try:
                    new = _apply_delta(borders, plan.removed, plan.added)
                except ValueError as exc:
                    raise StoreCorruptError(self._path, f"history does not fit: {exc}") from None
                layer = self._validated(new)
                change = self._commit(conn, current + 1, author, plan, new)
            snap = StoreSnapshot(
                self._store_id, change.revision, tuple(new), self._prior, self._config
            )
            snap._layer.append(layer)
            self._cache = snap
            if hooks and self.after_change is not None:
                self.after_change(self)
        return change

    def _commit(
        self,
        conn: sqlite3.Connection,
        revision: int,
        author: Author,
        plan: _Plan,
        borders: list[Border],
    ) -> Change:
        conn.execute("DELETE FROM borders")
        conn.executemany(
            "INSERT INTO borders (position, id, data) VALUES (?, ?, ?)",
            [(i, b.id, json.dumps(border_to_json(b))) for i, b in enumerate(borders)],
        )
        editing = plan.target is None
        if editing:
            conn.execute("UPDATE changes SET state = ? WHERE state = ?", ("dropped", "undone"))
        else:
            assert plan.target_state is not None
            conn.execute(
                "UPDATE changes SET state = ? WHERE revision = ?",
                (plan.target_state.value, plan.target),
            )
        now_s = time.time()
        conn.execute(
            "INSERT INTO changes (revision, kind, author, time_s, border_ids, target, state, "
            "removed, added) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                revision,
                plan.kind.value,
                author.value,
                now_s,
                json.dumps(list(plan.border_ids)),
                plan.target,
                ChangeState.DONE.value if editing else None,
                _dump_slots(plan.removed),
                _dump_slots(plan.added),
            ),
        )
        conn.execute("UPDATE meta SET value = ? WHERE key = 'revision'", (str(revision),))
        return Change(
            revision,
            plan.kind,
            plan.border_ids,
            author,
            now_s,
            plan.target,
            ChangeState.DONE if editing else None,
        )


class LockedStore:
    """The store while :meth:`BorderStore.exclusive` holds its write lock: reads that see the
    revision no writer can change meanwhile, and the GeoJSON mirror's bookkeeping."""

    def __init__(self, store: BorderStore) -> None:
        self._store = store

    @property
    def store(self) -> BorderStore:
        """The store held."""
        return self._store

    def snapshot(self) -> StoreSnapshot:
        """The current revision."""
        return self._store._snapshot_in_txn()

    def borders_at(self, revision: int) -> tuple[Border, ...]:
        """The borders of ``revision`` (see :meth:`BorderStore.borders_at`)."""
        return self._store._borders_at_in_txn(revision)

    @property
    def exported_revision(self) -> int:
        """The revision whose GeoJSON export last completed (-1: none)."""
        row = self._store._conn.execute("SELECT value FROM meta WHERE key = 'exported'").fetchone()
        return int(row[0]) if row is not None else -1

    def mark_exported(self, revision: int) -> None:
        """Record that the GeoJSON export of ``revision`` completed."""
        self._store._conn.execute(
            "INSERT INTO meta (key, value) VALUES ('exported', ?) "
            "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
            (str(revision),),
        )


@dataclass(frozen=True)
class StoreContents:
    """What :func:`read_store` read: a store's id, revision, borders, history and map."""

    path: Path
    store_id: str
    revision: int
    borders: tuple[Border, ...]
    history: tuple[Change, ...]
    map_geometry: dict[str, Any]
    prior_sha256: str

    def snapshot(
        self, prior: OccupancyGrid, config: BorderConfig = DEFAULT_CONFIG
    ) -> StoreSnapshot:
        """The revision as a snapshot over ``prior``; :class:`StoreMapMismatchError` when the
        store was made for another map."""
        geometry, digest = map_identity(prior)
        if json.loads(json.dumps(geometry)) != self.map_geometry or digest != self.prior_sha256:
            raise StoreMapMismatchError(
                self.path, f"made for another map ({self.map_geometry}), not this one ({geometry})"
            )
        return StoreSnapshot(self.store_id, self.revision, self.borders, prior, config)


def read_store(path: Path | str) -> StoreContents:
    """Read a store without a prior map and without writing anything (``list``, ``history``,
    ``export``). Raises :class:`StoreNotFoundError` or :class:`StoreCorruptError`."""
    file = Path(path)
    if not file.is_file():
        raise StoreNotFoundError(file, "no border store here")
    try:
        conn = sqlite3.connect(file.resolve().as_uri() + "?mode=ro", uri=True, isolation_level=None)
    except sqlite3.Error as exc:
        raise StoreError(file, f"cannot open the store: {exc}") from None
    try:
        conn.execute(f"PRAGMA busy_timeout = {int(DEFAULT_BUSY_TIMEOUT_S * 1000)}")
        conn.execute("BEGIN")
        meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
        if meta.get("schema_version") != str(SCHEMA_VERSION) or "store_id" not in meta:
            raise StoreCorruptError(file, "not a border store of this version")
        rows = conn.execute("SELECT data FROM borders ORDER BY position").fetchall()
        changes = conn.execute(
            "SELECT revision, kind, border_ids, author, time_s, target, state FROM changes "
            "ORDER BY revision"
        ).fetchall()
        conn.execute("COMMIT")
    except sqlite3.DatabaseError as exc:
        raise StoreCorruptError(file, f"not a border store ({exc})") from None
    finally:
        conn.close()
    return StoreContents(
        file,
        str(meta["store_id"]),
        int(meta["revision"]),
        tuple(border_from_json(json.loads(data)) for (data,) in rows),
        tuple(_change_from_row(row) for row in changes),
        json.loads(meta["map"]),
        str(meta["prior_sha256"]),
    )


# -- module helpers --------------------------------------------------------------------------
def _change_from_row(row: tuple[Any, ...]) -> Change:
    revision, kind, ids, author, time_s, target, state = row
    return Change(
        int(revision),
        ChangeKind(kind),
        tuple(json.loads(ids)),
        Author(author),
        float(time_s),
        None if target is None else int(target),
        None if state is None else ChangeState(state),
    )


def _meta_int(conn: sqlite3.Connection, key: str) -> int:
    row = conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
    return int(row[0]) if row is not None else 0


def _connect(file: Path, busy_timeout_s: float) -> sqlite3.Connection:
    uri = file.resolve().as_uri() + "?mode=rw"
    try:
        conn = sqlite3.connect(
            uri, uri=True, isolation_level=None, check_same_thread=False, timeout=busy_timeout_s
        )
    except sqlite3.Error as exc:
        raise StoreError(file, f"cannot open the store: {exc}") from None
    try:
        conn.execute(f"PRAGMA busy_timeout = {int(busy_timeout_s * 1000)}")
        conn.execute("PRAGMA synchronous = FULL")
    except sqlite3.DatabaseError as exc:
        conn.close()
        raise StoreCorruptError(file, f"not a border store ({exc})") from None
    return conn


def _check(file: Path, conn: sqlite3.Connection, prior: OccupancyGrid, config: BorderConfig) -> str:
    """The store id after checking (reading only) that ``file`` is a store for ``prior``."""
    try:
        meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
        mode = conn.execute("PRAGMA journal_mode").fetchone()[0]
    except sqlite3.DatabaseError as exc:
        raise StoreCorruptError(file, f"not a border store ({exc})") from None
    if "schema_version" not in meta or "store_id" not in meta:
        raise StoreCorruptError(file, "an SQLite file, but not a border store")
    if meta["schema_version"] != str(SCHEMA_VERSION):
        raise StoreCorruptError(
            file, f"store schema {meta['schema_version']}, this version reads {SCHEMA_VERSION}"
        )
    if str(mode).lower() != "wal":
        raise StoreCorruptError(file, f"journal mode is {mode}, a border store uses wal")
    geometry, digest = map_identity(prior)
    recorded = json.loads(meta.get("map", "null"))
    if recorded != json.loads(json.dumps(geometry)):
        raise StoreMapMismatchError(
            file, f"made for another map ({recorded}), not this one ({geometry})"
        )
    if meta.get("prior_sha256") != digest:
        raise StoreMapMismatchError(
            file,
            "made for a map of the same size and origin but other cells "
            f"(SHA-256 {str(meta.get('prior_sha256'))[:12]}..., this map {digest[:12]}...)",
        )
    recorded_config = json.loads(meta.get("config", "null"))
    if recorded_config != _config_json(config):
        raise StoreConfigMismatchError(
            file, f"made with border settings {recorded_config}, not {_config_json(config)}"
        )
    return str(meta["store_id"])


def _create(file: Path, prior: OccupancyGrid, config: BorderConfig) -> None:
    """Make an empty store at ``file`` unless another process just made one."""
    file.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_temps(file.parent, name=file.name)
    tmp = file.parent / f".{file.name[:100]}.{os.getpid()}.{secrets.token_hex(8)}{TEMP_SUFFIX}"
    geometry, digest = map_identity(prior)
    meta = {
        "schema_version": str(SCHEMA_VERSION),
        "store_id": secrets.token_hex(16),
        "map": json.dumps(geometry),
        "prior_sha256": digest,
        "config": json.dumps(_config_json(config)),
        "revision": "0",
        "created_s": repr(time.time()),
    }
    try:
        conn = sqlite3.connect(tmp, isolation_level=None)
        try:
            conn.executescript(_SCHEMA)
            conn.executemany("INSERT INTO meta (key, value) VALUES (?, ?)", meta.items())
            conn.execute("PRAGMA journal_mode = WAL")
        finally:
            conn.close()
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        with contextlib.suppress(FileExistsError):
            os.link(tmp, file)
    except sqlite3.Error as exc:
        raise StoreError(file, f"cannot create the store: {exc}") from None
    except OSError as exc:
        raise StoreError(file, f"cannot create the store: {exc.strerror or exc}") from None
    finally:
        for leftover in (tmp, Path(f"{tmp}-wal"), Path(f"{tmp}-shm")):
            with contextlib.suppress(FileNotFoundError):
                leftover.unlink()
