"""Simulator scenarios: a map, the floor's look, lighting, distractors and ground-truth borders.

A scenario is a small YAML file (shipped ones live in ``sim/data``); every length is in metres
and every point in the ``map`` frame (REP 103). The map is either a rectangular ``room``
(interior ``[0, width_m] x [0, height_m]``, walls outside it, optional furniture boxes) or a
ROS map_server ``file`` relative to the YAML. See ``sim/data/lab-01.yaml`` for every key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numpy as np
import numpy.typing as npt
import yaml

from virtual_borders.borders.model import BorderKind
from virtual_borders.errors import ScenarioError
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.sim.mapfile import read_map_file

__all__ = [
    "APPEARANCES",
    "BORDER_KINDS",
    "DATA_DIR",
    "DISTRACTOR_KINDS",
    "Distractor",
    "FloorRegion",
    "GroundTruthBorder",
    "Lighting",
    "Scenario",
    "SunPatch",
    "load_scenario",
    "resolve_scenario",
    "scenario_names",
    "shared_scenario",
]

DATA_DIR = Path(__file__).resolve().parent / "data"
#: Floor looks the renderer knows.
APPEARANCES = ("wood", "tiles", "carpet", "rug", "concrete")
#: The ``kind`` values a scenario's border may have (:class:`BorderKind` values).
BORDER_KINDS = tuple(k.value for k in BorderKind)
#: ``red_object``: a flat red thing on the floor; ``standby_led``: a tiny very bright red
#: light at ``height_m``; ``glossy``: a white specular highlight on the floor.
DISTRACTOR_KINDS = ("red_object", "standby_led", "glossy")

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GroundTruthBorder:
    """A virtual border the simulated person teaches, in ``map`` metres.

    Attributes:
        name: a label.
        kind: ``POLYGON`` (``points`` are the vertices, the first not repeated; the inside
            is kept off) or ``SEPARATING`` (``points`` is the curve; its ends meet walls or
            stop short of them, and the taught border is extended to obstacles); the YAML
            gives the kind's value (``polygon``, ``separating``).
        points: (N, 2) metres, N >= 3 for a polygon, >= 2 for a separating curve.
        keep_off: a point strictly inside the area to keep off (metres).
    """

    name: str
    kind: BorderKind
    points: FloatArray
    keep_off: tuple[float, float]

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
            raise ScenarioError(f"border {self.name!r}: points must be finite (N, 2) metres")
        if not isinstance(self.kind, BorderKind):
            raise ScenarioError(
                f"border {self.name!r}: kind must be a BorderKind, got {self.kind!r}"
            )
        need = self.kind.min_points
        if len(pts) < need:
            raise ScenarioError(f"border {self.name!r}: a {self.kind.label} needs >= {need} points")
        if not all(math.isfinite(v) for v in self.keep_off):
            raise ScenarioError(f"border {self.name!r}: keep_off must be finite")
        pts = pts.copy()
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "keep_off", (float(self.keep_off[0]), float(self.keep_off[1])))

    @property
    def closed(self) -> bool:
        """True for a closed kind (a polygon)."""
        return self.kind.closed

    @property
    def length_m(self) -> float:
        """Length in metres (a polygon's perimeter including the closing edge)."""
        return self.kind.length_m(self.points)

    def path(self) -> FloatArray:
        """The points to walk along: a polygon's first vertex is repeated at the end."""
        return np.vstack([self.points, self.points[:1]]) if self.closed else self.points.copy()


@dataclass(frozen=True, eq=False)
class FloorRegion:
    """A floor area with its own ``appearance`` (one of :data:`APPEARANCES`); polygon (N, 2) m.

    ``color_bgr`` tints the appearance (0..255 BGR); ``angle_rad`` turns its pattern.
    """

    name: str
    appearance: str
    polygon: FloatArray
    color_bgr: tuple[int, int, int] | None = None
    angle_rad: float = 0.0


@dataclass(frozen=True, eq=False)
class SunPatch:
    """A patch of sunlight on the floor: polygon (N, 2) m, brightness ``gain`` (x ambient)."""

    polygon: FloatArray
    gain: float = 1.8


@dataclass(frozen=True, eq=False)
class Lighting:
    """``ambient``: floor and wall brightness factor (1 = an ordinary lit room)."""

    ambient: float = 1.0
    sun_patches: tuple[SunPatch, ...] = ()


@dataclass(frozen=True)
class Distractor:
    """Something red or bright that is not the spot (see :data:`DISTRACTOR_KINDS`).

    ``xy`` map metres; ``size_m`` diameter on the floor; ``height_m`` above the floor.
    """

    kind: str
    xy: tuple[float, float]
    size_m: float = 0.1
    height_m: float = 0.0


@dataclass(frozen=True, eq=False)
class Scenario:
    """A world to teach in: the prior map, how it looks, and the borders to teach.

    Attributes:
        name, description: labels.
        prior: the occupancy grid before teaching (walls, furniture).
        floor_appearance: the base floor look; ``floor_regions`` are painted over it in order.
        lighting, distractors: see :class:`Lighting` and :class:`Distractor`.
        ground_truth: the borders the person teaches, in order.
        start_poses: the robot's start poses (map frame), at least one; runs cycle through
            them (run k starts from pose k modulo their number).
        wall_height_m: height walls are extruded to.
        texture_seed: seed of the procedural floor textures.
        source: the YAML the scenario came from, if any.
    """

    name: str
    description: str
    prior: OccupancyGrid
    floor_appearance: str = "wood"
    floor_regions: tuple[FloorRegion, ...] = ()
    lighting: Lighting = field(default_factory=Lighting)
    distractors: tuple[Distractor, ...] = ()
    ground_truth: tuple[GroundTruthBorder, ...] = ()
    start_poses: tuple[Pose2D, ...] = ()
    wall_height_m: float = 0.8
    texture_seed: int = 0
    source: Path | None = None

    @property
    def total_border_length_m(self) -> float:
        """Sum of the ground-truth border lengths in metres."""
        return float(sum(b.length_m for b in self.ground_truth))


# -- YAML parsing ----------------------------------------------------------------------------
def scenario_names() -> list[str]:
    """Names of the shipped scenarios: ``carpet``, ``lab-01`` .. ``lab-10``, the real map."""
    return sorted(p.stem for p in DATA_DIR.glob("*.yaml"))


def resolve_scenario(name_or_path: str | Path) -> Path:
    """The YAML file of a shipped scenario's name, or of a path.

    A bare name (a string without suffix or folder, such as ``demo``) is a shipped scenario
    when one has that name, whatever the current folder holds: a folder ``demo`` left by
    ``vborders demo --out demo`` does not hide it. Anything else is a path to a file.

    Raises:
        ScenarioError: an unknown name, or a path that is a folder.
    """
    text = str(name_or_path)
    path = Path(name_or_path)
    bare = isinstance(name_or_path, str) and not path.suffix and path.name == text
    shipped = DATA_DIR / f"{text}.yaml"
    if bare and shipped.is_file():
        return shipped
    if path.is_dir():
        raise ScenarioError(
            f"{path}: is a folder, not a scenario YAML; "
            f"shipped scenarios: {', '.join(scenario_names())}"
        )
    if not path.suffix and not path.exists():
        raise ScenarioError(f"unknown scenario {text!r}; known: {', '.join(scenario_names())}")
    return path


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or any scenario YAML by path
    (:func:`resolve_scenario`).

    Raises:
        ScenarioError: unknown name, a folder, unreadable or malformed file.
    """
    return _load(resolve_scenario(name_or_path))[0]


#: :func:`shared_scenario`'s scenarios: YAML path -> (stamps of the files read, scenario)
_SHARED: dict[Path, tuple[tuple[tuple[Path, int, int], ...], Scenario]] = {}
_SHARED_MAX = 16


def shared_scenario(name_or_path: str | Path) -> Scenario:
    """:func:`load_scenario`, loaded once per process while its files are unchanged.

    Runs of one scenario in a process (an experiment's, a sweep's) then share one
    :class:`Scenario` object, so that what is built from it once per object (the world's
    textures, the renderer's tables: :func:`~virtual_borders.sim.simulation.world_for`) is
    built once, not for every run. A scenario is immutable (frozen, read-only arrays), so
    sharing it changes no run. The YAML and the map image it names are checked (modification
    time and size) on every call; a changed file is loaded again.
    """
    path = resolve_scenario(name_or_path).resolve()
    hit = _SHARED.get(path)
    if hit is not None and all(_stamp(f) == (f, m, n) for f, m, n in hit[0]):
        return hit[1]
    scenario, files = _load(path)
    if len(_SHARED) >= _SHARED_MAX:
        _SHARED.clear()
    _SHARED[path] = (tuple(_stamp(f) for f in files), scenario)
    return scenario


def _stamp(path: Path) -> tuple[Path, int, int]:
    try:
        st = path.stat()
    except OSError:
        return path, -1, -1
    return path, st.st_mtime_ns, st.st_size


def _load(path: Path) -> tuple[Scenario, tuple[Path, ...]]:
    """The scenario of YAML ``path`` and the files it was read from (the YAML, its map)."""
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror or exc})") from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a YAML mapping")
    try:
        return _parse(data, path), (path, *_map_files(data, path))
    except ScenarioError as exc:
        raise ScenarioError(f"{path}: {exc}") from exc
    except (TypeError, ValueError, KeyError, IndexError) as exc:
        raise ScenarioError(f"{path}: malformed ({type(exc).__name__}: {exc})") from exc


_T = TypeVar("_T")


def _get(data: Mapping[str, object], key: str, kind: type[_T], default: _T | None = None) -> _T:
    value: object = data.get(key, default)
    if value is None and default is None:
        raise ScenarioError(f"missing key {key!r}")
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise ScenarioError(f"{key!r} must be a {kind.__name__}, got {value!r}")
    return value


def _points(value: object, what: str, min_points: int = 1) -> FloatArray:
    try:
        pts = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{what}: points must be [[x, y], ...] metres") from exc
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < min_points or not np.isfinite(pts).all():
        raise ScenarioError(f"{what}: need >= {min_points} finite [x, y] points")
    return pts


def _xy(value: object, what: str) -> tuple[float, float]:
    pts = _points([value], what)
    return float(pts[0, 0]), float(pts[0, 1])


def _room_grid(room: Mapping[str, object], obstacles: Sequence[object]) -> OccupancyGrid:
    width = _get(room, "width_m", float)
    height = _get(room, "height_m", float)
    res = _get(room, "resolution_m", float, 0.025)
    wall = _get(room, "wall_thickness_m", float, 0.05)
    if width <= 0 or height <= 0 or res <= 0 or wall < res:
        raise ScenarioError("room needs positive width_m/height_m and wall_thickness_m >= cell")
    n_wall = round(wall / res)
    cols = round(width / res) + 2 * n_wall
    rows = round(height / res) + 2 * n_wall
    cells = np.full((rows, cols), 100, dtype=np.int8)
    cells[n_wall:-n_wall, n_wall:-n_wall] = 0
    origin = Pose2D(-n_wall * res, -n_wall * res, 0.0)
    for i, box in enumerate(obstacles):
        pts = _points(box, f"obstacle {i}", 2)
        (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
        eps = 1e-6  # box edges on cell edges stay there despite rounding
        c0, r0 = math.floor((x0 - origin.x) / res + eps), math.floor((y0 - origin.y) / res + eps)
        c1, r1 = math.ceil((x1 - origin.x) / res - eps), math.ceil((y1 - origin.y) / res - eps)
        cells[max(r0, 0) : max(r1, 0), max(c0, 0) : max(c1, 0)] = 100
    return OccupancyGrid(cells, res, origin)


def _map_files(data: Mapping[str, object], path: Path) -> tuple[Path, ...]:
    """The map_server YAML and its image that scenario ``data`` (of ``path``) reads, if any."""
    spec = data.get("map")
    if not isinstance(spec, dict) or not isinstance(spec.get("file"), str):
        return ()
    map_yaml = path.parent / spec["file"]
    try:
        image = yaml.safe_load(map_yaml.read_text(encoding="utf-8")).get("image")
    except (OSError, yaml.YAMLError, AttributeError, UnicodeDecodeError):
        image = None
    return (map_yaml,) if not isinstance(image, str) else (map_yaml, map_yaml.parent / image)


def _parse_map(data: Mapping[str, object], path: Path) -> OccupancyGrid:
    spec = _get(data, "map", dict)
    if "file" in spec:
        return read_map_file(path.parent / _get(spec, "file", str))
    return _room_grid(_get(spec, "room", dict), _get(spec, "obstacles", list, []))


def _parse_border(item: object, index: int) -> GroundTruthBorder:
    if not isinstance(item, dict):
        raise ScenarioError(f"border {index} must be a mapping")
    name = str(item.get("name", f"border-{index + 1}"))
    kind = _get(item, "kind", str)
    if kind not in BORDER_KINDS:
        raise ScenarioError(f"border {name!r}: kind must be one of {BORDER_KINDS}, got {kind!r}")
    return GroundTruthBorder(
        name=name,
        kind=BorderKind(kind),
        points=_points(item.get("points"), f"border {name!r}", 2),
        keep_off=_xy(item.get("keep_off"), f"border {name!r} keep_off"),
    )


def _parse_floor(data: Mapping[str, object]) -> tuple[str, tuple[FloorRegion, ...]]:
    floor = _get(data, "floor", dict, {})
    base = _get(floor, "appearance", str, "wood")
    regions = []
    for i, item in enumerate(_get(floor, "regions", list, [])):
        appearance = _get(item, "appearance", str)
        color = item.get("color_bgr")
        regions.append(
            FloorRegion(
                name=str(item.get("name", f"region-{i + 1}")),
                appearance=appearance,
                polygon=_points(item.get("polygon"), f"floor region {i}", 3),
                color_bgr=None if color is None else (int(color[0]), int(color[1]), int(color[2])),
                angle_rad=_get(item, "angle_rad", float, 0.0),
            )
        )
    for app in [base, *(r.appearance for r in regions)]:
        if app not in APPEARANCES:
            raise ScenarioError(f"unknown floor appearance {app!r}; known: {APPEARANCES}")
    return base, tuple(regions)


def _parse_lighting(data: Mapping[str, object]) -> Lighting:
    spec = _get(data, "lighting", dict, {})
    ambient = _get(spec, "ambient", float, 1.0)
    if not 0.05 <= ambient <= 3.0:
        raise ScenarioError("lighting ambient must lie in 0.05..3")
    patches = tuple(
        SunPatch(_points(p.get("polygon"), "sun patch", 3), _get(p, "gain", float, 1.8))
        for p in _get(spec, "sun_patches", list, [])
    )
    return Lighting(ambient, patches)


def _parse_distractors(data: Mapping[str, object]) -> tuple[Distractor, ...]:
    out = []
    for item in _get(data, "distractors", list, []):
        kind = _get(item, "kind", str)
        if kind not in DISTRACTOR_KINDS:
            raise ScenarioError(f"unknown distractor {kind!r}; known: {DISTRACTOR_KINDS}")
        out.append(
            Distractor(
                kind,
                _xy(item.get("xy"), f"distractor {kind}"),
                _get(item, "size_m", float, 0.1),
                _get(item, "height_m", float, 0.0),
            )
        )
    return tuple(out)


def _parse(data: Mapping[str, object], path: Path) -> Scenario:
    prior = _parse_map(data, path)
    base, regions = _parse_floor(data)
    borders = tuple(_parse_border(b, i) for i, b in enumerate(_get(data, "borders", list)))
    if not borders:
        raise ScenarioError("a scenario needs at least one border")
    starts = []
    for i, item in enumerate(_get(data, "start_poses", list)):
        vals = [float(v) for v in item]
        if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
            raise ScenarioError(f"start pose {i} must be [x, y, yaw]")
        starts.append(Pose2D(*vals))
    if not starts:
        raise ScenarioError(
            "a scenario needs at least one start pose: start_poses: [[x, y, yaw], ...] "
            "(map metres, radians; runs cycle through them, so five give five different starts)"
        )
    for pose in starts:
        cell = prior.cell_at(pose.x, pose.y)
        if cell is None or prior.cells[cell[1], cell[0]] != 0:
            raise ScenarioError(f"start pose ({pose.x}, {pose.y}) is not on a free cell")
    wall_height = _get(data, "wall_height_m", float, 0.8)
    if wall_height <= 0:
        raise ScenarioError("wall_height_m must be positive")
    return Scenario(
        name=_get(data, "name", str, path.stem),
        description=_get(data, "description", str, ""),
        prior=prior,
        floor_appearance=base,
        floor_regions=regions,
        lighting=_parse_lighting(data),
        distractors=_parse_distractors(data),
        ground_truth=borders,
        start_poses=tuple(starts),
        wall_height_m=wall_height,
        texture_seed=int(_get(data, "texture_seed", int, 0)),
        source=path,
    )
