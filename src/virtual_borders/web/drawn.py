"""Borders drawn on the page: the request body, the border it makes, and its preview.

A drawn border is ``{"kind": "polygon" | "separating", "points": [[x, y], ...], "keep_off":
[x, y], "name": "..."}`` in map-frame metres. It follows the rules of a taught border: the
points go through :func:`~virtual_borders.borders.polygonal_chain` (points closer than half a
cell merged; not simplified: a drawn vertex is meant), and the border is applied with
:func:`~virtual_borders.borders.apply_border` to the current posterior (a separating curve's
ends extended to the next obstacle, the line 8-connected, the fill 4-connected from the
keep-off point). The kind is the one drawn, not re-classified: a polygon drawn by taps does
not repeat its first point. The large-area warning is :func:`~virtual_borders.borders.area_warning`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.borders import (
    AreaWarning,
    AreaWarningConfig,
    Border,
    BorderKind,
    BorderLayer,
    BorderResult,
    apply_border,
    area_warning,
    new_border_id,
    polygonal_chain,
)
from virtual_borders.borders.model import MAX_NAME_CHARS, MAX_NOTE_CHARS
from virtual_borders.errors import BorderError
from virtual_borders.web.render import mask_outline

__all__ = [
    "MAX_DRAWN_POINTS",
    "MAX_NAME_CHARS",
    "MAX_NOTE_CHARS",
    "DrawnBorder",
    "InvalidDrawingError",
    "Preview",
    "parse_drawn",
    "parse_points",
    "preview",
]

#: Most points a drawn border may have (a drag is thinned by the page before it is sent).
MAX_DRAWN_POINTS = 500

_KINDS = {kind.value: kind for kind in BorderKind}


class InvalidDrawingError(BorderError):
    """A drawn border cannot be made (HTTP 422): the reason is the message."""


@dataclass(frozen=True, eq=False)
class DrawnBorder:
    """A border as the page drew it (map-frame metres)."""

    kind: BorderKind
    points: npt.NDArray[np.float64]
    keep_off: tuple[float, float]
    name: str


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidDrawingError(f"{what} must be a number, got {value!r}"[:200])
    number = float(value)
    if not math.isfinite(number):
        raise InvalidDrawingError(f"{what} must be finite")
    return number


def _xy(value: object, what: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise InvalidDrawingError(f"{what} must be [x, y] in metres")
    return _number(value[0], what), _number(value[1], what)


def parse_points(value: object) -> npt.NDArray[np.float64]:
    """``[[x, y], ...]`` (metres) as an (N, 2) array; :class:`InvalidDrawingError` if bad."""
    if not isinstance(value, list) or not value:
        raise InvalidDrawingError("points must be a non-empty list of [x, y] in metres")
    if len(value) > MAX_DRAWN_POINTS:
        raise InvalidDrawingError(f"at most {MAX_DRAWN_POINTS} points, got {len(value)}")
    return np.array([_xy(p, f"point {i}") for i, p in enumerate(value)], dtype=np.float64)


def text_field(body: Mapping[str, object], key: str, limit: int) -> str | None:
    """``body[key]`` as a stripped one-line-or-more text of at most ``limit`` characters."""
    if key not in body or body[key] is None:
        return None
    value = body[key]
    if not isinstance(value, str):
        raise InvalidDrawingError(f"{key} must be text")
    text = value.strip()
    if len(text) > limit:
        raise InvalidDrawingError(f"{key} is limited to {limit} characters, got {len(text)}")
    if any(not (c.isprintable() or c == "\n") for c in text):
        raise InvalidDrawingError(f"{key} must not hold control characters")
    return text


def parse_drawn(body: object) -> DrawnBorder:
    """The :class:`DrawnBorder` of a request body; :class:`InvalidDrawingError` if bad."""
    if not isinstance(body, dict):
        raise InvalidDrawingError("the body must be a JSON object")
    kind = _KINDS.get(str(body.get("kind")))
    if kind is None:
        raise InvalidDrawingError(f"kind must be one of {sorted(_KINDS)}, got {body.get('kind')!r}")
    points = parse_points(body.get("points"))
    keep_off = _xy(body.get("keep_off"), "keep_off")
    name = text_field(body, "name", MAX_NAME_CHARS) or ""
    return DrawnBorder(kind, points, keep_off, name)


def make_drawn_border(
    drawn: DrawnBorder, resolution_m: float, border_id: str | None = None
) -> Border:
    """The :class:`Border` of ``drawn`` (half-cell merge of its points; kind as drawn)."""
    chain = polygonal_chain(drawn.points, resolution_m)
    closes = len(chain) > 3 and np.hypot(*(chain[-1] - chain[0])) < resolution_m / 2
    if drawn.kind is BorderKind.POLYGON and closes:
        chain = chain[:-1]
    need = 3 if drawn.kind is BorderKind.POLYGON else 2
    if len(chain) < need:
        raise InvalidDrawingError(
            f"a {drawn.kind.value} border needs at least {need} points more than half a cell "
            f"({resolution_m / 2:.3f} m) apart, got {len(chain)}"
        )
    return Border(
        border_id if border_id is not None else new_border_id(),
        drawn.kind,
        chain,
        drawn.keep_off,
    )


@dataclass(frozen=True, eq=False)
class Preview:
    """What a drawn border would do to the current posterior."""

    border: Border
    result: BorderResult
    warning: AreaWarning | None

    def to_json(self, layer: BorderLayer, config: AreaWarningConfig) -> dict[str, object]:
        """The body of ``POST /api/preview``."""
        extended = self.result.extended_points
        drawn_line = {
            "type": "LineString",
            "coordinates": [[round(float(x), 4), round(float(y), 4)] for x, y in extended],
        }
        warning = self.warning
        return {
            "kind": self.border.kind.value,
            "points": self.border.points.round(4).tolist(),
            "keep_off": list(self.border.keep_off),
            "area_m2": round(self.result.keep_off_area_m2, 3),
            "free_share": round(self.result.free_share, 4),
            "max_free_share": config.max_free_share,
            "outline": mask_outline(layer.prior, self.result.keep_off_mask),
            "drawn_line": drawn_line,
            "warning": None
            if warning is None
            else {"message": warning.message, "free_share": round(warning.free_share, 4)},
        }


def preview(
    layer: BorderLayer, drawn: DrawnBorder, config: AreaWarningConfig, border_id: str | None = None
) -> Preview:
    """Apply ``drawn`` to ``layer``'s posterior (nothing is saved). A border that cannot be
    made raises :class:`InvalidDrawingError` with the reason (keep-off point on the line, on
    a wall or an earlier border, outside the map; too few points)."""
    border = make_drawn_border(drawn, layer.prior.resolution, border_id)
    try:
        result = apply_border(layer.posterior, border, layer.config, prior=layer.prior)
    except BorderError as exc:
        # the id is new to the person, L* is the paper's name: say it in the page's words
        reason = str(exc).replace(f"border {border.id}: ", "").replace("L* ", "the keep-off point ")
        raise InvalidDrawingError(reason) from None
    return Preview(border, result, area_warning(result, config))
