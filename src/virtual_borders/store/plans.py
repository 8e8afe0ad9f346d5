"""What each change of the store does, as a :class:`Plan` (see :mod:`.store`).

A plan is computed inside the change's write transaction from the borders as they are then:
which borders it removes and adds at which positions (the delta every history row stores), and
for an undo/redo which change it reverses or re-applies. Plain functions of the border list:
nothing here touches the database. A change that cannot be made (an unknown id, a duplicate,
a renamed or moved border the border type refuses, nothing to undo) raises the store's error.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.borders.layer import border_ids, border_index
from virtual_borders.borders.model import Border
from virtual_borders.errors import BorderError
from virtual_borders.store.codec import Slots
from virtual_borders.store.errors import (
    ChangeRefusedError,
    NothingToRedoError,
    NothingToUndoError,
    UnknownBorderError,
)
from virtual_borders.store.model import ChangeKind, ChangeState

__all__ = [
    "Plan",
    "StackTop",
    "plan_add",
    "plan_import",
    "plan_points",
    "plan_redo",
    "plan_remove",
    "plan_rename",
    "plan_undo",
    "position",
]

#: The newest DONE (or oldest UNDONE) change: revision, border ids, removed and added slots.
StackTop = tuple[int, tuple[str, ...], Slots, Slots]


@dataclass(frozen=True)
class Plan:
    """What a change will do: computed inside the transaction from the current borders.

    Attributes:
        kind: the change's kind.
        border_ids: the borders it touches.
        removed: (position, border) slots it takes out.
        added: (position, border) slots it puts in (ascending positions).
        target: for an undo/redo, the revision of the change it reverses/re-applies.
        target_state: the new state of ``target``.
    """

    kind: ChangeKind
    border_ids: tuple[str, ...]
    removed: Slots
    added: Slots
    target: int | None = None
    target_state: ChangeState | None = None


def position(path: Path, borders: Sequence[Border], border_id: str) -> int:
    """Where ``border_id`` is in ``borders``; :class:`UnknownBorderError` when it is not."""
    index = border_index(borders, border_id)
    if index is None:
        raise UnknownBorderError(path, border_id, border_ids(borders))
    return index


def _replaced(path: Path, make: Callable[[], Border]) -> Border:
    """``make()``, a changed border; one it refuses (bad points) is a ChangeRefusedError."""
    try:
        return make()
    except (BorderError, TypeError, ValueError) as exc:
        raise ChangeRefusedError(path, str(exc)) from None


def plan_add(path: Path, borders: Sequence[Border], border: Border) -> Plan:
    """Append ``border`` (applied after every other one)."""
    if border_index(borders, border.id) is not None:
        raise ChangeRefusedError(path, f"a border with id {border.id} exists")
    return Plan(ChangeKind.ADD, (border.id,), [], [(len(borders), border)])


def plan_remove(path: Path, borders: Sequence[Border], border_id: str) -> Plan:
    """Remove ``border_id`` (its slot is kept, so undo puts it back at its place)."""
    pos = position(path, borders, border_id)
    return Plan(ChangeKind.REMOVE, (border_id,), [(pos, borders[pos])], [])


def plan_rename(
    path: Path, borders: Sequence[Border], border_id: str, name: str, note: str | None
) -> Plan:
    """A new name (and, unless ``note`` is None, a new note) for ``border_id``."""
    pos = position(path, borders, border_id)
    old = borders[pos]
    new_note = old.note if note is None else note
    new = _replaced(path, lambda: dataclasses.replace(old, name=name, note=new_note))
    return Plan(ChangeKind.RENAME, (border_id,), [(pos, old)], [(pos, new)])


def plan_points(
    path: Path,
    borders: Sequence[Border],
    border_id: str,
    points: Sequence[Sequence[float]] | npt.NDArray[np.float64],
) -> Plan:
    """New points (N, 2, map metres) for ``border_id``: same kind, same L*."""
    pos = position(path, borders, border_id)
    old = borders[pos]
    new = _replaced(
        path, lambda: dataclasses.replace(old, points=np.array(points, dtype=np.float64))
    )
    return Plan(ChangeKind.UPDATE, (border_id,), [(pos, old)], [(pos, new)])


def plan_import(current: Sequence[Border], new: Sequence[Border]) -> Plan:
    """Every border replaced by ``new`` (undo brings the old set back)."""
    ids = tuple(dict.fromkeys([b.id for b in current] + [b.id for b in new]))
    return Plan(ChangeKind.IMPORT, ids, list(enumerate(current)), list(enumerate(new)))


def plan_undo(path: Path, top: StackTop | None) -> Plan:
    """Reverse ``top``, the newest change still in effect."""
    if top is None:
        raise NothingToUndoError(path, "nothing to undo")
    revision, ids, removed, added = top
    return Plan(ChangeKind.UNDO, ids, added, removed, revision, target_state=ChangeState.UNDONE)


def plan_redo(path: Path, top: StackTop | None) -> Plan:
    """Re-apply ``top``, the change the last undo reversed."""
    if top is None:
        raise NothingToRedoError(path, "nothing to redo")
    revision, ids, removed, added = top
    return Plan(ChangeKind.REDO, ids, removed, added, revision, target_state=ChangeState.DONE)
