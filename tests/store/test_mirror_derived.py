"""F.geojson <-> F.vbstore, and the derived files stamped with their revision."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.store.conftest import square
from virtual_borders.borders import BorderLayer, load_borders, save_borders
from virtual_borders.borders.geojson import load_borders_document
from virtual_borders.errors import BordersFileError
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.io import load_map
from virtual_borders.store import (
    Author,
    ChangeKind,
    GeoJsonMirror,
    open_geojson,
    read_stamp,
    read_store,
    store_path_for,
    write_derived,
)

A, B = square("a", 1.0, 2.0), square("b", 2.0, 2.0)


def test_store_path_for() -> None:
    assert store_path_for("x/house.borders.geojson") == Path("x/house.borders.vbstore")
    assert store_path_for("x/s.vbstore") == Path("x/s.vbstore")


def test_first_use_imports_and_every_change_exports(tmp_path: Path, prior: OccupancyGrid) -> None:
    f = tmp_path / "b.geojson"
    save_borders(f, [A], prior)  # an old file: no stamp
    with open_geojson(f, prior) as store:
        assert store.snapshot().ids() == ("a",)
        (imported,) = store.history()
        assert (imported.kind, imported.author) == (ChangeKind.IMPORT, Author.FILE)
        store.add(B, expected_revision=1, author=Author.WEB)
    doc = load_borders_document(f)
    assert [b.id for b in doc.borders] == ["a", "b"]
    assert doc.stamp is not None and doc.stamp.revision == 2


def test_outside_edit_is_imported_as_a_change(tmp_path: Path, prior: OccupancyGrid) -> None:
    f = tmp_path / "b.geojson"
    with open_geojson(f, prior) as store:
        store.add(A, expected_revision=0, author=Author.CLI)
        store.add(B, expected_revision=1, author=Author.CLI)
        save_borders(f, [B], prior)  # a hand edit / git checkout while the store is open
        with pytest.raises(Exception, match="revision 2, the store is at revision 3"):
            store.remove("b", expected_revision=2, author=Author.CLI)
        assert store.snapshot().ids() == ("b",)
        store.undo(expected_revision=3, author=Author.CLI)  # the import is undoable
        assert store.snapshot().ids() == ("a", "b")
    assert [b.id for b in load_borders(f)] == ["a", "b"]


def test_old_copy_of_own_export_counts_as_an_edit(tmp_path: Path, prior: OccupancyGrid) -> None:
    f = tmp_path / "b.geojson"
    with open_geojson(f, prior) as store:
        store.add(A, expected_revision=0, author=Author.CLI)
        old = f.read_bytes()  # revision 1, as git would keep it
        store.add(B, expected_revision=1, author=Author.CLI)
    f.write_bytes(old)  # git checkout of the old version
    with open_geojson(f, prior) as store:
        assert store.snapshot().ids() == ("a",) and store.history()[-1].kind is ChangeKind.IMPORT


def test_export_left_behind_by_a_crash_is_brought_up_to_date(
    tmp_path: Path, prior: OccupancyGrid
) -> None:
    f = tmp_path / "b.geojson"
    with open_geojson(f, prior) as store:
        store.add(A, expected_revision=0, author=Author.CLI)
        store.after_change = None  # as if killed after the commit, before the export
        store.add(B, expected_revision=1, author=Author.CLI)
    assert [b.id for b in load_borders(f)] == ["a"]
    with open_geojson(f, prior) as store:
        assert store.snapshot().ids() == ("a", "b") and store.revision == 2  # no import
    assert [b.id for b in load_borders(f)] == ["a", "b"]


def test_a_bad_geojson_is_refused_before_anything_is_written(
    tmp_path: Path, prior: OccupancyGrid
) -> None:
    f = tmp_path / "b.geojson"
    f.write_text("{broken")
    with pytest.raises(BordersFileError, match="not valid JSON"):
        open_geojson(f, prior)
    assert not store_path_for(f).exists() and f.read_text() == "{broken"


def test_mirror_export_skips_an_outside_edit(tmp_path: Path, prior: OccupancyGrid) -> None:
    f = tmp_path / "b.geojson"
    with open_geojson(f, prior) as store:
        store.add(A, expected_revision=0, author=Author.CLI)
        save_borders(f, [B], prior)
        GeoJsonMirror(f).export(store)
        assert [b.id for b in load_borders(f)] == ["b"]  # not overwritten: imported next


def test_derived_files_are_stamped_and_match(tmp_path: Path, prior: OccupancyGrid) -> None:
    out = tmp_path / "out"
    with open_geojson(tmp_path / "b.geojson", prior) as store:
        for rev, border in enumerate((A, B)):
            store.add(border, expected_revision=rev, author=Author.CLI)
            files = write_derived(store.snapshot(), out)
            assert files.written and files.stamp.revision == rev + 1
        stale = write_derived(read_store(store.path).snapshot(prior), out)
        assert not stale.written
        for rev in range(3, 7):  # old images are collected
            store.undo(expected_revision=store.revision, author=Author.CLI) if rev < 5 else None
            write_derived(store.snapshot(), out)
        names = sorted(p.name for p in out.iterdir())
    assert names.count("keepout.yaml") == 1 and not [n for n in names if n.endswith(".r1.pgm")]
    stamp = read_stamp(out / "keepout.yaml")
    assert stamp == read_stamp(out / "map.yaml") and stamp is not None and stamp.revision == 4
    text = (out / "keepout.yaml").read_text()
    assert "image: keepout.r4.pgm" in text and "store_revision: 4" in text
    assert (load_map(out / "keepout.yaml").cells == 0).all()
    assert load_map(out / "map.yaml") == prior
    assert json.loads((out / "borders.geojson").read_text())["features"] == []


def test_derived_older_revision_never_replaces_newer(tmp_path: Path, prior: OccupancyGrid) -> None:
    out = tmp_path / "out"
    with open_geojson(tmp_path / "b.geojson", prior) as store:
        store.add(A, expected_revision=0, author=Author.CLI)
        old = store.snapshot()
        store.add(B, expected_revision=1, author=Author.CLI)
        write_derived(store.snapshot(), out)
        assert not write_derived(old, out).written
    mask = load_map(out / "keepout.yaml")
    want = BorderLayer(prior, [A, B]).keepout_grid()
    assert np.array_equal(mask.cells, want.cells)


def test_derived_geojson_left_behind_is_rewritten(tmp_path: Path, prior: OccupancyGrid) -> None:
    out = tmp_path / "out"
    with open_geojson(tmp_path / "b.geojson", prior) as store:
        store.add(A, expected_revision=0, author=Author.CLI)
        write_derived(store.snapshot(), out)
        old = (out / "borders.geojson").read_bytes()
        store.add(B, expected_revision=1, author=Author.CLI)
        write_derived(store.snapshot(), out)
        (out / "borders.geojson").write_bytes(old)  # as if killed before the GeoJSON was written
        assert write_derived(store.snapshot(), out).written
    assert [b.id for b in load_borders(out / "borders.geojson")] == ["a", "b"]
