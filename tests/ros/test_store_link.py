"""The node's link to the border store: the robot's changes with compare-and-swap as ROBOT,
outside changes seen by polling the revision, undo through the store."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.store.conftest import square
from virtual_borders.data.examples import example_map_path
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.io import load_map
from virtual_borders.ros.store_link import StoreLink
from virtual_borders.store import (
    Author,
    BorderStore,
    ChangeKind,
    ChangeRefusedError,
    StaleRevisionError,
)

pytestmark = pytest.mark.ros

A, B = square("a", 1.0, 2.0), square("b", 2.0, 2.0)


@pytest.fixture
def prior() -> OccupancyGrid:
    return load_map(example_map_path())


def test_the_robots_add_and_remove_are_stored_as_robot(
    tmp_path: Path, prior: OccupancyGrid
) -> None:
    link = StoreLink(BorderStore.open(tmp_path / "b.vbstore", prior))
    assert link.push(()) is None  # nothing changed
    added = link.push((A,))
    assert added is not None
    assert (added.kind, added.author, added.revision) == (ChangeKind.ADD, Author.ROBOT, 1)
    link.push((A, B))
    removed = link.push((A,))  # "previous" in Start: the newest border goes
    assert removed is not None
    assert (removed.kind, removed.border_ids) == (ChangeKind.REMOVE, ("b",))
    assert [b.id for b in link.store.snapshot().borders] == ["a"]
    with pytest.raises(ChangeRefusedError):
        link.push((B,))  # not one add or one remove


def test_a_stale_change_is_refused_and_polling_sees_the_outside_change(
    tmp_path: Path, prior: OccupancyGrid
) -> None:
    path = tmp_path / "b.vbstore"
    link = StoreLink(BorderStore.open(path, prior))
    with BorderStore.open(path, prior) as web:  # another writer, another handle
        web.add(A, expected_revision=0, author=Author.WEB)
        with pytest.raises(StaleRevisionError):
            link.push((B,))  # the robot read revision 0
        assert [b.id for b in web.snapshot().borders] == ["a"]  # unchanged
    snap = link.poll()
    assert snap is not None
    assert (snap.revision, [b.id for b in snap.borders]) == (1, ["a"])
    assert link.poll() is None
    assert link.push((A, B)) is not None  # on top of the synced revision


def test_undo_reverses_the_last_change_of_any_writer(tmp_path: Path, prior: OccupancyGrid) -> None:
    path = tmp_path / "b.vbstore"
    link = StoreLink(BorderStore.open(path, prior))
    link.push((A,))
    with BorderStore.open(path, prior) as web:
        web.remove("a", expected_revision=1, author=Author.WEB)
    link.poll()
    change = link.undo()  # the web's removal comes back
    assert (change.kind, change.author, change.target_revision) == (
        ChangeKind.UNDO,
        Author.ROBOT,
        2,
    )
    assert [b.id for b in link.synced.borders] == ["a"]
