"""ROS map_server maps: a YAML file of metadata beside an image, loaded and saved as Nav2 does.

The YAML keys are those of ``nav2_map_server`` (``map_io.cpp``): ``image`` (relative names are
resolved against the YAML file's directory), ``resolution`` (metres per cell), ``origin``
(``[x, y, yaw]`` of the image's lower-left pixel's outer corner in the ``map`` frame: metres,
radians), ``negate`` (0/1 or a boolean), ``occupied_thresh`` and ``free_thresh`` are required;
``mode`` (``trinary``, ``scale`` or ``raw``, any case) defaults to ``trinary``. How pixels become
cells is in :mod:`virtual_borders.maps.image`.

The image's top row is the map's last row: this module flips rows once when it loads and once
when it saves, and nowhere else does.

Where Nav2 is silent or lax, this module is strict: ``resolution`` must be > 0, the origin
finite, and ``0 <= free_thresh < occupied_thresh <= 1``. The saver writes floats in full
precision (map_saver rounds to 3 digits), so that save-then-load gives back the same origin.
"""

from __future__ import annotations

import io
import logging
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np
import yaml
from PIL import Image

from virtual_borders.atomic import write_bytes_atomic, write_text_atomic
from virtual_borders.errors import MapError, MapLoadError
from virtual_borders.frames import Pose2D
from virtual_borders.maps.formats import IMAGE_FORMATS
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.maps.image import (
    EncodedImage,
    MapMode,
    Pixels,
    cells_from_pixels,
    parse_map_mode,
    pixels_from_cells,
)

__all__ = [
    "DEFAULT_LIMITS",
    "IMAGE_FORMATS",
    "MapLimits",
    "MapMetadata",
    "MapSaveError",
    "load_map",
    "load_map_metadata",
    "load_map_with_metadata",
    "read_pixels",
    "save_map",
]

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class MapLimits:
    """What a map image may be before it is decoded (checked on the image header).

    Attributes:
        max_cells: the most cells (width x height pixels) a map image may have: 64 million,
            e.g. 8000 x 8000 cells (400 m x 400 m at 5 cm). Loading takes about 4 bytes per
            cell at its peak (the decoded image, its integer samples and the int8 grid), so
            this bounds a load at about 0.3 GB; a larger image is refused with an error
            naming this limit before any pixel is decoded.
    """

    max_cells: int = 64_000_000

    def __post_init__(self) -> None:
        if not (isinstance(self.max_cells, int) and self.max_cells >= 1):
            raise MapError(f"max_cells must be a whole number >= 1, got {self.max_cells!r}")


DEFAULT_LIMITS: Final = MapLimits()

_PIL_FORMATS: Final = {"pgm": "PPM", "png": "PNG", "bmp": "BMP"}
_REQUIRED_KEYS: Final = (
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
)


class MapSaveError(MapError):
    """A map cannot be saved with the requested settings; names the file. Nothing is written."""

    def __init__(self, path: Path | str, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


@dataclass(frozen=True, slots=True)
class MapMetadata:
    """The contents of a map_server YAML file.

    Attributes:
        image: path of the image file (as loaded: resolved against the YAML file's directory).
        mode: how grey levels become cells: ``trinary`` (default), ``scale`` or ``raw``.
        resolution: cell edge length in metres (> 0).
        origin: pose of the map's cell (0, 0) outer corner (the image's lower-left pixel) in the
            ``map`` frame, metres and radians.
        negate: True when white means occupied and black free.
        occupied_thresh: occupancy fraction in [0, 1] above which a cell is occupied.
        free_thresh: occupancy fraction in [0, 1] below which a cell is free
            (``free_thresh < occupied_thresh``).
    """

    image: Path = Path("map.pgm")
    mode: MapMode = "trinary"
    resolution: float = 0.05
    origin: Pose2D = field(default_factory=Pose2D)
    negate: bool = False
    occupied_thresh: float = 0.65
    free_thresh: float = 0.25

    def __post_init__(self) -> None:
        parse_map_mode(self.mode)
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise MapError(f"resolution must be a positive number of metres, got {self.resolution}")
        if not self.origin.is_finite():
            raise MapError(f"origin must be finite, got {self.origin}")
        f, o = self.free_thresh, self.occupied_thresh
        if not (math.isfinite(f) and math.isfinite(o) and 0.0 <= f < o <= 1.0):
            raise MapError(
                f"thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1, "
                f"got free_thresh {f} and occupied_thresh {o}"
            )


# -- reading the YAML -----------------------------------------------------------------------
def _read_yaml(path: Path) -> dict[object, object]:
    """The top-level mapping of a YAML file; MapLoadError naming it otherwise."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MapLoadError(path, "map YAML file does not exist") from None
    except UnicodeDecodeError:
        raise MapLoadError(path, "map YAML file is not UTF-8 text") from None
    except OSError as exc:
        raise MapLoadError(path, f"cannot read map YAML file: {exc.strerror}") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise MapLoadError(path, f"invalid YAML{where}: {problem}") from None
    if not isinstance(doc, dict):
        raise MapLoadError(path, "expected a mapping of map_server keys (image, resolution, ...)")
    return doc


def _as_float(value: object, key: str) -> float:
    """A YAML number (or a string that reads as one, as yaml-cpp allows)."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise MapError(f"'{key}' must be a number, got {value!r}")
    try:
        return float(value)
    except ValueError:
        raise MapError(f"'{key}' must be a number, got {value!r}") from None


def _as_image_name(value: object) -> str:
    if isinstance(value, bool) or not isinstance(value, str | int):
        raise MapError(f"'image' must be a file name, got {value!r}")
    name = str(value)
    if not name.strip():
        raise MapError("'image' is empty")
    return name


def _as_origin(value: object) -> Pose2D:
    if not isinstance(value, list) or len(value) != 3:
        raise MapError(f"'origin' must be a list [x, y, yaw] of 3 numbers, got {value!r}")
    x, y, yaw = (_as_float(v, "origin") for v in value)
    return Pose2D(x, y, yaw)


def _as_negate(value: object) -> bool:
    """Nav2 reads ``negate`` as an int (non-zero is true) and falls back to a boolean."""
    if isinstance(value, bool | int):
        return bool(value)
    raise MapError(f"'negate' must be 0, 1 or a boolean, got {value!r}")


def _metadata_from_doc(doc: dict[object, object], yaml_path: Path) -> MapMetadata:
    missing = [key for key in _REQUIRED_KEYS if key not in doc]
    if missing:
        raise MapError(f"missing key(s): {', '.join(missing)}")
    image = Path(_as_image_name(doc["image"]))
    return MapMetadata(
        image=image if image.is_absolute() else yaml_path.parent / image,
        mode=parse_map_mode(doc["mode"]) if "mode" in doc else "trinary",
        resolution=_as_float(doc["resolution"], "resolution"),
        origin=_as_origin(doc["origin"]),
        negate=_as_negate(doc["negate"]),
        occupied_thresh=_as_float(doc["occupied_thresh"], "occupied_thresh"),
        free_thresh=_as_float(doc["free_thresh"], "free_thresh"),
    )


def load_map_metadata(yaml_path: Path | str) -> MapMetadata:
    """Read and check a map_server YAML file; MapLoadError naming it when it is bad.

    The image path is resolved against the YAML file's directory (``~/`` in ``yaml_path`` is
    expanded, as Nav2 does); the image itself is not opened here.
    """
    path = Path(yaml_path).expanduser()
    doc = _read_yaml(path)
    try:
        return _metadata_from_doc(doc, path)
    except MapLoadError:
        raise
    except MapError as exc:
        raise MapLoadError(path, str(exc)) from None


# -- reading the image ----------------------------------------------------------------------
def _to_pixels(img: Image.Image) -> Pixels:
    """Pillow image -> samples map_server sees (palette and odd modes become RGB(A)), as
    integer arrays (uint16 sums of 8-bit samples, uint32 for 16-bit), never float64."""
    if img.mode in ("I;16", "I;16B", "I;16L", "I"):
        grey = np.clip(np.asarray(img), 0, 65535)
        return Pixels.from_grey(grey, max_value=65535.0)
    transparent = "transparency" in img.info
    if img.mode in ("1", "L") and not transparent:
        return Pixels.from_grey(np.asarray(img.convert("L")))
    if img.mode in ("L", "LA"):
        grey_alpha = np.asarray(img.convert("LA"))
        return Pixels.from_grey(grey_alpha[..., 0], grey_alpha[..., 1])
    if img.mode == "RGB" and not transparent:
        return Pixels(np.asarray(img).sum(axis=2, dtype=np.uint16))
    if img.mode == "F":
        raise MapError("floating-point images are not map images")
    has_alpha = transparent or "A" in img.getbands() or img.mode == "PA"
    if has_alpha:
        rgba = np.asarray(img.convert("RGBA"))
        return Pixels(rgba[..., :3].sum(axis=2, dtype=np.uint16), rgba[..., 3].copy())
    return Pixels(np.asarray(img.convert("RGB")).sum(axis=2, dtype=np.uint16))


def _check_size(img: Image.Image, limits: MapLimits) -> None:
    width, height = img.size
    if width * height > limits.max_cells:
        raise MapError(
            f"{width} x {height} = {width * height:,} cells is more than the limit of "
            f"{limits.max_cells:,} cells (MapLimits.max_cells)"
        )


def read_pixels(
    image_path: Path | str,
    named_by: Path | str | None = None,
    limits: MapLimits = DEFAULT_LIMITS,
) -> Pixels:
    """The samples of a map image (first frame), in image order; MapLoadError naming it.

    ``named_by`` (the YAML file that names the image) only improves the error message. An
    image of more than ``limits.max_cells`` pixels is refused from its header, before it is
    decoded. Pillow's warnings (a truncated file, an odd chunk) are logged as one line each
    (logger ``virtual_borders.maps.io``) instead of printed with a source line.
    """
    path = Path(image_path)
    by = f" named by {named_by}" if named_by is not None else ""
    if not path.is_file():
        what = "is not a file" if path.exists() else "does not exist"
        raise MapLoadError(path, f"map image{by} {what}")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with Image.open(path) as img:
                _check_size(img, limits)
                img.load()
                pixels = _to_pixels(img)
    except MapError as exc:
        raise MapLoadError(path, f"cannot use map image{by}: {exc}") from None
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as exc:
        raise MapLoadError(path, f"cannot read map image{by}: {exc}") from None
    for warning in caught:
        _LOG.warning("%s: %s", path, " ".join(str(warning.message).split()))
    return pixels


def load_map_with_metadata(
    yaml_path: Path | str, limits: MapLimits = DEFAULT_LIMITS
) -> tuple[OccupancyGrid, MapMetadata]:
    """Load a map_server map: the grid (ROS row order) and the YAML's metadata; an image of
    more than ``limits.max_cells`` cells is refused before it is decoded."""
    meta = load_map_metadata(yaml_path)
    pixels = read_pixels(meta.image, named_by=Path(yaml_path), limits=limits)
    cells = cells_from_pixels(
        pixels,
        mode=meta.mode,
        negate=meta.negate,
        occupied_thresh=meta.occupied_thresh,
        free_thresh=meta.free_thresh,
    )
    return OccupancyGrid(np.flipud(cells), meta.resolution, meta.origin), meta


def load_map(yaml_path: Path | str) -> OccupancyGrid:
    """Load a map_server map as an :class:`OccupancyGrid` (see :func:`load_map_with_metadata`)."""
    return load_map_with_metadata(yaml_path)[0]


# -- saving ---------------------------------------------------------------------------------
def _image_bytes(encoded: EncodedImage, image_format: str) -> bytes:
    if encoded.alpha is None:
        img = Image.fromarray(encoded.grey)  # 2-D uint8: "L"
    else:
        grey = encoded.grey
        img = Image.fromarray(np.dstack([grey, grey, grey, encoded.alpha]))  # "RGBA"
    buffer = io.BytesIO()
    img.save(buffer, format=_PIL_FORMATS[image_format])
    return buffer.getvalue()


def _yaml_text(meta: MapMetadata, image_name: str) -> str:
    doc = {
        "image": image_name,
        "mode": meta.mode,
        "resolution": float(meta.resolution),
        "origin": [float(meta.origin.x), float(meta.origin.y), float(meta.origin.yaw)],
        "negate": int(meta.negate),
        "occupied_thresh": float(meta.occupied_thresh),
        "free_thresh": float(meta.free_thresh),
    }
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def _checked_format(yaml_path: Path, image_format: str) -> str:
    fmt = image_format.lower().lstrip(".")
    if fmt not in IMAGE_FORMATS:
        raise MapSaveError(
            yaml_path, f"image format {image_format!r} is not one of {', '.join(IMAGE_FORMATS)}"
        )
    if yaml_path.suffix.lower() not in (".yaml", ".yml"):
        raise MapSaveError(yaml_path, "a map YAML file name must end in .yaml or .yml")
    return fmt


def save_map(
    grid: OccupancyGrid,
    yaml_path: Path | str,
    *,
    mode: MapMode = "trinary",
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.25,
    negate: bool = False,
    image_format: str = "pgm",
) -> MapMetadata:
    """Write ``grid`` as a map_server map: the image beside ``yaml_path``, then the YAML.

    The image is ``yaml_path`` with the suffix ``.<image_format>`` (``pgm``, ``png`` or ``bmp``)
    and the YAML names it relatively. Both are written atomically, image first. Loading the
    result gives back the same cells for every grid the mode can hold: ``trinary`` holds
    -1/0/100 and thresholds other values (``v <= rint(100 free_thresh)`` free, ``v >=
    rint(100 occupied_thresh)`` occupied, unknown between); ``scale`` holds every value but its
    unknown cells need alpha, so ``png``; ``raw`` holds every value. Grey levels are in
    :func:`virtual_borders.maps.image.pixels_from_cells`. Returns the metadata written (with the
    image's full path). MapSaveError (nothing written) for bad settings.
    """
    path = Path(yaml_path)
    fmt = _checked_format(path, image_format)
    image_path = path.with_suffix(f".{fmt}")
    try:
        meta = MapMetadata(
            image=image_path,
            mode=parse_map_mode(mode),
            resolution=grid.resolution,
            origin=grid.origin,
            negate=bool(negate),
            occupied_thresh=float(occupied_thresh),
            free_thresh=float(free_thresh),
        )
        encoded = pixels_from_cells(
            np.flipud(grid.cells),
            mode=meta.mode,
            negate=meta.negate,
            occupied_thresh=meta.occupied_thresh,
            free_thresh=meta.free_thresh,
        )
    except MapError as exc:
        raise MapSaveError(path, str(exc)) from None
    if encoded.alpha is not None and fmt != "png":
        raise MapSaveError(
            path, f"scale mode keeps unknown cells in the alpha channel: use png, not {fmt}"
        )
    write_bytes_atomic(image_path, _image_bytes(encoded, fmt))
    write_text_atomic(path, _yaml_text(meta, image_path.name))
    return meta
