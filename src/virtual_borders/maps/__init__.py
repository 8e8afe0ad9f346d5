"""Occupancy grid maps: the value type, transforms, and ROS map_server YAML + image I/O."""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.maps.formats import IMAGE_FORMATS, MAP_MODES, MapMode
    from virtual_borders.maps.grid import (
        FREE,
        OCCUPIED,
        OCCUPIED_THRESHOLD,
        UNKNOWN,
        CellCounts,
        OccupancyGrid,
    )
    from virtual_borders.maps.image import (
        EncodedImage,
        Pixels,
        cells_from_pixels,
        parse_map_mode,
        pixels_from_cells,
        trinary_classes,
    )
    from virtual_borders.maps.io import (
        MapMetadata,
        MapSaveError,
        load_map,
        load_map_metadata,
        load_map_with_metadata,
        read_pixels,
        save_map,
    )

__all__ = [
    "FREE",
    "IMAGE_FORMATS",
    "MAP_MODES",
    "OCCUPIED",
    "OCCUPIED_THRESHOLD",
    "UNKNOWN",
    "CellCounts",
    "EncodedImage",
    "MapMetadata",
    "MapMode",
    "MapSaveError",
    "OccupancyGrid",
    "Pixels",
    "cells_from_pixels",
    "load_map",
    "load_map_metadata",
    "load_map_with_metadata",
    "parse_map_mode",
    "pixels_from_cells",
    "read_pixels",
    "save_map",
    "trinary_classes",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "grid": (
        "FREE",
        "OCCUPIED",
        "OCCUPIED_THRESHOLD",
        "UNKNOWN",
        "CellCounts",
        "OccupancyGrid",
    ),
    "formats": ("IMAGE_FORMATS", "MAP_MODES", "MapMode"),
    "image": (
        "EncodedImage",
        "Pixels",
        "cells_from_pixels",
        "parse_map_mode",
        "pixels_from_cells",
        "trinary_classes",
    ),
    "io": (
        "MapMetadata",
        "MapSaveError",
        "load_map",
        "load_map_metadata",
        "load_map_with_metadata",
        "read_pixels",
        "save_map",
    ),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
