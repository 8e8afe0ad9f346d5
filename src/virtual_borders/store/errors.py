"""The store's errors: all :class:`~virtual_borders.errors.VirtualBordersError`, with context.

Adapters map them: :class:`StaleRevisionError` is HTTP 412 in the web API, exit status 2 in
the CLI and ``success: false`` on the node's services; the others are 404/409-like refusals.
"""

from __future__ import annotations

from pathlib import Path

from virtual_borders.errors import VirtualBordersError

__all__ = [
    "ChangeRefusedError",
    "NothingToRedoError",
    "NothingToUndoError",
    "StaleRevisionError",
    "StoreConfigMismatchError",
    "StoreCorruptError",
    "StoreError",
    "StoreMapMismatchError",
    "StoreNotFoundError",
    "UnknownBorderError",
]


class StoreError(VirtualBordersError):
    """A border store cannot be opened, or a change to it is refused; it is left unchanged."""

    def __init__(self, path: Path | str, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class StoreNotFoundError(StoreError):
    """There is no store at the path and it was not to be created."""


class StoreCorruptError(StoreError):
    """The file is not a border store (another SQLite file, garbage, a newer schema)."""


class StoreMapMismatchError(StoreError):
    """The store was made for another prior map (size, resolution, origin or cells differ)."""


class StoreConfigMismatchError(StoreError):
    """The store was made with other border settings that change how borders are drawn."""


class StaleRevisionError(StoreError):
    """A change was made against ``expected`` but the store is at ``current`` (compare-and-swap
    failed): read again and retry, nothing was changed."""

    def __init__(self, path: Path | str, expected: int, current: int) -> None:
        self.expected = expected
        self.current = current
        super().__init__(
            path,
            f"the borders changed meanwhile: the change was made against revision {expected}, "
            f"the store is at revision {current}; nothing was changed",
        )


class UnknownBorderError(StoreError):
    """No border has the requested id."""

    def __init__(self, path: Path | str, border_id: str, known: tuple[str, ...]) -> None:
        self.border_id = border_id
        shown = ", ".join(known[:20]) + (", ..." if len(known) > 20 else "") or "none"
        super().__init__(path, f"no border with id {border_id!r} (borders: {shown})")


class ChangeRefusedError(StoreError):
    """The change would make the border layer invalid (a duplicate id, a border that cannot be
    applied, a later border that no longer fits)."""


class NothingToUndoError(StoreError):
    """Undo with no change left to undo."""


class NothingToRedoError(StoreError):
    """Redo with no undone change (a new change clears what could be redone)."""
