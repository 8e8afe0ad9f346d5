"""Borders persisted as GeoJSON: a FeatureCollection in the ``map`` frame, metres.

Layout (coordinates are map-frame metres, not WGS84: the file says so in its marker)::

    {"type": "FeatureCollection",
     "virtual_borders": {"version": 1, "frame": "map", "units": "m",
                         "map": {"width": W, "height": H, "resolution": R,
                                 "origin": [x, y, yaw]} | null,
                         "store": {"id": STORE_ID, "revision": N}},   # optional
     "features": [{"type": "Feature", "id": ID,
                   "geometry": {"type": "LineString", "coordinates": [[x, y], ...]}
                             | {"type": "Polygon", "coordinates": [[[x, y], ..., first]]},
                   "properties": {"id": ID, "kind": "separating" | "polygon",
                                  "keep_off": [x, y], "created": ISO-8601 UTC,
                                  "created_s": unix seconds, "length_m": metres,
                                  "name": NAME, "note": TEXT}}]}

A polygon's ring is closed (first point repeated) as GeoJSON requires and keeps the taught
order (not re-oriented to the right-hand rule). ``created_s`` keeps the exact time; a file
with only ``created`` is read too, and so is a file without ``name``/``note`` (the name is then
the id, the note empty). ``store`` is written by a border store's export
(:mod:`virtual_borders.store`): the store and the revision the borders are from; files
without it load as before. Files are written atomically; a file without the marker, of another
version or malformed (including numbers too large for a float, JSON nested too deeply or a
``created_s`` outside 1970..9999) is refused with :class:`BordersFileError` and not touched.
"""

from __future__ import annotations

import datetime as dt
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypedDict

import numpy as np

from virtual_borders.atomic import write_text_atomic
from virtual_borders.borders.model import Border, BorderKind
from virtual_borders.errors import BorderError, BordersFileError
from virtual_borders.maps.grid import OccupancyGrid

__all__ = [
    "FORMAT_VERSION",
    "MARKER",
    "BordersDocument",
    "Feature",
    "FeatureProperties",
    "Geometry",
    "JsonObject",
    "MapInfo",
    "StoreStamp",
    "border_feature",
    "border_geometry",
    "borders_to_geojson",
    "geojson_text",
    "load_borders",
    "load_borders_document",
    "save_borders",
]

#: The top-level key that marks a virtual-borders GeoJSON file.
MARKER = "virtual_borders"
FORMAT_VERSION = 1


class MapInfo(TypedDict):
    """The map geometry a file records (``virtual_borders.map``)."""

    width: int
    height: int
    resolution: float
    origin: list[float]


class Geometry(TypedDict):
    """A GeoJSON ``LineString`` (positions) or ``Polygon`` (one closed ring of positions)."""

    type: str
    coordinates: list[list[float]] | list[list[list[float]]]


class FeatureProperties(TypedDict):
    """A border feature's ``properties`` as the file stores them."""

    id: str
    kind: str
    keep_off: list[float]
    created: str
    created_s: float
    length_m: float
    name: str
    note: str


class Feature(TypedDict):
    """One border as a GeoJSON Feature."""

    type: str
    id: str
    geometry: Geometry
    properties: FeatureProperties


#: A JSON object as read from a file (its values still to be checked).
JsonObject = dict[str, object]


@dataclass(frozen=True)
class StoreStamp:
    """Which border store, at which revision, a GeoJSON file was exported from."""

    store_id: str
    revision: int


@dataclass(frozen=True)
class BordersDocument:
    """A loaded borders file: its borders in order, the map geometry it records (or None) and
    the store stamp it carries (None for a file not exported by a store)."""

    borders: tuple[Border, ...]
    map_info: JsonObject | None
    stamp: StoreStamp | None


def _iso(created_s: float) -> str:
    return dt.datetime.fromtimestamp(created_s, tz=dt.UTC).isoformat().replace("+00:00", "Z")


def _map_info(prior: OccupancyGrid | None) -> MapInfo | None:
    if prior is None:
        return None
    o = prior.origin
    return {
        "width": prior.width,
        "height": prior.height,
        "resolution": prior.resolution,
        "origin": [o.x, o.y, o.yaw],
    }


def border_geometry(border: Border) -> Geometry:
    """The taught line as a GeoJSON geometry in map metres: a closed ``Polygon`` ring for a
    polygon border, a ``LineString`` for a separating one."""
    coords = border.points.tolist()
    if border.kind is BorderKind.POLYGON:
        return {"type": "Polygon", "coordinates": [[*coords, coords[0]]]}
    return {"type": "LineString", "coordinates": coords}


def border_feature(border: Border) -> Feature:
    """The GeoJSON Feature of one border as the file stores it (the web page adds its display
    properties to the same feature)."""
    geometry = border_geometry(border)
    return {
        "type": "Feature",
        "id": border.id,
        "geometry": geometry,
        "properties": {
            "id": border.id,
            "kind": border.kind.value,
            "keep_off": list(border.keep_off),
            "created": _iso(border.created_s),
            "created_s": border.created_s,
            "length_m": border.length_m,
            "name": border.name,
            "note": border.note,
        },
    }


def borders_to_geojson(
    borders: Sequence[Border],
    prior: OccupancyGrid | None = None,
    *,
    stamp: StoreStamp | None = None,
) -> JsonObject:
    """The GeoJSON object (a dict) for ``borders``; ``prior`` adds the map's geometry,
    ``stamp`` the store and revision they come from."""
    marker: JsonObject = {
        "version": FORMAT_VERSION,
        "frame": "map",
        "units": "m",
        "map": _map_info(prior),
    }
    if stamp is not None:
        marker["store"] = {"id": stamp.store_id, "revision": stamp.revision}
    return {
        "type": "FeatureCollection",
        MARKER: marker,
        "features": [border_feature(b) for b in borders],
    }


def geojson_text(
    borders: Sequence[Border],
    prior: OccupancyGrid | None = None,
    *,
    stamp: StoreStamp | None = None,
) -> str:
    """The exact text :func:`save_borders` writes (same input, same bytes)."""
    doc = borders_to_geojson(borders, prior, stamp=stamp)
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def save_borders(
    path: Path | str,
    borders: Sequence[Border],
    prior: OccupancyGrid | None = None,
    *,
    stamp: StoreStamp | None = None,
) -> None:
    """Write ``borders`` to ``path`` as GeoJSON, atomically (the old file stays on failure).

    ``prior`` records the map's size, resolution and origin so a later load can check it;
    ``stamp`` records the store revision they come from. Raises :class:`BordersFileError`
    when the file cannot be written.
    """
    ids = [b.id for b in borders]
    if len(set(ids)) != len(ids):
        raise BordersFileError(path, "two borders have the same id; nothing written")
    text = geojson_text(borders, prior, stamp=stamp)
    try:
        write_text_atomic(path, text)
    except OSError as exc:
        raise BordersFileError(path, f"cannot write: {exc.strerror or exc}") from None


def _fail(path: Path, reason: str) -> BordersFileError:
    return BordersFileError(path, reason)


def _read_json(path: Path) -> object:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise _fail(path, "no such borders file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, f"cannot read: {exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise _fail(path, f"not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:
        raise _fail(path, "JSON nested too deeply") from None
    except ValueError as exc:  # e.g. an integer literal of more digits than Python converts
        raise _fail(path, f"not valid JSON ({str(exc).splitlines()[0]})") from None


def _check_header(path: Path, doc: object) -> tuple[JsonObject, list[object]]:
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise _fail(path, "not a GeoJSON FeatureCollection")
    marker = doc.get(MARKER)
    if not isinstance(marker, dict):
        raise _fail(path, f"a GeoJSON file, but not a virtual-borders one (no '{MARKER}' key)")
    if marker.get("version") != FORMAT_VERSION:
        raise _fail(path, f"unsupported virtual-borders version {marker.get('version')!r}")
    features = doc.get("features")
    if not isinstance(features, list):
        raise _fail(path, "'features' must be a list")
    return marker, features


def _coords(geometry: object) -> tuple[BorderKind, object]:
    if not isinstance(geometry, dict):
        raise ValueError("geometry must be an object")
    kind = geometry.get("type")
    coords = geometry.get("coordinates")
    if kind == "LineString":
        return BorderKind.SEPARATING, coords
    if kind == "Polygon":
        if not isinstance(coords, list) or len(coords) != 1:
            raise ValueError("a polygon must have exactly one ring")
        ring = coords[0]
        if not isinstance(ring, list) or len(ring) < 4 or ring[0] != ring[-1]:
            raise ValueError("a polygon ring must be closed and have at least 4 positions")
        return BorderKind.POLYGON, ring[:-1]
    raise ValueError(f"geometry type must be LineString or Polygon, got {kind!r}")


def _created_s(props: JsonObject) -> float:
    value = props.get("created_s")
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    created = props.get("created")
    if not isinstance(created, str):
        raise ValueError("properties need 'created' (ISO time) or 'created_s'")
    stamp = dt.datetime.fromisoformat(created.replace("Z", "+00:00"))
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=dt.UTC)
    return stamp.timestamp()


def _border(feature: object) -> Border:
    if not isinstance(feature, dict) or feature.get("type") != "Feature":
        raise ValueError("not a GeoJSON Feature")
    props = feature.get("properties")
    if not isinstance(props, dict):
        raise ValueError("'properties' must be an object")
    kind, coords = _coords(feature.get("geometry"))
    if props.get("kind") != kind.value:
        raise ValueError(f"kind {props.get('kind')!r} does not match the {kind.value} geometry")
    border_id = props.get("id")
    if not isinstance(border_id, str):
        raise ValueError("'id' must be a string")
    keep_off = props.get("keep_off")
    if not isinstance(keep_off, list) or len(keep_off) != 2:
        raise ValueError("'keep_off' must be [x, y]")
    if any(not isinstance(v, int | float) or isinstance(v, bool) for v in keep_off):
        raise ValueError("'keep_off' must hold two numbers")
    points = np.asarray(coords, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError("coordinates must be a list of [x, y] positions")
    created_s = _created_s(props)
    if not math.isfinite(created_s):
        raise ValueError("'created_s' must be finite")
    name = props.get("name", "")
    note = props.get("note", "")
    if not isinstance(name, str) or not isinstance(note, str):
        raise ValueError("'name' and 'note' must be strings")
    keep = (float(keep_off[0]), float(keep_off[1]))
    return Border(border_id, kind, points, keep, created_s, name=name, note=note)


def _stamp(marker: JsonObject) -> StoreStamp | None:
    store = marker.get("store")
    if store is None:
        return None
    if not isinstance(store, dict):
        raise ValueError("'store' must be an object {id, revision}")
    store_id, revision = store.get("id"), store.get("revision")
    if not isinstance(store_id, str) or not isinstance(revision, int) or revision < 0:
        raise ValueError("'store' must hold a string 'id' and an integer 'revision' >= 0")
    if isinstance(revision, bool):
        raise ValueError("'store.revision' must be an integer")
    return StoreStamp(store_id, revision)


def load_borders(path: Path | str, *, expect_map: OccupancyGrid | None = None) -> list[Border]:
    """The borders stored in ``path``, in order.

    Raises :class:`BordersFileError` (the file is never modified) for a missing, unreadable,
    corrupt or foreign file, a malformed feature (named by its index), duplicate ids, or,
    with ``expect_map``, a file recorded for a map of another size, resolution or origin.
    """
    return list(load_borders_document(path, expect_map=expect_map).borders)


def load_borders_document(
    path: Path | str, *, expect_map: OccupancyGrid | None = None
) -> BordersDocument:
    """:func:`load_borders` with the file's recorded map and store stamp."""
    file = Path(path)
    doc = _read_json(file)
    marker, features = _check_header(file, doc)
    borders: list[Border] = []
    for index, feature in enumerate(features):
        try:
            borders.append(_border(feature))
        except (ValueError, TypeError, OverflowError, BorderError) as exc:
            raise _fail(file, f"feature {index}: {exc}") from None
    try:
        stamp = _stamp(marker)
    except ValueError as exc:
        raise _fail(file, str(exc)) from None
    ids = [b.id for b in borders]
    if len(set(ids)) != len(ids):
        raise _fail(file, "two borders have the same id")
    if expect_map is not None:
        recorded = marker.get("map")
        wanted = _map_info(expect_map)
        if recorded is not None and recorded != wanted:
            raise _fail(file, f"made for another map ({recorded}), not this one ({wanted})")
    recorded_map = marker.get("map")
    return BordersDocument(
        tuple(borders), recorded_map if isinstance(recorded_map, dict) else None, stamp
    )
