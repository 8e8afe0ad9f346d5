"""Reading a store without a prior map and without writing anything."""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path

from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store.codec import border_from_json, map_identity
from virtual_borders.store.errors import (
    StoreCorruptError,
    StoreError,
    StoreMapMismatchError,
    StoreNotFoundError,
)
from virtual_borders.store.model import Change, StoreSnapshot
from virtual_borders.store.schema import DEFAULT_BUSY_TIMEOUT_S, SCHEMA_VERSION, change_from_row

__all__ = ["StoreContents", "read_store"]


@dataclass(frozen=True)
class StoreContents:
    """What :func:`read_store` read: a store's id, revision, borders, history and map."""

    path: Path
    store_id: str
    revision: int
    borders: tuple[Border, ...]
    history: tuple[Change, ...]
    map_geometry: dict[str, object]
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
        tuple(change_from_row(row) for row in changes),
        json.loads(meta["map"]),
        str(meta["prior_sha256"]),
    )
