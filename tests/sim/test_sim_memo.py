"""IdentityMemo: values found again by the identity of the objects they were made from."""

from __future__ import annotations

import doctest

from virtual_borders.sim import memo
from virtual_borders.sim.memo import IdentityMemo


def test_the_modules_examples() -> None:
    assert doctest.testmod(memo).failed == 0


def test_equal_objects_that_are_not_the_same_get_their_own_value() -> None:
    cache: IdentityMemo[int] = IdentityMemo(4)
    a, b = [1, 2], [1, 2]  # equal, not identical
    assert cache.get((a,), lambda: 1) == 1
    assert cache.get((b,), lambda: 2) == 2
    assert cache.get((a,), lambda: 99) == 1 and cache.get((b,), lambda: 99) == 2


def test_it_holds_its_objects_so_an_identity_is_not_reused_while_cached() -> None:
    cache: IdentityMemo[str] = IdentityMemo(4)
    cache.get((object(),), lambda: "first")  # the object lives on in the memo
    assert cache.get((object(),), lambda: "second") == "second"


def test_a_full_memo_forgets_everything_and_makes_anew() -> None:
    cache: IdentityMemo[int] = IdentityMemo(2)
    a, b, c = object(), object(), object()
    cache.get((a,), lambda: 1)
    cache.get((b,), lambda: 2)
    assert cache.get((c,), lambda: 3) == 3  # full: cleared, then c
    assert cache.get((a,), lambda: 10) == 10 and cache.get((c,), lambda: 30) == 3
