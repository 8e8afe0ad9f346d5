"""The teach node's side of the border store (no rclpy): the store is the truth, the node's
teaching session follows it.

* :meth:`StoreLink.poll` reads the store's revision (one small query: cheap enough for a
  timer every ``store_poll_s``) and returns the new snapshot after any outside change (the web
  page, the CLI), which the node hands to its session and republishes.
* :meth:`StoreLink.push` writes what the session changed, as author ROBOT, with
  compare-and-swap against the revision the node last read: a border the person committed is
  an ``add``; ``previous`` in Start (the paper's "remove the newest border") is a ``remove``.
  A stale revision or a refused change raises the store's error (the store is unchanged); the
  node then reloads the store's borders into the session, so it never shows what the store
  does not hold.
* :meth:`StoreLink.undo` is the node's ``~/undo``: the store's undo of the last change of any
  kind and any writer.
"""

from __future__ import annotations

from collections.abc import Sequence

from virtual_borders.borders import Border
from virtual_borders.store import Author, BorderStore, Change, ChangeRefusedError, StoreSnapshot

__all__ = ["StoreLink"]


class StoreLink:
    """A store and the snapshot the node last saw of it."""

    def __init__(self, store: BorderStore) -> None:
        self.store = store
        self.synced: StoreSnapshot = store.snapshot()

    @property
    def revision(self) -> int:
        return self.synced.revision

    def poll(self) -> StoreSnapshot | None:
        """The new snapshot when the store changed since the last look, else None."""
        if self.store.revision == self.synced.revision:
            return None
        self.synced = self.store.snapshot()
        return self.synced

    def push(self, borders: Sequence[Border]) -> Change | None:
        """Store the session's ``borders``: one border appended (add) or the newest one gone
        (remove), against the synced revision. None when they are the store's already."""
        old = [b.id for b in self.synced.borders]
        new = [b.id for b in borders]
        if new == old:
            return None
        if new[:-1] == old and len(new) == len(old) + 1:
            change = self.store.add(
                borders[-1], expected_revision=self.synced.revision, author=Author.ROBOT
            )
        elif new == old[:-1]:
            change = self.store.remove(
                old[-1], expected_revision=self.synced.revision, author=Author.ROBOT
            )
        else:
            raise ChangeRefusedError(
                self.store.path, f"the robot cannot store borders {new} over {old} in one change"
            )
        self.synced = self.store.snapshot()
        return change

    def undo(self) -> Change:
        """Undo the store's last change (any kind, any writer) as author ROBOT."""
        change = self.store.undo(expected_revision=self.synced.revision, author=Author.ROBOT)
        self.synced = self.store.snapshot()
        return change
