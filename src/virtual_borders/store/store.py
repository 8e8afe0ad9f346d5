"""One border store per map: an SQLite file that every writer (CLI, web page, robot) changes.

The schema is in :mod:`.schema`; what each change does is in :mod:`.plans` (pure functions of
the border list) and how it is read and written in :mod:`.rows` (SQL); this module holds the
API, the locking and the transactions.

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
import sqlite3
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.borders.layer import BorderLayer
from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig
from virtual_borders.errors import BorderError
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store import plans, rows
from virtual_borders.store.codec import apply_delta
from virtual_borders.store.errors import (
    ChangeRefusedError,
    StaleRevisionError,
    StoreCorruptError,
    StoreError,
    StoreNotFoundError,
)
from virtual_borders.store.model import Author, Change, ChangeState, StoreSnapshot
from virtual_borders.store.schema import (
    DEFAULT_BUSY_TIMEOUT_S,
    check_store,
    connect,
    create_store,
    meta_int,
)

__all__ = ["BorderStore", "LockedStore"]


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
            create_store(file, prior, config)
        conn = connect(file, busy_timeout_s)
        try:
            store_id = check_store(file, conn, prior, config)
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
            return meta_int(self._conn, "revision")

    def snapshot(self) -> StoreSnapshot:
        """The current revision's borders (cached: the same object until the next change)."""
        with self._lock, self._read():
            return self._snapshot_in_txn()

    def _snapshot_in_txn(self) -> StoreSnapshot:
        revision = meta_int(self._conn, "revision")
        cached = self._cache
        if cached is not None and cached.revision == revision:
            return cached
        borders = self._current_borders()
        snap = StoreSnapshot(self._store_id, revision, tuple(borders), self._prior, self._config)
        self._cache = snap
        return snap

    def history(self, *, limit: int | None = None) -> tuple[Change, ...]:
        """The changes, oldest first; with ``limit`` only the newest ``limit`` of them."""
        with self._lock:
            return rows.history(self._conn, limit)

    def borders_at(self, revision: int) -> tuple[Border, ...]:
        """The borders of an earlier (or the current) ``revision``, rebuilt from the history.

        Raises :class:`StoreError` for a revision the store does not have.
        """
        with self._lock, self._read():
            return self._borders_at_in_txn(revision)

    def _borders_at_in_txn(self, revision: int) -> tuple[Border, ...]:
        return rows.borders_at(self._conn, self._path, revision)

    def can_undo(self) -> bool:
        """True when there is a change that :meth:`undo` would reverse."""
        with self._lock:
            return rows.stack_top(self._conn, ChangeState.DONE) is not None

    def can_redo(self) -> bool:
        """True when there is an undone change that :meth:`redo` would re-apply."""
        with self._lock:
            return rows.stack_top(self._conn, ChangeState.UNDONE) is not None

    # -- changes -----------------------------------------------------------------------------
    def add(self, border: Border, *, expected_revision: int, author: Author) -> Change:
        """Append ``border`` (applied after every other one)."""
        return self._change(
            expected_revision, author, lambda b: plans.plan_add(self._path, b, border)
        )

    def remove(self, border_id: str, *, expected_revision: int, author: Author) -> Change:
        """Remove border ``border_id`` (undo puts it back at its place)."""
        return self._change(
            expected_revision, author, lambda b: plans.plan_remove(self._path, b, border_id)
        )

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
        return self._change(
            expected_revision,
            author,
            lambda b: plans.plan_rename(self._path, b, border_id, name, note),
        )

    def replace_points(
        self,
        border_id: str,
        points: Sequence[Sequence[float]] | npt.NDArray[np.float64],
        *,
        expected_revision: int,
        author: Author,
    ) -> Change:
        """Give border ``border_id`` new ``points`` (N, 2, map metres; same kind, same L*):
        moving a vertex. The layer must stay valid."""
        return self._change(
            expected_revision,
            author,
            lambda b: plans.plan_points(self._path, b, border_id, points),
        )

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
        return self._change(
            expected_revision, author, lambda b: plans.plan_import(b, new), hooks=_hooks
        )

    def undo(self, *, expected_revision: int, author: Author) -> Change:
        """Reverse the newest change still in effect, of any kind and any writer."""
        return self._change(
            expected_revision,
            author,
            lambda _b: plans.plan_undo(self._path, rows.stack_top(self._conn, ChangeState.DONE)),
        )

    def redo(self, *, expected_revision: int, author: Author) -> Change:
        """Re-apply the change the last undo reversed (none after a new change)."""
        return self._change(
            expected_revision,
            author,
            lambda _b: plans.plan_redo(self._path, rows.stack_top(self._conn, ChangeState.UNDONE)),
        )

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
        return rows.current_borders(self._conn)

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
        make: Callable[[list[Border]], plans.Plan],
        *,
        hooks: bool = True,
    ) -> Change:
        if not isinstance(author, Author):
            raise StoreError(self._path, f"author must be an Author, got {author!r}")
        with self._lock:
            if hooks and self.before_change is not None:
                self.before_change(self)
            with self._write_transaction() as conn:
                current = meta_int(conn, "revision")
                if current != expected_revision:
                    raise StaleRevisionError(self._path, expected_revision, current)
                borders = self._current_borders()
                plan = make(borders)
                try:
                    new = apply_delta(borders, plan.removed, plan.added)
                except ValueError as exc:
                    raise StoreCorruptError(self._path, f"history does not fit: {exc}") from None
                layer = self._validated(new)
                change = rows.commit_change(conn, current + 1, author, plan, new)
            snap = StoreSnapshot(
                self._store_id, change.revision, tuple(new), self._prior, self._config
            )
            snap._layer.append(layer)
            self._cache = snap
            if hooks and self.after_change is not None:
                self.after_change(self)
        return change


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
        return rows.exported_revision(self._store._conn)

    def mark_exported(self, revision: int) -> None:
        """Record that the GeoJSON export of ``revision`` completed."""
        rows.mark_exported(self._store._conn, revision)
