"""Invariants of a store and the files derived from it, checked after concurrency and kills."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from virtual_borders.borders import Border, BorderLayer
from virtual_borders.borders.geojson import load_borders_document
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.io import load_map
from virtual_borders.store import BorderStore, read_stamp, read_store


def _same(a: tuple[Border, ...], b: tuple[Border, ...]) -> bool:
    return len(a) == len(b) and all(x.same_as(y) for x, y in zip(a, b, strict=True))


def check_consistent(store_file: Path, geojson: Path, out: Path, prior: OccupancyGrid) -> int:
    """Assert that the store is one consistent revision, that its history replays to it, and
    that the GeoJSON and the derived maps on disk are of revisions the store has (each equal to
    that revision's borders). Returns the store's revision."""
    contents = read_store(store_file)
    revisions = [c.revision for c in contents.history]
    assert revisions == list(range(1, contents.revision + 1)), revisions[-5:]
    layer = BorderLayer(prior, contents.borders)  # the current revision is a valid layer
    with BorderStore.open(store_file, prior) as store:
        assert _same(store.borders_at(contents.revision), contents.borders)
        assert store.borders_at(0) == ()  # the whole history replays back to the empty store
        if geojson.exists():
            doc = load_borders_document(geojson, expect_map=prior)
            assert doc.stamp is not None and doc.stamp.revision <= contents.revision
            assert _same(doc.borders, store.borders_at(doc.stamp.revision))
        for name, make in (("keepout.yaml", "keepout"), ("map.yaml", "posterior")):
            stamp = read_stamp(out / name)
            if stamp is None:
                continue
            assert stamp.store_id == contents.store_id and stamp.revision <= contents.revision
            at = BorderLayer(prior, store.borders_at(stamp.revision))
            grid = at.keepout_grid() if make == "keepout" else at.posterior
            on_disk = load_map(out / name)
            assert np.array_equal(on_disk.cells, grid.cells), (name, stamp)
    del layer
    return contents.revision
