"""The borders file behind the web page: read, version (ETag), edit, save, export.

The borders GeoJSON file is the one source of truth: the CLI, the robot and this server may all
change it. Every read hashes the file's bytes, so the ETag changes whenever the file does,
whoever wrote it. Every edit, under one lock, re-reads the file, checks the caller's ETag,
applies the change through :class:`~virtual_borders.borders.BorderLayer`, saves the borders
atomically and then recomputes, next to the borders file ``<dir>/<stem>.geojson``:

* ``<stem>.posterior.yaml`` + ``.pgm``: the posterior map (prior + borders), map_server format;
* ``<stem>.keepout.yaml`` + ``.pgm``: the Nav2 keep-out mask (keep-off cells 100, others 0).

Each file is written atomically, the borders file last (as ``export_layer`` does): once the
ETag changes, the two maps already match it, and a failed write leaves the borders file as it
was. The posterior is written in ``trinary`` mode, or ``raw`` when the prior holds grey levels
of a ``scale`` map (so none is lost); the keep-out mask by ``save_keepout_mask``.
"""

from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from virtual_borders.borders import (
    Border,
    BorderKind,
    BorderResult,
    BorderConfig,
    BorderLayer,
    load_borders,
    save_borders,
    save_keepout_mask,
)
from virtual_borders.borders.geojson import border_feature as core_feature
from virtual_borders.errors import BorderError, BordersFileError, VirtualBordersError
from virtual_borders.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from virtual_borders.maps.io import save_map
from virtual_borders.web.render import grid_png, label_point, mask_outline

__all__ = [
    "BorderNotFoundError",
    "BorderStore",
    "NothingToRedoError",
    "NothingToUndoError",
    "Snapshot",
    "StaleEtagError",
    "WebError",
    "etag_of",
    "output_paths",
]

#: A GeoJSON object as JSON-ready dicts and lists.
Feature = dict[str, Any]

#: How often a read retries when the file changes between hashing and parsing it.
_READ_ATTEMPTS = 5


class WebError(VirtualBordersError):
    """A web request cannot be served (stale version, unknown border...)."""


class StaleEtagError(WebError):
    """The caller's ``If-Match`` ETag is not the file's current one (HTTP 412)."""

    def __init__(self, given: str | None, current: str) -> None:
        self.given = given
        self.current = current
        super().__init__(f"the borders changed meanwhile (you sent {given}, current is {current})")


class BorderNotFoundError(WebError, BorderError):
    """No border has the requested id (HTTP 404)."""


class NothingToUndoError(WebError, BorderError):
    """Undo with nothing to undo (HTTP 409)."""


class NothingToRedoError(WebError, BorderError):
    """Redo with nothing to redo (HTTP 409)."""


def etag_of(content: bytes) -> str:
    """The strong ETag (quoted, as sent in HTTP) of a borders file's bytes: SHA-256, 32 hex."""
    return '"' + hashlib.sha256(content).hexdigest()[:32] + '"'


def output_paths(borders_path: Path) -> dict[str, Path]:
    """The files an edit writes: ``borders``, ``posterior`` (yaml) and ``keepout`` (yaml)."""
    stem = borders_path.stem
    return {
        "borders": borders_path,
        "posterior": borders_path.with_name(f"{stem}.posterior.yaml"),
        "keepout": borders_path.with_name(f"{stem}.keepout.yaml"),
    }


@dataclass(frozen=True, eq=False)
class Snapshot:
    """One version of the borders file, with its layer and its JSON for the page.

    Attributes:
        etag: :func:`etag_of` the file's bytes (of ``b""`` when the file does not exist).
        layer: the border layer built from the prior and the file's borders (do not mutate).
        geojson: the FeatureCollection served by ``GET /api/borders`` (map metres).
    """

    etag: str
    layer: BorderLayer
    geojson: dict[str, Any]
    _posterior_png: list[bytes] = field(default_factory=list, repr=False)

    def posterior_png(self) -> bytes:
        """PNG of the posterior map (computed once per snapshot)."""
        if not self._posterior_png:
            self._posterior_png.append(grid_png(self.layer.posterior))
        return self._posterior_png[0]


def _coords(points: npt.NDArray[np.float64]) -> list[list[float]]:
    return [[round(float(x), 4), round(float(y), 4)] for x, y in points]


def border_feature(grid: OccupancyGrid, border: Border, index: int, result: BorderResult) -> Feature:
    """The GeoJSON Feature of one border: the core's feature (as the file stores it:
    :func:`virtual_borders.borders.geojson.border_feature`) plus what the page shows.

    Display properties: ``index`` (place in the layer), ``keep_off_area_m2``,
    ``keep_off_area`` (the outline of the cells ``result`` made occupied, a GeoJSON
    (Multi)Polygon or null), ``label_at`` and ``drawn_line`` (the line as drawn into the map: a
    separating border's ends extended to the nearest obstacle). All coordinates in map metres.
    """
    feature = core_feature(border)
    drawn = feature["geometry"]
    extended = result.extended_points
    if border.kind is BorderKind.SEPARATING and len(extended) >= 2:
        drawn = {"type": "LineString", "coordinates": _coords(extended)}
    keep_x, keep_y = border.keep_off
    outline = mask_outline(grid, result.keep_off_mask)
    feature["properties"].update(
        {
            "index": index,
            "length_m": round(float(border.length_m), 3),
            "keep_off_area_m2": round(float(result.keep_off_area_m2), 3),
            "keep_off": [round(float(keep_x), 4), round(float(keep_y), 4)],
            "keep_off_area": outline,
            "label_at": label_point(outline, (keep_x, keep_y)),
            "drawn_line": drawn,
        }
    )
    return feature


def layer_geojson(layer: BorderLayer) -> Feature:
    """The FeatureCollection of every border of ``layer``, in the order they are applied."""
    features = [
        border_feature(layer.prior, border, i, result)
        for i, (border, result) in enumerate(zip(layer.borders, layer.results, strict=True))
    ]
    total = sum(f["properties"]["keep_off_area_m2"] for f in features)
    return {
        "type": "FeatureCollection",
        "features": features,
        "properties": {"count": len(features), "keep_off_area_m2": round(total, 3)},
    }


class BorderStore:
    """The borders file of one prior map, shared by all requests of a server.

    Reads are cached per ETag; edits are serialised by one lock, so two requests never
    interleave their read-check-write. ``config`` is the border layer's configuration.
    """

    def __init__(
        self,
        prior: OccupancyGrid,
        borders_path: Path | str,
        config: BorderConfig | None = None,
    ) -> None:
        self.prior = prior
        self.borders_path = Path(borders_path)
        self.config = config if config is not None else BorderConfig()
        self._lock = threading.RLock()
        self._cache: Snapshot | None = None

    # -- reading -----------------------------------------------------------------------------
    def _read_bytes(self) -> bytes:
        try:
            return self.borders_path.read_bytes()
        except FileNotFoundError:
            return b""
        except OSError as exc:
            raise BordersFileError(self.borders_path, f"cannot read: {exc.strerror}") from exc

    def _load(self) -> tuple[str, list[Border]]:
        """The current ETag and borders, consistent with each other."""
        for _ in range(_READ_ATTEMPTS):
            before = self._read_bytes()
            borders = (
                [] if not before else list(load_borders(self.borders_path, expect_map=self.prior))
            )
            if self._read_bytes() == before:
                return etag_of(before), borders
        raise BordersFileError(self.borders_path, "the file keeps changing while being read")

    def _layer(self, borders: list[Border]) -> BorderLayer:
        try:
            return BorderLayer(self.prior, borders=tuple(borders), config=self.config)
        except BorderError as exc:
            raise BordersFileError(self.borders_path, f"does not fit the map: {exc}") from exc

    def current_etag(self) -> str:
        """The ETag of the file as it is now (cheap: hashes the bytes, parses nothing)."""
        return etag_of(self._read_bytes())

    def snapshot(self) -> Snapshot:
        """The current version of the file (re-parsed only when its bytes changed)."""
        with self._lock:
            cached = self._cache
            if cached is not None and cached.etag == self.current_etag():
                return cached
            etag, borders = self._load()
            layer = self._layer(borders)
            snap = Snapshot(etag, layer, layer_geojson(layer))
            self._cache = snap
            return snap

    # -- editing -----------------------------------------------------------------------------
    def remove(self, border_id: str, if_match: str | None) -> tuple[Border, Snapshot]:
        """Remove border ``border_id`` if the file is still at ETag ``if_match``."""

        def change(layer: BorderLayer) -> Border:
            if border_id not in {b.id for b in layer.borders}:
                raise BorderNotFoundError(f"no border with id {border_id!r}")
            return layer.remove(border_id)

        return self._edit(if_match, change)

    def undo(self, if_match: str | None) -> tuple[str | None, Snapshot]:
        """Remove the most recently taught border if the file is still at ETag ``if_match``."""

        def change(layer: BorderLayer) -> Border:
            if not layer.borders:
                raise NothingToUndoError("there is no border to undo")
            return layer.undo()

        border, snap = self._edit(if_match, change)
        return border.id, snap

    def redo(self, if_match: str | None) -> tuple[str | None, Snapshot]:
        raise NothingToRedoError("there is nothing to redo")

    def add(self, border: Border, name: str, if_match: str | None) -> tuple[Border, Snapshot]:
        """Append ``border`` if the file is still at ETag ``if_match``."""

        def change(layer: BorderLayer) -> Border:
            layer.add(border)
            return border

        return self._edit(if_match, change)

    def update(
        self,
        border_id: str,
        if_match: str | None,
        *,
        name: str | None = None,
        note: str | None = None,
        points: npt.NDArray[np.float64] | None = None,
    ) -> tuple[Border, Snapshot]:
        """Replace border ``border_id``'s points (same kind, keep-off point, id)."""

        def change(layer: BorderLayer) -> Border:
            if border_id not in {b.id for b in layer.borders}:
                raise BorderNotFoundError(f"no border with id {border_id!r}")
            borders = list(layer.borders)
            index = [b.id for b in borders].index(border_id)
            old = borders[index]
            new_points = old.points if points is None else points
            borders[index] = Border(old.id, old.kind, new_points, old.keep_off, old.created_s)
            rebuilt = BorderLayer(layer.prior, borders, layer.config)
            while len(layer):
                layer.undo()
            for border in rebuilt.borders:
                layer.add(border)
            return borders[index]

        return self._edit(if_match, change)

    def _edit(self, if_match: str | None, change: Any) -> tuple[Border, Snapshot]:
        with self._lock:
            etag, borders = self._load()
            if if_match is None or if_match != etag:
                raise StaleEtagError(if_match, etag)
            layer = self._layer(borders)
            removed: Border = change(layer)
            self.write(layer)
            self._cache = None
            return removed, self.snapshot()

    def write(self, layer: BorderLayer) -> dict[str, Path]:
        """Save ``layer``'s posterior map, keep-out mask, then its borders; return the paths."""
        paths = output_paths(self.borders_path)
        posterior = layer.posterior
        cells = posterior.cells
        trinary = bool(((cells == UNKNOWN) | (cells == FREE) | (cells == OCCUPIED)).all())
        save_map(posterior, paths["posterior"], mode="trinary" if trinary else "raw")
        save_keepout_mask(layer, paths["keepout"])
        save_borders(self.borders_path, list(layer.borders), prior=self.prior)
        return paths
