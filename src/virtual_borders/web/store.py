"""The border store behind the web page: versions (ETag = store revision), edits, derived maps.

The page edits the map's :class:`virtual_borders.store.BorderStore` (opened from the borders
path with :func:`~virtual_borders.store.open_geojson`: ``F.geojson`` keeps its store
``F.vbstore`` beside it, and is re-exported after every change), so the CLI, the robot and any
number of servers share one history and never lose an edit:

* the ETag is the store's id and revision, ``"<store id>-r<revision>"``; every change sends it
  in ``If-Match`` and is made with ``expected_revision`` (compare-and-swap in the store, across
  processes): a stale one is refused (HTTP 412) and changes nothing;
* changes are recorded with the author ``WEB``; undo/redo walk the store's one history (a
  removal made anywhere comes back);
* an edit of ``F`` made outside the store (by hand, ``git pull``) is imported when the server
  next reads (it looks at the file's size and time, cheaply, on every read);
* at start and after each change, the server writes the posterior map and the Nav2 keep-out
  mask of the store's revision with :func:`~virtual_borders.store.write_derived`, in the one
  layout every command uses (``DIR/map.yaml``, ``DIR/keepout.yaml``, stamped with the store
  revision; images per revision), by default in ``DIR = <dir>/<stem>-maps`` beside ``F``
  (:func:`default_out_dir`).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.borders import (
    Border,
    BorderConfig,
    BorderKind,
    BorderLayer,
    BorderResult,
)
from virtual_borders.borders.geojson import border_feature as core_feature
from virtual_borders.errors import BorderError, VirtualBordersError
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.store import (
    Author,
    BorderStore,
    Change,
    ChangeKind,
    ChangeRefusedError,
    GeoJsonMirror,
    StaleRevisionError,
    StoreSnapshot,
    open_geojson,
    store_path_for,
    write_derived,
)
from virtual_borders.store.derived import KEEPOUT_NAME, MAP_NAME, DerivedFiles
from virtual_borders.web.render import grid_png, label_point, mask_outline

__all__ = [
    "Snapshot",
    "StaleEtagError",
    "WebError",
    "WebStore",
    "default_out_dir",
    "etag_of",
    "output_paths",
]

_LOG = logging.getLogger(__name__)

#: A JSON object (GeoJSON features and collections, as the core's builder makes them).
Json = dict[str, object]


class WebError(VirtualBordersError):
    """A web request cannot be served."""


class StaleEtagError(WebError):
    """The caller's ``If-Match`` does not name the store's current revision (HTTP 412)."""

    def __init__(self, given: str | None, current: str) -> None:
        self.given = given
        self.current = current
        super().__init__(f"the borders changed meanwhile (you sent {given}, current is {current})")


def etag_of(store_id: str, revision: int) -> str:
    """The strong ETag (quoted, as sent in HTTP) of one store revision."""
    return f'"{store_id[:12]}-r{revision}"'


def default_out_dir(borders_path: Path) -> Path:
    """Where the derived maps of ``F`` go by default: ``<dir>/<stem>-maps`` beside it."""
    return borders_path.with_name(f"{borders_path.stem}-maps")


def output_paths(borders_path: Path, out_dir: Path | None = None) -> dict[str, Path]:
    """The files a change writes: ``borders`` (GeoJSON), ``posterior`` and ``keepout`` (YAML)."""
    out = out_dir if out_dir is not None else default_out_dir(borders_path)
    return {"borders": borders_path, "posterior": out / MAP_NAME, "keepout": out / KEEPOUT_NAME}


def _coords(points: npt.NDArray[np.float64]) -> list[list[float]]:
    return [[round(float(x), 4), round(float(y), 4)] for x, y in points]


def border_feature(grid: OccupancyGrid, border: Border, index: int, result: BorderResult) -> Json:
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
    properties: Json = {
        **feature["properties"],
        "index": index,
        "length_m": round(float(border.length_m), 3),
        "keep_off_area_m2": round(float(result.keep_off_area_m2), 3),
        "keep_off": [round(float(keep_x), 4), round(float(keep_y), 4)],
        "keep_off_area": outline,
        "label_at": label_point(outline, (keep_x, keep_y)),
        "drawn_line": drawn,
    }
    return {**feature, "properties": properties}


def layer_geojson(layer: BorderLayer, **properties: object) -> Json:
    """The FeatureCollection of every border of ``layer``, in the order they are applied;
    ``properties`` are added to the collection's."""
    features = [
        border_feature(layer.prior, border, i, result)
        for i, (border, result) in enumerate(zip(layer.borders, layer.results, strict=True))
    ]
    total = sum(result.keep_off_area_m2 for result in layer.results)
    return {
        "type": "FeatureCollection",
        "features": features,
        "properties": {
            "count": len(features),
            "keep_off_area_m2": round(total, 3),
            **properties,
        },
    }


@dataclass(frozen=True, eq=False)
class Snapshot:
    """One store revision, with its layer and its JSON for the page.

    Attributes:
        etag: :func:`etag_of` the revision.
        revision: the store revision.
        layer: the border layer of the revision (do not mutate).
        geojson: the FeatureCollection served by ``GET /api/borders`` (map metres); its
            ``properties`` hold ``revision``, ``can_undo`` and ``can_redo``.
    """

    etag: str
    revision: int
    layer: BorderLayer
    geojson: Json
    _posterior_png: list[bytes] = field(default_factory=list, repr=False)

    def posterior_png(self) -> bytes:
        """PNG of the posterior map (computed once per snapshot)."""
        if not self._posterior_png:
            self._posterior_png.append(grid_png(self.layer.posterior))
        return self._posterior_png[0]


def describe_change(change: Change, history: tuple[Change, ...]) -> Json:
    """What ``change`` did, for the page: ``id``, ``kind`` and a ``description``; for an
    undo/redo, the change it reversed or re-applied."""
    target = change
    if change.kind in (ChangeKind.UNDO, ChangeKind.REDO):
        found = [c for c in history if c.revision == change.target_revision]
        target = found[0] if found else change
    ids = ", ".join(target.border_ids) or "no border"
    return {
        "id": change.border_id,
        "kind": target.kind.value,
        "revision": change.revision,
        "description": f"{target.kind.value} of {ids} (by {target.author.value})",
    }


class WebStore:
    """The store of one borders path, as the web app uses it (thread-safe).

    Open it with :meth:`open`; ``config`` is the border layer's configuration.
    """

    def __init__(self, store: BorderStore, borders_path: Path, out_dir: Path | None = None) -> None:
        self.store = store
        self.borders_path = borders_path
        self.out_dir = out_dir if out_dir is not None else default_out_dir(borders_path)
        own_file = store_path_for(borders_path) != borders_path
        self._mirror = GeoJsonMirror(borders_path) if own_file else None
        self._lock = threading.RLock()
        self._cache: Snapshot | None = None
        self._file_seen: tuple[int, int] | None = self._file_state()

    @classmethod
    def open(
        cls,
        prior: OccupancyGrid,
        borders_path: Path | str,
        config: BorderConfig | None = None,
        out_dir: Path | str | None = None,
    ) -> WebStore:
        """Open (or create) the store of ``borders_path`` for ``prior`` and write its derived
        maps into ``out_dir`` (default :func:`default_out_dir`)."""
        path = Path(borders_path)
        store = open_geojson(path, prior, config=config if config is not None else BorderConfig())
        web = cls(store, path, None if out_dir is None else Path(out_dir))
        try:
            web.write_derived()
        except BaseException:
            store.close()
            raise
        return web

    def close(self) -> None:
        self.store.close()

    @property
    def prior(self) -> OccupancyGrid:
        return self.store.prior

    # -- reading -----------------------------------------------------------------------------
    def _file_state(self) -> tuple[int, int] | None:
        try:
            stat = self.borders_path.stat()
        except OSError:
            return None
        return stat.st_mtime_ns, stat.st_size

    def _absorb_outside_edits(self) -> None:
        """Import the GeoJSON file when it changed since the last look (an outside edit)."""
        if self._mirror is None:
            return
        seen = self._file_state()
        if seen == self._file_seen:
            return
        self._mirror.absorb(self.store)
        self._file_seen = self._file_state()

    def current_etag(self) -> str:
        """The ETag of the store as it is now (cheap: one query)."""
        with self._lock:
            self._absorb_outside_edits()
            return etag_of(self.store.store_id, self.store.revision)

    def snapshot(self) -> Snapshot:
        """The current revision (rebuilt only when the revision changed)."""
        with self._lock:
            self._absorb_outside_edits()
            snap = self.store.snapshot()
            cached = self._cache
            if cached is not None and cached.revision == snap.revision:
                return cached
            fresh = self._snapshot_of(snap)
            self._cache = fresh
            return fresh

    def _snapshot_of(self, snap: StoreSnapshot) -> Snapshot:
        layer = snap.layer()
        geojson = layer_geojson(
            layer,
            revision=snap.revision,
            can_undo=self.store.can_undo(),
            can_redo=self.store.can_redo(),
        )
        return Snapshot(etag_of(snap.store_id, snap.revision), snap.revision, layer, geojson)

    # -- changes -----------------------------------------------------------------------------
    def _expected(self, if_match: str | None) -> int:
        """The revision named by ``if_match``; StaleEtagError when it is not the current one."""
        with self._lock:
            self._absorb_outside_edits()
            revision = self.store.revision
            current = etag_of(self.store.store_id, revision)
        if if_match is None or if_match.strip() != current:
            raise StaleEtagError(if_match, current)
        return revision

    def _after(self) -> Snapshot:
        self._file_seen = self._file_state()
        snap = self.snapshot()
        self.write_derived()
        return snap

    def add(self, border: Border, name: str, if_match: str | None) -> tuple[Border, Snapshot]:
        """Append ``border`` named ``name`` (``""``: its id) at revision ``if_match``."""
        with self._lock:
            expected = self._expected(if_match)
            try:
                named = Border(
                    border.id, border.kind, border.points, border.keep_off, border.created_s, name
                )
            except BorderError as exc:
                raise WebError(str(exc)) from None
            self.store.add(named, expected_revision=expected, author=Author.WEB)
            return named, self._after()

    def remove(self, border_id: str, if_match: str | None) -> tuple[Border, Snapshot]:
        """Remove border ``border_id`` at revision ``if_match``."""
        with self._lock:
            expected = self._expected(if_match)
            removed = self.store.snapshot().get(border_id)
            self.store.remove(border_id, expected_revision=expected, author=Author.WEB)
            assert removed is not None  # the store refused an unknown id above
            return removed, self._after()

    def update(
        self,
        border_id: str,
        if_match: str | None,
        *,
        name: str | None = None,
        note: str | None = None,
        points: npt.NDArray[np.float64] | None = None,
    ) -> tuple[Border, Snapshot]:
        """Rename (``name``/``note``) or move (``points``) border ``border_id``: one change."""
        with self._lock:
            expected = self._expected(if_match)
            if points is not None:
                self.store.replace_points(
                    border_id, points, expected_revision=expected, author=Author.WEB
                )
            else:
                old = self.store.snapshot().get(border_id)
                new_name = name if name is not None else (old.name if old is not None else "")
                self.store.rename(
                    border_id, new_name, note, expected_revision=expected, author=Author.WEB
                )
            after = self._after()
            return after.layer.get(border_id), after

    def add_from_robot(self, border: Border, attempts: int = 5) -> None:
        """Add a border the robot taught (author ROBOT) against the current revision, retrying
        when another writer got in between; a border the store already has is left alone."""
        for _ in range(attempts):
            with self._lock:
                snap = self.store.snapshot()
                if snap.get(border.id) is not None:
                    return
                try:
                    self.store.add(border, expected_revision=snap.revision, author=Author.ROBOT)
                except StaleRevisionError:
                    continue
                except ChangeRefusedError as exc:  # it does not fit what others changed
                    _LOG.warning("the robot's border %s is not saved: %s", border.id, exc.reason)
                    return
                self._after()
                return

    def undo(self, if_match: str | None) -> tuple[Json, Snapshot]:
        """Reverse the newest change of any kind (any writer) at revision ``if_match``."""
        with self._lock:
            change = self.store.undo(expected_revision=self._expected(if_match), author=Author.WEB)
            return describe_change(change, self.store.history()), self._after()

    def redo(self, if_match: str | None) -> tuple[Json, Snapshot]:
        """Re-apply the change undone last at revision ``if_match``."""
        with self._lock:
            change = self.store.redo(expected_revision=self._expected(if_match), author=Author.WEB)
            return describe_change(change, self.store.history()), self._after()

    def paths(self) -> dict[str, Path]:
        """:func:`output_paths` of this store: the borders file and the derived maps."""
        return output_paths(self.borders_path, self.out_dir)

    def write_derived(self) -> DerivedFiles:
        """Write the posterior and keep-out mask of the store's revision into ``out_dir``
        (nothing when it already shows that revision or a newer one)."""
        return write_derived(self.store.snapshot(), self.out_dir, borders=False)
