"""Pictures and shapes for the web page: map PNGs and keep-off outlines in map metres.

The page draws in *image pixels*: x to the right is the grid column, y downwards is
``height - row`` (the map image is flipped once here, as map_server shows it: the map's last
row on top). Every shape this module hands out is in the ``map`` frame (metres, REP 103); the
page converts with the origin and resolution of ``GET /api/map``.
"""

from __future__ import annotations

import io
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import shapely
from PIL import Image
from shapely.geometry import Polygon, mapping, shape
from shapely.ops import polylabel
from skimage import measure

from virtual_borders.errors import MapError
from virtual_borders.maps.grid import OccupancyGrid

__all__ = [
    "FREE_GREY",
    "UNKNOWN_GREY",
    "grid_png",
    "keep_off_polygons",
    "known_view_box",
    "label_point",
    "mask_outline",
]

#: skimage's ``find_contours(image, level)`` (the package has no type hints).
_find_contours: Callable[[npt.NDArray[np.float64], float], list[npt.NDArray[np.float64]]] = (
    measure.find_contours
)

#: Grey level of free cells in the map picture (map_server's saver uses 254).
FREE_GREY = 254
#: Grey level of unknown cells in the map picture (map_server's saver uses 205).
UNKNOWN_GREY = 205


def grid_picture(grid: OccupancyGrid) -> npt.NDArray[np.uint8]:
    """Grey picture (H, W) uint8 of ``grid``, top row = the map's last row.

    Free 254, occupied 0, unknown 205, and the in-between values of ``scale`` maps shaded
    linearly (value v in 0..100 -> 254 - 2.54 v).
    """
    cells = grid.cells.astype(np.int16)
    grey = np.rint(FREE_GREY - np.clip(cells, 0, 100) * (FREE_GREY / 100.0)).astype(np.uint8)
    grey[cells < 0] = UNKNOWN_GREY
    return np.ascontiguousarray(np.flipud(grey))


def grid_png(grid: OccupancyGrid) -> bytes:
    """PNG bytes (8-bit grey, one pixel per cell) of :func:`grid_picture`."""
    buffer = io.BytesIO()
    Image.fromarray(grid_picture(grid), mode="L").save(buffer, format="PNG", optimize=False)
    return buffer.getvalue()


def known_view_box(grid: OccupancyGrid, margin_frac: float = 0.05) -> tuple[int, int, int, int]:
    """The image-pixel box ``(x, y, width, height)`` around the known cells of ``grid``.

    A margin of ``margin_frac`` (fraction of the box's larger side) is added on each side and
    the box is clipped to the image. A map with no known cell gives the whole image. SLAM maps
    are often mostly unknown; showing only the known part makes them readable on a phone.
    """
    known = np.flipud(grid.cells >= 0)
    rows = np.flatnonzero(known.any(axis=1))
    cols = np.flatnonzero(known.any(axis=0))
    if rows.size == 0:
        return 0, 0, grid.width, grid.height
    x0, x1 = int(cols[0]), int(cols[-1]) + 1
    y0, y1 = int(rows[0]), int(rows[-1]) + 1
    margin = int(np.ceil(max(x1 - x0, y1 - y0) * max(margin_frac, 0.0)))
    x0, y0 = max(x0 - margin, 0), max(y0 - margin, 0)
    x1, y1 = min(x1 + margin, grid.width), min(y1 + margin, grid.height)
    return x0, y0, x1 - x0, y1 - y0


def keep_off_polygons(
    grid: OccupancyGrid, mask: npt.NDArray[np.bool_], simplify_cells: float = 0.1
) -> list[Polygon]:
    """The ``True`` cells of ``mask`` as polygons in map metres (holes included).

    The outline follows the cell edges (marching squares at level 0.5: a convex corner loses a
    triangle of 1/8 cell), simplified by ``simplify_cells`` cells. ``mask`` is (H, W) in ROS
    row order, like ``grid.cells`` (MapError otherwise). Empty for an empty mask.
    """
    if mask.shape != grid.cells.shape:
        raise MapError(f"mask shape {mask.shape} differs from map shape {grid.cells.shape}")
    if not mask.any():
        return []
    padded = np.pad(mask.astype(np.float64), 1)
    shape: shapely.Geometry | None = None
    for contour in _find_contours(padded, 0.5):
        if len(contour) < 4:
            continue
        # (row, col) of the padded array -> continuous grid (col, row): -1 pad, +0.5 centre.
        ring = Polygon(contour[:, ::-1] - 0.5)
        if not ring.is_valid:
            ring = shapely.make_valid(ring)
        shape = ring if shape is None else shapely.symmetric_difference(shape, ring)
    if shape is None or shape.is_empty:
        return []
    shape = shape.simplify(simplify_cells, preserve_topology=True)
    in_metres = shapely.transform(shape, grid.grid_to_world)
    return [g for g in shapely.get_parts(in_metres) if isinstance(g, Polygon) and g.area > 0]


def mask_outline(
    grid: OccupancyGrid, mask: npt.NDArray[np.bool_], simplify_cells: float = 0.1
) -> dict[str, object] | None:
    """:func:`keep_off_polygons` as one GeoJSON (Multi)Polygon in metres; None when empty."""
    polygons = keep_off_polygons(grid, mask, simplify_cells)
    if not polygons:
        return None
    merged = polygons[0] if len(polygons) == 1 else shapely.MultiPolygon(polygons)
    return _rounded(dict(mapping(merged)))


def _rounded(geojson: dict[str, object], digits: int = 4) -> dict[str, object]:
    """The same GeoJSON geometry with coordinates rounded to ``digits`` decimals (0.1 mm)."""

    def walk(value: object) -> object:
        if isinstance(value, (list, tuple)):
            return [walk(v) for v in value]
        if isinstance(value, float):
            return round(value, digits)
        return value

    return {"type": geojson["type"], "coordinates": walk(geojson["coordinates"])}


def label_point(outline: dict[str, object] | None, fallback_xy: tuple[float, float]) -> list[float]:
    """Where to put a border's label (map metres): the pole of inaccessibility of the largest
    part of its keep-off ``outline`` (a GeoJSON geometry), well inside it; ``fallback_xy``
    (e.g. L*) when there is no outline."""
    if outline is None:
        return [round(fallback_xy[0], 4), round(fallback_xy[1], 4)]
    parts = list(shapely.get_parts(shape(outline)))
    largest = max(parts, key=lambda g: g.area)
    tolerance = max(largest.length / 200.0, 1e-6)
    point = polylabel(largest, tolerance)
    return [round(point.x, 4), round(point.y, 4)]
