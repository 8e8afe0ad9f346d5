"""The store's rows (see :mod:`.store` and :mod:`.schema`): reading the borders, the history
and the undo stacks, and writing one change, each on a connection inside a transaction the
caller holds. Nothing here locks or begins a transaction.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from virtual_borders.borders.model import Border
from virtual_borders.store.codec import (
    apply_delta,
    border_from_json,
    border_to_json,
    dump_slots,
    load_slots,
)
from virtual_borders.store.errors import StoreError
from virtual_borders.store.model import Author, Change, ChangeState
from virtual_borders.store.plans import Plan, StackTop
from virtual_borders.store.schema import change_from_row, meta_int

__all__ = [
    "borders_at",
    "commit_change",
    "current_borders",
    "exported_revision",
    "history",
    "mark_exported",
    "stack_top",
]

_CHANGE_COLUMNS = "revision, kind, border_ids, author, time_s, target, state"


def current_borders(conn: sqlite3.Connection) -> list[Border]:
    """The borders of the current revision, in order."""
    rows = conn.execute("SELECT data FROM borders ORDER BY position").fetchall()
    return [border_from_json(json.loads(data)) for (data,) in rows]


def borders_at(conn: sqlite3.Connection, path: Path, revision: int) -> tuple[Border, ...]:
    """The borders of ``revision``, rebuilt by reversing the deltas of every later change;
    :class:`StoreError` for a revision the store does not have."""
    current = meta_int(conn, "revision")
    if not 0 <= revision <= current:
        raise StoreError(path, f"no revision {revision} (store is at {current})")
    borders = current_borders(conn)
    rows = conn.execute(
        "SELECT removed, added FROM changes WHERE revision > ? ORDER BY revision DESC",
        (revision,),
    ).fetchall()
    for removed, added in rows:
        borders = apply_delta(borders, load_slots(added), load_slots(removed))
    return tuple(borders)


def history(conn: sqlite3.Connection, limit: int | None) -> tuple[Change, ...]:
    """The changes, oldest first; with ``limit`` only the newest ``limit`` of them."""
    sql = f"SELECT {_CHANGE_COLUMNS} FROM changes"
    if limit is None:
        rows = conn.execute(sql + " ORDER BY revision").fetchall()
    else:
        rows = conn.execute(sql + " ORDER BY revision DESC LIMIT ?", (max(0, limit),)).fetchall()
        rows = rows[::-1]
    return tuple(change_from_row(row) for row in rows)


def stack_top(conn: sqlite3.Connection, state: ChangeState) -> StackTop | None:
    """The newest ``DONE`` change (what undo reverses) or the oldest ``UNDONE`` one (what redo
    re-applies), or None."""
    order = "DESC" if state is ChangeState.DONE else "ASC"
    row = conn.execute(
        "SELECT revision, border_ids, removed, added FROM changes WHERE state = ? "
        f"ORDER BY revision {order} LIMIT 1",
        (state.value,),
    ).fetchone()
    if row is None:
        return None
    revision, ids, removed, added = row
    return int(revision), tuple(json.loads(ids)), load_slots(removed), load_slots(added)


def commit_change(
    conn: sqlite3.Connection, revision: int, author: Author, plan: Plan, borders: list[Border]
) -> Change:
    """Write ``borders`` (the result of ``plan``), the history row of ``plan`` as ``revision``
    and the new revision; an editing change drops the redo stack, an undo/redo moves its
    target's state. The caller commits."""
    conn.execute("DELETE FROM borders")
    conn.executemany(
        "INSERT INTO borders (position, id, data) VALUES (?, ?, ?)",
        [(i, b.id, json.dumps(border_to_json(b))) for i, b in enumerate(borders)],
    )
    editing = plan.target is None
    if editing:
        conn.execute(
            "UPDATE changes SET state = ? WHERE state = ?",
            (ChangeState.DROPPED.value, ChangeState.UNDONE.value),
        )
    else:
        assert plan.target_state is not None
        conn.execute(
            "UPDATE changes SET state = ? WHERE revision = ?",
            (plan.target_state.value, plan.target),
        )
    now_s = time.time()
    state = ChangeState.DONE if editing else None
    conn.execute(
        f"INSERT INTO changes ({_CHANGE_COLUMNS}, removed, added) "
        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
        (
            revision,
            plan.kind.value,
            json.dumps(list(plan.border_ids)),
            author.value,
            now_s,
            plan.target,
            None if state is None else state.value,
            dump_slots(plan.removed),
            dump_slots(plan.added),
        ),
    )
    conn.execute("UPDATE meta SET value = ? WHERE key = 'revision'", (str(revision),))
    return Change(revision, plan.kind, plan.border_ids, author, now_s, plan.target, state)


def exported_revision(conn: sqlite3.Connection) -> int:
    """The revision whose GeoJSON export last completed (-1: none)."""
    row = conn.execute("SELECT value FROM meta WHERE key = 'exported'").fetchone()
    return int(row[0]) if row is not None else -1


def mark_exported(conn: sqlite3.Connection, revision: int) -> None:
    """Record that the GeoJSON export of ``revision`` completed."""
    conn.execute(
        "INSERT INTO meta (key, value) VALUES ('exported', ?) "
        "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
        (str(revision),),
    )
