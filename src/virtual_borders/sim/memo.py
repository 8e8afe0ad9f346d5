"""What is built once per object: a small memo keyed by the identity of the objects a value
is made from (immutable scenarios, worlds, camera configs), holding them alive so that an
identity is never reused while its entry stands, and cleared whole when full.

>>> memo: IdentityMemo[int] = IdentityMemo(2)
>>> a, b = object(), object()
>>> memo.get((a,), lambda: 1), memo.get((a,), lambda: 2), memo.get((a, None), lambda: 3)
(1, 1, 3)
>>> memo.get((b,), lambda: 4), memo.get((a,), lambda: 5)  # full at b: cleared, then a anew
(4, 5)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

__all__ = ["IdentityMemo"]

V = TypeVar("V")


class IdentityMemo(Generic[V]):
    """Values made by ``make`` for tuples of objects, found again by the objects' identity
    (``is``, not ``==``); at most ``max_entries`` at once (more: all are forgotten)."""

    def __init__(self, max_entries: int) -> None:
        self.max_entries = max_entries
        self._entries: dict[tuple[int, ...], tuple[tuple[object, ...], V]] = {}

    def get(self, objects: tuple[object, ...], make: Callable[[], V]) -> V:
        """The value for ``objects``, made by ``make()`` the first time."""
        key = tuple(id(o) for o in objects)
        hit = self._entries.get(key)
        if hit is not None and all(a is b for a, b in zip(hit[0], objects, strict=True)):
            return hit[1]
        if len(self._entries) >= self.max_entries:
            self._entries.clear()
        value = make()
        self._entries[key] = (objects, value)
        return value
