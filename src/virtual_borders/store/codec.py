"""How the store encodes borders and deltas, and identifies a prior map (see :mod:`.store`)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from typing import NotRequired, TypedDict

import numpy as np

from virtual_borders.borders.geojson import MapInfo
from virtual_borders.borders.model import Border, BorderConfig, BorderKind
from virtual_borders.maps.grid import OccupancyGrid

__all__ = [
    "Slots",
    "StoredBorder",
    "apply_delta",
    "border_from_json",
    "border_to_json",
    "map_identity",
]

Slots = list[tuple[int, Border]]


class StoredBorder(TypedDict):
    """A border as the store's rows hold it (JSON; floats exact)."""

    id: str
    kind: str
    points: list[list[float]]
    keep_off: list[float]
    created_s: float
    name: NotRequired[str]
    note: NotRequired[str]


# -- encoding --------------------------------------------------------------------------------
def border_to_json(border: Border) -> StoredBorder:
    """The store's JSON object of a border (exact: floats round-trip)."""
    return {
        "id": border.id,
        "kind": border.kind.value,
        "points": border.points.tolist(),
        "keep_off": list(border.keep_off),
        "created_s": border.created_s,
        "name": border.name,
        "note": border.note,
    }


def border_from_json(obj: StoredBorder) -> Border:
    """The border of :func:`border_to_json`'s object."""
    return Border(
        id=obj["id"],
        kind=BorderKind(obj["kind"]),
        points=np.asarray(obj["points"], dtype=np.float64),
        keep_off=(obj["keep_off"][0], obj["keep_off"][1]),
        created_s=obj["created_s"],
        name=obj.get("name", ""),
        note=obj.get("note", ""),
    )


def map_identity(prior: OccupancyGrid) -> tuple[MapInfo, str]:
    """The map geometry (width, height, resolution, origin) and the SHA-256 of its cells."""
    o = prior.origin
    geometry: MapInfo = {
        "width": prior.width,
        "height": prior.height,
        "resolution": prior.resolution,
        "origin": [o.x, o.y, o.yaw],
    }
    cells = np.ascontiguousarray(prior.cells, dtype=np.int8)
    digest = hashlib.sha256(f"{cells.shape}".encode() + cells.tobytes()).hexdigest()
    return geometry, digest


def config_json(config: BorderConfig) -> dict[str, float]:
    return {"end_fit_length_m": config.end_fit_length_m, "max_extension_m": config.max_extension_m}


def dump_slots(slots: Slots) -> str:
    return json.dumps([[pos, border_to_json(b)] for pos, b in slots])


def load_slots(text: str) -> Slots:
    return [(int(pos), border_from_json(obj)) for pos, obj in json.loads(text)]


def apply_delta(borders: Sequence[Border], removed: Slots, added: Slots) -> list[Border]:
    """``borders`` without ``removed`` (by id), then with ``added`` inserted at their positions
    (ascending). Raises ValueError when the delta does not fit."""
    gone = {b.id for _, b in removed}
    if not gone <= {b.id for b in borders}:
        raise ValueError(f"borders {sorted(gone)} are not all in the store")
    result = [b for b in borders if b.id not in gone]
    for pos, border in sorted(added, key=lambda s: s[0]):
        if not 0 <= pos <= len(result):
            raise ValueError(f"position {pos} outside 0..{len(result)}")
        result.insert(pos, border)
    return result
