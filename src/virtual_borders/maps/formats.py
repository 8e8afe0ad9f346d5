"""The map modes and image formats by name (no numpy: the CLI builds its options from these)."""

from __future__ import annotations

from typing import Final, Literal, get_args

__all__ = ["IMAGE_FORMATS", "MAP_MODES", "MapMode"]

MapMode = Literal["trinary", "scale", "raw"]
#: The three interpretations of map_server (``mode:`` in the YAML), default first.

MAP_MODES: Final[tuple[MapMode, ...]] = get_args(MapMode)

#: Image formats :func:`~virtual_borders.maps.io.save_map` writes (map_saver's "blessed" formats).
IMAGE_FORMATS: Final[tuple[str, ...]] = ("pgm", "png", "bmp")
