"""The store's SQLite file: schema, creation, connection and the checks of :meth:`open`.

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
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import sqlite3
import time
from pathlib import Path

from virtual_borders.atomic import TEMP_SUFFIX, clean_stale_temps
from virtual_borders.borders.model import BorderConfig
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store.codec import config_json, map_identity
from virtual_borders.store.errors import (
    StoreConfigMismatchError,
    StoreCorruptError,
    StoreError,
    StoreMapMismatchError,
)
from virtual_borders.store.model import Author, Change, ChangeKind, ChangeState

__all__ = [
    "DEFAULT_BUSY_TIMEOUT_S",
    "SCHEMA_VERSION",
    "change_from_row",
    "check_store",
    "connect",
    "create_store",
    "meta_int",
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


def change_from_row(row: tuple[int, str, str, str, float, int | None, str | None]) -> Change:
    """The change of one ``changes`` row (revision, kind, ids, author, time_s, target, state)."""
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


def meta_int(conn: sqlite3.Connection, key: str) -> int:
    row = conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
    return int(row[0]) if row is not None else 0


def connect(file: Path, busy_timeout_s: float) -> sqlite3.Connection:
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


def check_store(
    file: Path, conn: sqlite3.Connection, prior: OccupancyGrid, config: BorderConfig
) -> str:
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
    if recorded_config != config_json(config):
        raise StoreConfigMismatchError(
            file, f"made with border settings {recorded_config}, not {config_json(config)}"
        )
    return str(meta["store_id"])


def create_store(file: Path, prior: OccupancyGrid, config: BorderConfig) -> None:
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
        "config": json.dumps(config_json(config)),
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
