"""Pixels <-> occupancy values, exactly as Nav2's map_server reads and writes map images.

This module works in *image order* (row 0 is the image's top row); :mod:`virtual_borders.maps.io`
flips rows once, so that the grid is in ROS order.

Reading (``nav2_map_server/src/map_io.cpp``, ``loadMapFromFile``):

* Every pixel's *shade* in [0, 1] is the mean of its red, green and blue samples divided by the
  sample maximum (255, or 65535 for 16-bit images); a grey image has R = G = B. In ``trinary``
  mode an image that has an alpha channel averages the alpha sample in as a fourth channel
  (kept from ROS 1 map_server).
* ``occ = 1 - shade`` (``occ = shade`` with ``negate``).
* ``trinary``: 100 where ``occupied_thresh < occ``, 0 where ``occ < free_thresh``, -1 otherwise.
* ``scale``: -1 where alpha is not fully opaque; else 100 / 0 by the same strict comparisons;
  else ``rint(100 (occ - free_thresh) / (occupied_thresh - free_thresh))`` (round half even).
* ``raw``: ``round(255 shade)`` when it lies in 0..100, else -1 (``negate`` is ignored).

Writing follows Nav2's map_saver conventions where they give back the same cells, and departs
from them only where they would not (documented in :func:`pixels_from_cells`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from virtual_borders.errors import MapError
from virtual_borders.maps.formats import MAP_MODES, MapMode

__all__ = [
    "MAP_MODES",
    "NAV2_FREE_GREY",
    "NAV2_OCCUPIED_GREY",
    "NAV2_UNKNOWN_GREY",
    "SCALE_UNKNOWN_GREY",
    "EncodedImage",
    "MapMode",
    "Pixels",
    "cells_from_pixels",
    "parse_map_mode",
    "pixels_from_cells",
    "trinary_classes",
]


#: Grey levels map_saver writes in trinary mode (before ``negate``).
NAV2_FREE_GREY: Final = 254
NAV2_OCCUPIED_GREY: Final = 0
NAV2_UNKNOWN_GREY: Final = 205
#: Grey (with alpha 0) that map_saver writes for unknown cells in scale mode.
SCALE_UNKNOWN_GREY: Final = 128


def parse_map_mode(name: object) -> MapMode:
    """The map mode named ``name`` (case-insensitive, like Nav2); MapError otherwise."""
    if isinstance(name, str):
        lowered = name.strip().lower()
        for mode in MAP_MODES:
            if lowered == mode:
                return mode
    raise MapError(f"unknown map mode {name!r}: expected one of {', '.join(MAP_MODES)}")


#: Integer samples: uint16 for 8-bit images (a sum of three samples is at most 765), uint32
#: for 16-bit ones (at most 196605).
Samples = npt.NDArray[np.uint16] | npt.NDArray[np.uint32]


def _samples(values: npt.ArrayLike, what: str) -> Samples:
    """``values`` as the smallest unsigned integer array that holds them (no float copy)."""
    array = np.asarray(values)
    if array.dtype.kind == "f":
        if not np.all(np.isfinite(array)) or not np.all(array == np.round(array)):
            raise MapError(f"{what} samples must be whole numbers")
    elif array.dtype.kind not in "iub":
        raise MapError(f"{what} samples must be numbers, got {array.dtype}")
    if array.size and (array.min() < 0 or array.max() > 3 * 65535):
        raise MapError(f"{what} samples must lie in 0..{3 * 65535}")
    if array.size == 0 or array.max() <= np.iinfo(np.uint16).max:
        return array.astype(np.uint16, copy=False)
    return array.astype(np.uint32, copy=False)


@dataclass(frozen=True, eq=False)
class Pixels:
    """Samples of a map image in image order (row 0 = top row), as integers (no float copy
    of the image is ever made: cells come from a table over the possible sample values).

    Attributes:
        rgb_sum: (H, W) sum of the red, green and blue samples (a grey sample counts three
            times), in sample units 0..3 ``max_value``; uint16 or uint32.
        alpha: (H, W) alpha samples (``max_value`` = opaque), or None without alpha.
        max_value: largest sample value: 255 for 8-bit images, 65535 for 16-bit ones.
    """

    rgb_sum: Samples
    alpha: Samples | None = None
    max_value: float = 255.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "rgb_sum", _samples(self.rgb_sum, "colour"))
        if self.alpha is not None:
            object.__setattr__(self, "alpha", _samples(self.alpha, "alpha"))

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in pixels."""
        return int(self.rgb_sum.shape[0]), int(self.rgb_sum.shape[1])

    @classmethod
    def from_grey(
        cls, grey: npt.ArrayLike, alpha: npt.ArrayLike | None = None, max_value: float = 255.0
    ) -> Pixels:
        """Pixels of a grey image (``grey`` and optional ``alpha`` are (H, W) samples)."""
        g = _samples(grey, "grey")
        if g.size and g.max() > max_value:
            raise MapError(f"grey samples must lie in 0..{max_value:g}")
        a = None if alpha is None else _samples(alpha, "alpha")
        if max_value <= 255:
            return cls(g.astype(np.uint16) * np.uint16(3), a, max_value)
        return cls(g.astype(np.uint32) * np.uint32(3), a, max_value)


def _cells_of_shade(
    shade: npt.NDArray[np.float64],
    mode: MapMode,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
) -> npt.NDArray[np.int8]:
    """map_server's occupancy value of each brightness in ``shade`` (a 1-D table)."""
    if mode == "raw":
        level = np.round(shade * 255.0)
        cells = np.where((level >= 0) & (level <= 100), level, -1.0)
        return cells.astype(np.int8)
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        in_between = np.full(occ.shape, -1.0)
    else:
        in_between = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
    cells = np.where(occupied_thresh < occ, 100.0, np.where(occ < free_thresh, 0.0, in_between))
    return cells.astype(np.int8)


def cells_from_pixels(
    pixels: Pixels,
    *,
    mode: MapMode = "trinary",
    negate: bool = False,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.25,
) -> npt.NDArray[np.int8]:
    """Occupancy values (int8, image order) of ``pixels`` by map_server's rules.

    Thresholds are fractions of "occupiedness" in [0, 1]; see the module docstring. The rules
    are applied to a table of every possible sample sum (at most 4 x 65535 + 1 entries, the
    same float arithmetic as map_server's per pixel), which the samples then index: memory is
    the int8 result plus at most one integer array of the image's size.
    """
    if mode == "trinary" and pixels.alpha is not None:
        key: Samples = np.add(pixels.rgb_sum, pixels.alpha, dtype=np.uint32)
        divisor = 4.0
    else:
        key, divisor = pixels.rgb_sum, 3.0
    top = int(key.max()) if key.size else 0
    shade = np.arange(top + 1, dtype=np.float64) / divisor / pixels.max_value
    cells: npt.NDArray[np.int8] = _cells_of_shade(
        shade, mode, negate, occupied_thresh, free_thresh
    )[key]
    if mode == "scale" and pixels.alpha is not None:
        cells[pixels.alpha != pixels.max_value] = -1
    return cells


@dataclass(frozen=True, eq=False)
class EncodedImage:
    """An 8-bit image to write: ``grey`` (H, W) uint8 and optional ``alpha`` (H, W) uint8."""

    grey: npt.NDArray[np.uint8]
    alpha: npt.NDArray[np.uint8] | None = None


def trinary_classes(
    cells: npt.ArrayLike, occupied_thresh: float = 0.65, free_thresh: float = 0.25
) -> npt.NDArray[np.int8]:
    """map_saver's trinary classes of any cells: -1, 0 or 100.

    A cell is free when ``0 <= v <= rint(100 free_thresh)``, occupied when
    ``v >= rint(100 occupied_thresh)``, unknown otherwise (so in-between values are thresholded,
    and those between the two thresholds become unknown).
    """
    free_max = int(np.rint(free_thresh * 100.0))
    occ_min = int(np.rint(occupied_thresh * 100.0))
    values = np.asarray(cells, dtype=np.int16)
    free = (values >= 0) & (values <= free_max)
    occupied = (values >= occ_min) & (values <= 100) & ~free
    return np.where(free, 0, np.where(occupied, 100, -1)).astype(np.int8)


def _grey_levels_lut(
    mode: MapMode, negate: bool, occupied_thresh: float, free_thresh: float
) -> npt.NDArray[np.int8]:
    """The value map_server loads from an opaque grey level 0..255 (index) in ``mode``."""
    levels = Pixels.from_grey(np.arange(256, dtype=np.float64).reshape(1, 256))
    cells = cells_from_pixels(
        levels,
        mode=mode,
        negate=negate,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
    )
    return np.asarray(cells[0], dtype=np.int8)


def _pick_level(
    lut: npt.NDArray[np.int8], value: int, preferred: int, ideal_grey: float
) -> int | None:
    """The grey level that loads as ``value``: ``preferred`` if it does, else the one nearest
    ``ideal_grey``; None when no level does."""
    if lut[preferred] == value:
        return preferred
    candidates = np.flatnonzero(lut == value)
    if candidates.size == 0:
        return None
    return int(candidates[np.argmin(np.abs(candidates - ideal_grey))])


def _preferred_level(
    value: int, mode: MapMode, occupied_thresh: float, free_thresh: float
) -> tuple[int, float]:
    """map_saver's grey level for ``value`` (before negate) and the ideal occupancy for it."""
    if value == -1:  # trinary only: scale stores unknown in alpha
        return NAV2_UNKNOWN_GREY, (occupied_thresh + free_thresh) / 2.0
    if mode == "trinary":
        return (NAV2_FREE_GREY, 0.0) if value == 0 else (NAV2_OCCUPIED_GREY, 1.0)
    occ = value / 100.0
    nav2_grey = int(255.0 * (1.0 - occ) + 0.5)  # GraphicsMagick rounds half up
    if value in (0, 100):
        return nav2_grey, occ
    return nav2_grey, free_thresh + occ * (occupied_thresh - free_thresh)


def _level_table(
    values: list[int], mode: MapMode, negate: bool, occupied_thresh: float, free_thresh: float
) -> dict[int, int]:
    """Grey level for each known ``value`` in ``mode``; MapError for one no level can give."""
    lut = _grey_levels_lut(mode, negate, occupied_thresh, free_thresh)
    table: dict[int, int] = {}
    for value in values:
        preferred, ideal_occ = _preferred_level(value, mode, occupied_thresh, free_thresh)
        if negate:
            preferred, ideal_occ = 255 - preferred, 1.0 - ideal_occ
        level = _pick_level(lut, value, preferred, 255.0 * (1.0 - ideal_occ))
        if level is None:
            raise MapError(
                f"{mode} mode cannot store cell value {value} with occupied_thresh "
                f"{occupied_thresh} and free_thresh {free_thresh}: no grey level loads as it"
            )
        table[value] = level
    return table


def pixels_from_cells(
    cells: npt.ArrayLike,
    *,
    mode: MapMode = "trinary",
    negate: bool = False,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.25,
) -> EncodedImage:
    """An 8-bit image (image order) that map_server loads back as ``cells`` with these settings.

    * ``trinary``: cells are first thresholded by :func:`trinary_classes`; free is written 254,
      occupied 0 and unknown 205 (map_saver's levels; ``255 - g`` with ``negate``) whenever that
      level loads back as the same class. Where it does not (205 loads as *free* when
      ``free_thresh > 0.196``, e.g. map_saver's own default 0.25), the level whose occupancy is
      nearest the middle of the thresholds is written instead, so that loading gives -1.
    * ``scale``: value ``v`` is written as map_saver's ``255 (100 - v) / 100`` when that loads
      back as ``v``, else as the level nearest ``free + v/100 (occupied - free)``; unknown cells
      get alpha 0 (grey 128), known ones alpha 255. Every value must be storable: MapError names
      one that is not (thresholds less than about 0.4 apart cannot hold all 101 values).
    * ``raw``: the value itself, unknown as 255 (as map_saver); ``negate`` does not apply.
    """
    raw_values = np.asarray(cells)
    if raw_values.ndim != 2 or not np.issubdtype(raw_values.dtype, np.integer):
        raise MapError(
            f"cells must be a 2-D integer array, got {raw_values.dtype} {raw_values.shape}"
        )
    # Anything outside 0..100 is unknown, as for map_saver; index 101 stands for unknown.
    values = np.where((raw_values >= 0) & (raw_values <= 100), raw_values, 101).astype(np.int16)
    if mode == "raw":
        return EncodedImage(np.where(values == 101, 255, values).astype(np.uint8))
    if mode == "trinary":
        classes = trinary_classes(np.where(values == 101, -1, values), occupied_thresh, free_thresh)
        values = np.where(classes == -1, 101, classes).astype(np.int16)
    present = [int(v) for v in np.unique(values)]
    wanted = [v if v <= 100 else -1 for v in present if v <= 100 or mode == "trinary"]
    table = _level_table(wanted, mode, negate, occupied_thresh, free_thresh)
    lookup = np.full(102, SCALE_UNKNOWN_GREY, dtype=np.uint8)
    for value, level in table.items():
        lookup[101 if value == -1 else value] = level
    grey = lookup[values]
    if mode == "scale" and 101 in present:
        return EncodedImage(grey, np.where(values == 101, 0, 255).astype(np.uint8))
    return EncodedImage(grey)
