"""Borders as values: the polygonal chain of a taught path, its kind, and the ``Border`` record.

Follows the "Map Creation" section of Sprute et al. (IRC 2019): the robot's poses recorded
while it followed the laser spot form a polygonal chain in the ``map`` frame (metres). A chain
whose ends nearly meet and that is long enough to enclose something is a closed polygon;
any other chain is a separating curve, whose first and last segments are later extended as
rays (see :mod:`virtual_borders.borders.apply`).

Choices where the paper is silent:

* consecutive poses closer than half a map cell to the last kept point are merged (greedy,
  in the taught order); NaN or infinite poses are an error, not silently dropped;
* the chain is then simplified with Douglas-Peucker (``simplify_tolerance_m``, default 2.5 cm,
  half a cell of a 5 cm map) so that the end segments, which give the rays' directions, are
  not dominated by the jitter of single poses; the ends of the chain are kept exactly;
* "long enough" is the length of the open chain (the path walked), without the closing gap;
* a closed polygon's points do not repeat the first point; the closing segment is implicit.
"""

from __future__ import annotations

import enum
import math
import time
import uuid
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import shapely

from virtual_borders.errors import BorderError, ConfigError

__all__ = [
    "DEFAULT_CONFIG",
    "MAX_CREATED_S",
    "MAX_ID_CHARS",
    "MAX_NAME_CHARS",
    "MAX_NOTE_CHARS",
    "Border",
    "BorderConfig",
    "BorderKind",
    "chain_length_m",
    "classify_chain",
    "make_border",
    "new_border_id",
    "polygonal_chain",
]

FloatArray = npt.NDArray[np.float64]


class BorderKind(enum.Enum):
    """How a chain divides the map: a closed ``POLYGON`` or an open ``SEPARATING`` curve."""

    POLYGON = "polygon"
    SEPARATING = "separating"


@dataclass(frozen=True)
class BorderConfig:
    """Parameters of border creation (all distances in metres, map frame).

    Attributes:
        close_distance_m: a chain is closed when its first-to-last gap is below this.
        min_polygon_length_m: ... and when the open chain is at least this long; a shorter
            chain cannot enclose anything and is a separating curve.
        simplify_tolerance_m: Douglas-Peucker tolerance for the chain (0 keeps every point).
        end_fit_length_m: a separating curve's rays continue the straight line fitted (least
            squares) to this much chain at each end: the "linearised" end segment, robust to
            the jitter of the last few poses. A shorter chain is fitted whole.
        max_extension_m: a separating curve's end rays stop after this distance even in open
            space (``inf``: only an obstacle or the map edge stops them).
    """

    close_distance_m: float = 0.5
    min_polygon_length_m: float = 1.5
    simplify_tolerance_m: float = 0.025
    end_fit_length_m: float = 0.3
    max_extension_m: float = math.inf

    def __post_init__(self) -> None:
        checks = (
            ("close_distance_m", self.close_distance_m, False),
            ("min_polygon_length_m", self.min_polygon_length_m, False),
            ("simplify_tolerance_m", self.simplify_tolerance_m, False),
            ("end_fit_length_m", self.end_fit_length_m, False),
            ("max_extension_m", self.max_extension_m, True),
        )
        for name, value, may_be_inf in checks:
            bad_inf = math.isinf(value) and not may_be_inf
            if math.isnan(value) or bad_inf or value < 0:
                raise ConfigError(f"{name} must be a finite number >= 0 metres, got {value}")
        if self.close_distance_m == 0:
            raise ConfigError("close_distance_m must be > 0 metres")


#: The default configuration, shared by every function's default argument.
DEFAULT_CONFIG = BorderConfig()


#: Longest border id, name and note (characters).
MAX_ID_CHARS = 128
MAX_NAME_CHARS = 128
MAX_NOTE_CHARS = 4000
#: Latest creation time a border may have: 9999-12-31T23:59:59Z, seconds since the epoch.
MAX_CREATED_S = 253402300799.0


def _check_id(border_id: object) -> None:
    if not isinstance(border_id, str) or not border_id:
        raise BorderError(f"border id must be a non-empty string, got {border_id!r}")
    if len(border_id) > MAX_ID_CHARS:
        raise BorderError(
            f"border id must be at most {MAX_ID_CHARS} characters, got {len(border_id)}: "
            f"{border_id[:20]!r}..."
        )
    bad = [c for c in border_id if c.isspace() or c in "/\\" or not c.isprintable()]
    if bad:
        raise BorderError(
            f"border id must not contain whitespace, '/', '\\' or control characters "
            f"(found {bad[0]!r}): {border_id!r}"
        )


def _checked_text(value: object, what: str, limit: int, multiline: bool = False) -> str:
    if not isinstance(value, str):
        raise BorderError(f"border {what} must be a string, got {value!r}")
    if len(value) > limit:
        raise BorderError(f"border {what} must be at most {limit} characters, got {len(value)}")
    allowed = "\n\t" if multiline else ""
    bad = [c for c in value if not c.isprintable() and c not in allowed]
    if bad:
        raise BorderError(f"border {what} must not contain control characters ({bad[0]!r})")
    return value


def new_border_id() -> str:
    """A fresh short border id: 8 hexadecimal digits."""
    return uuid.uuid4().hex[:8]


def _as_points(points: npt.ArrayLike, what: str) -> FloatArray:
    try:
        arr = np.array(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise BorderError(f"{what} must be numbers: {exc}") from None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise BorderError(f"{what} must have shape (N, 2) or (N, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise BorderError(f"{what} contain NaN or infinite values (first at index {bad})")
    return arr


def polygonal_chain(
    poses: npt.ArrayLike, resolution_m: float, *, simplify_tolerance_m: float = 0.0
) -> FloatArray:
    """The polygonal chain (N, 2) in metres of taught ``poses`` (N, 2) or (N, 3) ``x, y[, yaw]``.

    Consecutive points closer than half a cell (``resolution_m / 2``) to the last kept point are
    merged into it; the result is then simplified with Douglas-Peucker at
    ``simplify_tolerance_m`` (0: not simplified), keeping both ends. Raises
    :class:`BorderError` for NaN/infinite poses, a bad shape or a bad resolution. The result may
    have a single point (a path that never moved); :func:`make_border` refuses that.
    """
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise BorderError(f"resolution_m must be a positive number of metres, got {resolution_m}")
    arr = _as_points(poses, "poses")
    if arr.shape[0] == 0:
        raise BorderError("poses are empty: nothing was taught")
    xy = arr[:, :2]
    # Exact consecutive duplicates go first, vectorised; the half-cell merge is sequential.
    keep = np.ones(len(xy), dtype=bool)
    keep[1:] = np.any(xy[1:] != xy[:-1], axis=1)
    xy = xy[keep]
    min_step_sq = (resolution_m / 2.0) ** 2
    kept = [0]
    last = xy[0]
    for i in range(1, len(xy)):
        d = xy[i] - last
        if d[0] * d[0] + d[1] * d[1] >= min_step_sq:
            kept.append(i)
            last = xy[i]
    chain = np.ascontiguousarray(xy[kept])
    if simplify_tolerance_m > 0 and len(chain) > 2:
        line = shapely.LineString(chain)
        simple = shapely.simplify(line, simplify_tolerance_m, preserve_topology=False)
        chain = np.asarray(shapely.get_coordinates(simple), dtype=np.float64)
    return chain


def chain_length_m(chain: npt.ArrayLike, *, closed: bool = False) -> float:
    """Length in metres of a chain (N, 2); with ``closed`` the closing segment is included."""
    pts = np.asarray(chain, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return 0.0
    if closed:
        pts = np.vstack([pts, pts[:1]])
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def classify_chain(chain: npt.ArrayLike, config: BorderConfig = BorderConfig()) -> BorderKind:
    """``POLYGON`` when the first-to-last gap is below ``close_distance_m`` and the open chain
    is at least ``min_polygon_length_m`` long (and has 3 points); else ``SEPARATING``."""
    pts = _as_points(chain, "chain")[:, :2]
    if len(pts) < 3:
        return BorderKind.SEPARATING
    gap = float(np.hypot(*(pts[-1] - pts[0])))
    if gap < config.close_distance_m and chain_length_m(pts) >= config.min_polygon_length_m:
        return BorderKind.POLYGON
    return BorderKind.SEPARATING


@dataclass(frozen=True, eq=False)
class Border:
    """One taught virtual border.

    Attributes:
        id: unique id within a border layer (no whitespace).
        kind: closed polygon or separating curve.
        points: (N, 2) chain in the ``map`` frame, metres, as taught (before the rays of a
            separating curve are added); read-only. A polygon does not repeat its first point.
        keep_off: L*, the last laser spot (x, y) in the ``map`` frame, metres: the keep-off side.
        created_s: creation time, seconds since the Unix epoch, in
            [0, :data:`MAX_CREATED_S`] (year 1970 to 9999).
        name: what people call it (at most :data:`MAX_NAME_CHARS` characters, no control
            characters); ``""`` (the default) becomes the id.
        note: free text (at most :data:`MAX_NOTE_CHARS` characters), ``""`` when none.

    An id is at most :data:`MAX_ID_CHARS` characters without whitespace, ``/``, ``\\`` or
    control characters, so that it can be one segment of a URL path and a file name.
    """

    id: str
    kind: BorderKind
    points: FloatArray
    keep_off: tuple[float, float]
    created_s: float = field(default_factory=time.time)
    name: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        _check_id(self.id)
        if not isinstance(self.kind, BorderKind):
            raise BorderError(f"border kind must be a BorderKind, got {self.kind!r}")
        pts = _as_points(self.points, f"border {self.id} points")[:, :2].copy()
        need = 3 if self.kind is BorderKind.POLYGON else 2
        if len(pts) < need:
            raise BorderError(
                f"a {self.kind.value} border needs at least {need} points, got {len(pts)}"
            )
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)
        try:
            kx, ky = (float(v) for v in self.keep_off)
        except (TypeError, ValueError):
            raise BorderError(
                f"keep_off must be two numbers (x, y), got {self.keep_off!r}"
            ) from None
        if not (math.isfinite(kx) and math.isfinite(ky)):
            raise BorderError(f"keep_off must be finite, got ({kx}, {ky})")
        object.__setattr__(self, "keep_off", (kx, ky))
        created = float(self.created_s)
        if not (math.isfinite(created) and 0.0 <= created <= MAX_CREATED_S):
            raise BorderError(
                f"created_s must be seconds since 1970 up to the year 9999 "
                f"(0 to {MAX_CREATED_S:.0f}), got {self.created_s}"
            )
        object.__setattr__(self, "created_s", created)
        object.__setattr__(
            self, "name", _checked_text(self.name, "name", MAX_NAME_CHARS) or self.id
        )
        object.__setattr__(self, "note", _checked_text(self.note, "note", MAX_NOTE_CHARS, True))

    @property
    def length_m(self) -> float:
        """Chain length in metres; a polygon's includes the closing segment."""
        return chain_length_m(self.points, closed=self.kind is BorderKind.POLYGON)

    def same_as(self, other: Border) -> bool:
        """True when every field is equal (points exactly)."""
        return (
            self.id == other.id
            and self.kind is other.kind
            and bool(np.array_equal(self.points, other.points))
            and self.keep_off == other.keep_off
            and self.created_s == other.created_s
            and self.name == other.name
            and self.note == other.note
        )


def make_border(
    poses: npt.ArrayLike,
    keep_off_xy: npt.ArrayLike,
    resolution_m: float,
    config: BorderConfig = BorderConfig(),
    *,
    border_id: str | None = None,
    created_s: float | None = None,
    name: str = "",
    note: str = "",
) -> Border:
    """A :class:`Border` from taught ``poses`` (N, 2|3, map frame, metres) and L*.

    The chain is built by :func:`polygonal_chain` (half-cell merge of ``resolution_m``, then
    Douglas-Peucker at ``config.simplify_tolerance_m``) and classified by
    :func:`classify_chain`. A polygon whose last point fell within half a cell of its first
    drops that last point. Raises :class:`BorderError` when fewer than two distinct points
    remain. ``border_id`` defaults to :func:`new_border_id`, ``created_s`` to now.
    """
    chain = polygonal_chain(poses, resolution_m, simplify_tolerance_m=config.simplify_tolerance_m)
    if len(chain) < 2:
        raise BorderError(
            "the taught path is too short: all poses lie within half a cell "
            f"({resolution_m / 2:.3f} m) of each other"
        )
    kind = classify_chain(chain, config)
    closes_exactly = np.hypot(*(chain[-1] - chain[0])) < resolution_m / 2
    if kind is BorderKind.POLYGON and closes_exactly and len(chain) > 3:
        chain = chain[:-1]
    keep = np.asarray(keep_off_xy, dtype=np.float64).ravel()
    if keep.shape != (2,):
        raise BorderError(f"keep_off_xy must be two numbers (x, y), got shape {keep.shape}")
    return Border(
        id=border_id if border_id is not None else new_border_id(),
        kind=kind,
        points=chain,
        keep_off=(float(keep[0]), float(keep[1])),
        created_s=time.time() if created_s is None else created_s,
        name=name,
        note=note,
    )
