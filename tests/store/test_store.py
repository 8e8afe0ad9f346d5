"""The border store: compare-and-swap, history, undo/redo, refusals, map checks."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from tests.store.conftest import square
from virtual_borders.borders import BorderConfig, BorderLayer
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store import (
    Author,
    BorderStore,
    ChangeKind,
    ChangeRefusedError,
    ChangeState,
    NothingToRedoError,
    NothingToUndoError,
    StaleRevisionError,
    StoreConfigMismatchError,
    StoreCorruptError,
    StoreMapMismatchError,
    StoreNotFoundError,
    UnknownBorderError,
    read_store,
)

A, B, C = square("a", 1.0, 2.0), square("b", 2.0, 2.0), square("c", 3.0, 2.0)


def _filled(path: Path, prior: OccupancyGrid) -> BorderStore:
    store = BorderStore.open(path, prior)
    for border in (A, B, C):
        store.add(border, expected_revision=store.revision, author=Author.CLI)
    return store


def test_new_store_is_empty_at_revision_zero(store_path: Path, prior: OccupancyGrid) -> None:
    with BorderStore.open(store_path, prior) as store:
        snap = store.snapshot()
        assert (snap.revision, snap.borders, store.history()) == (0, (), ())
        assert snap.posterior == prior and not snap.keep_off_mask().any()


def test_changes_grow_the_revision_and_match_a_layer(
    store_path: Path, prior: OccupancyGrid
) -> None:
    with _filled(store_path, prior) as store:
        snap = store.snapshot()
        assert snap.revision == 3 and snap.ids() == ("a", "b", "c")
        assert snap is store.snapshot()  # cached per revision
        expected = BorderLayer(prior, [A, B, C])
        assert snap.posterior == expected.posterior
        assert np.array_equal(snap.keepout.cells, expected.keepout_grid().cells)


def test_stale_revision_is_refused_and_changes_nothing(
    store_path: Path, prior: OccupancyGrid
) -> None:
    with _filled(store_path, prior) as store:
        with pytest.raises(StaleRevisionError) as info:
            store.remove("a", expected_revision=2, author=Author.WEB)
        assert (info.value.expected, info.value.current) == (2, 3)
        assert store.revision == 3 and store.snapshot().ids() == ("a", "b", "c")
        assert len(store.history()) == 3


def test_two_handles_see_each_other(store_path: Path, prior: OccupancyGrid) -> None:
    with _filled(store_path, prior) as one, BorderStore.open(store_path, prior) as two:
        rev = two.revision
        one.remove("b", expected_revision=rev, author=Author.CLI)
        with pytest.raises(StaleRevisionError):
            two.remove("c", expected_revision=rev, author=Author.WEB)
        assert two.snapshot().ids() == ("a", "c")


def test_undo_redo_of_a_removal(store_path: Path, prior: OccupancyGrid) -> None:
    with _filled(store_path, prior) as store:
        store.remove("b", expected_revision=3, author=Author.WEB)
        undo = store.undo(expected_revision=4, author=Author.CLI)
        assert (undo.kind, undo.target_revision, undo.border_ids) == (ChangeKind.UNDO, 4, ("b",))
        assert store.snapshot().ids() == ("a", "b", "c")  # back at its place
        redo = store.redo(expected_revision=5, author=Author.ROBOT)
        assert redo.kind is ChangeKind.REDO and store.snapshot().ids() == ("a", "c")
        states = [c.state for c in store.history()]
        assert states == [ChangeState.DONE] * 4 + [None, None]


def test_undo_walks_back_any_kind_and_a_new_change_clears_redo(
    store_path: Path, prior: OccupancyGrid
) -> None:
    with _filled(store_path, prior) as store:
        store.rename("a", "Rug", "by the sofa", expected_revision=3, author=Author.WEB)
        moved = np.array([[1.0, 2.0], [1.5, 2.0], [1.4, 2.4], [1.0, 2.4]])  # one vertex moved
        store.replace_points("a", moved, expected_revision=4, author=Author.WEB)
        assert store.snapshot().get("a").name == "Rug"  # type: ignore[union-attr]
        store.undo(expected_revision=5, author=Author.CLI)
        store.undo(expected_revision=6, author=Author.CLI)
        a = store.snapshot().get("a")
        assert a is not None and a.name == "a" and a.same_as(A)
        store.undo(expected_revision=7, author=Author.CLI)  # the add of c
        assert store.snapshot().ids() == ("a", "b")
        store.redo(expected_revision=8, author=Author.CLI)
        assert store.snapshot().ids() == ("a", "b", "c")
        store.remove("c", expected_revision=9, author=Author.CLI)
        with pytest.raises(NothingToRedoError):
            store.redo(expected_revision=10, author=Author.CLI)
        dropped = [c.revision for c in store.history() if c.state is ChangeState.DROPPED]
        assert dropped == [4, 5]
        sizes = [len(BorderLayer(prior, store.borders_at(rev))) for rev in range(11)]
        assert sizes == [0, 1, 2, 3, 3, 3, 3, 3, 2, 3, 2]  # every revision rebuilds
        assert [b.id for b in store.borders_at(2)] == ["a", "b"]
        assert store.borders_at(5)[0].name == "Rug"


def test_nothing_to_undo(store_path: Path, prior: OccupancyGrid) -> None:
    with BorderStore.open(store_path, prior) as store, pytest.raises(NothingToUndoError):
        store.undo(expected_revision=0, author=Author.CLI)


def test_refused_changes_leave_the_store(store_path: Path, prior: OccupancyGrid) -> None:
    with _filled(store_path, prior) as store:
        with pytest.raises(ChangeRefusedError, match="exists"):
            store.add(A, expected_revision=3, author=Author.CLI)
        with pytest.raises(UnknownBorderError, match="'zz'"):
            store.remove("zz", expected_revision=3, author=Author.CLI)
        inside_a = square("d", 1.1, 2.1, 0.2)  # its L* lies in a's keep-off area
        with pytest.raises(ChangeRefusedError, match="does not fit"):
            store.add(inside_a, expected_revision=3, author=Author.CLI)
        with pytest.raises(ChangeRefusedError):
            store.replace_points(
                "a", [[1.0, 2.0], [1.4, 2.0]], expected_revision=3, author=Author.CLI
            )
        assert store.revision == 3 and len(store.history()) == 3


def test_map_mismatch_is_refused_and_the_store_untouched(
    store_path: Path, prior: OccupancyGrid
) -> None:
    _filled(store_path, prior).close()
    before = store_path.read_bytes()
    cells = prior.cells.copy()
    cells[5, 5] = 100 if cells[5, 5] != 100 else 0
    with pytest.raises(StoreMapMismatchError, match="other cells"):
        BorderStore.open(store_path, prior.with_cells(cells))
    moved = OccupancyGrid(prior.cells, prior.resolution * 2, prior.origin)
    with pytest.raises(StoreMapMismatchError, match="another map"):
        BorderStore.open(store_path, moved)
    with pytest.raises(StoreConfigMismatchError, match="max_extension_m"):
        BorderStore.open(store_path, prior, config=BorderConfig(max_extension_m=2.0))
    assert store_path.read_bytes() == before
    assert read_store(store_path).revision == 3


def test_not_a_store(tmp_path: Path, prior: OccupancyGrid) -> None:
    junk = tmp_path / "junk.vbstore"
    junk.write_bytes(b"not sqlite at all, " * 100)
    with pytest.raises(StoreCorruptError, match="not a border store"):
        BorderStore.open(junk, prior)
    assert junk.read_bytes() == b"not sqlite at all, " * 100
    other = tmp_path / "other.vbstore"
    sqlite3.connect(other).execute("CREATE TABLE t (x)").connection.commit()
    before = other.read_bytes()
    with pytest.raises(StoreCorruptError, match="not a border store"):
        BorderStore.open(other, prior)
    assert other.read_bytes() == before
    with pytest.raises(StoreNotFoundError):
        BorderStore.open(tmp_path / "none.vbstore", prior, create=False)
    assert not (tmp_path / "none.vbstore").exists()


def test_read_store_and_history_limit(store_path: Path, prior: OccupancyGrid) -> None:
    with _filled(store_path, prior) as store:
        assert [c.revision for c in store.history(limit=2)] == [2, 3]
    contents = read_store(store_path)
    assert contents.revision == 3 and [b.id for b in contents.borders] == ["a", "b", "c"]
    assert contents.snapshot(prior).posterior == BorderLayer(prior, [A, B, C]).posterior
    assert {c.author for c in contents.history} == {Author.CLI}
