"""Warnings about a border that was probably not meant as it came out.

The large-area warning: a border that keeps off much of the map is probably a mistake.

A 2 m line whose keep-off point lies on the wrong side can cut off most of a map (63 % of the
depot map in one trial; a keep-off point outside a polygon blocked 93 %). The web page's
preview, the CLI's ``teach`` and the ROS node's log all use :func:`area_warning`, so the same
border gets the same warning everywhere.

The share is that of :attr:`BorderResult.free_share`: the free cells of the map the border was
applied to (the prior plus the borders before it) that it turns into keep-off cells; unknown
cells it fills do not count.

The not-closed warning (:func:`not_closed_warning`): a recording that ends more than
``close_distance_m`` from its start but nearly closes a loop becomes a separating curve
extended to the walls, though a polygon was most likely meant. The teaching session logs it
and beeps :attr:`~virtual_borders.interaction.feedback.Beep.NOT_CLOSED`, the ROS node logs it,
``vborders teach`` prints it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from virtual_borders.borders.apply import BorderResult
from virtual_borders.borders.model import Border, BorderConfig, BorderKind, open_loop_gap_m
from virtual_borders.errors import ConfigError

__all__ = ["AreaWarning", "AreaWarningConfig", "area_warning", "not_closed_warning"]


@dataclass(frozen=True)
class AreaWarningConfig:
    """When a border's keep-off area is large enough to warn about.

    Attributes:
        max_free_share: a border that keeps off more than this share (0..1, a fraction of the
            map's free cells) gets a warning; default 0.25 (25 %): more than a quarter of the
            free space is rarely meant, while a room closed off in a flat of four rooms is not
            warned about. 1.0 never warns.
    """

    max_free_share: float = 0.25

    def __post_init__(self) -> None:
        share = self.max_free_share
        if not (math.isfinite(share) and 0.0 <= share <= 1.0):
            raise ConfigError(f"max_free_share must be a fraction in 0..1, got {share}")


@dataclass(frozen=True, slots=True)
class AreaWarning:
    """A border's keep-off area is above the limit.

    Attributes:
        free_share: the share (0..1) of the map's free space the border keeps off.
        max_free_share: the limit it exceeds (0..1).
        area_m2: the keep-off area, square metres.
    """

    free_share: float
    max_free_share: float
    area_m2: float

    @property
    def message(self) -> str:
        """One sentence for a person, e.g. for the page, the CLI and the log."""
        return (
            f"this border keeps off {self.free_share:.0%} of the map's free space "
            f"({self.area_m2:.1f} m², more than {self.max_free_share:.0%}): check that the "
            "keep-off point is on the side you mean"
        )


def area_warning(
    result: BorderResult, config: AreaWarningConfig = AreaWarningConfig()
) -> AreaWarning | None:
    """An :class:`AreaWarning` when ``result`` keeps off more than ``config.max_free_share``
    of the free space of the map it was applied to; None otherwise."""
    share = result.free_share
    if share <= config.max_free_share:
        return None
    return AreaWarning(share, config.max_free_share, result.keep_off_area_m2)


def not_closed_warning(border: Border, config: BorderConfig) -> str | None:
    """The warning for a separating curve whose recording nearly closed (see
    :func:`~virtual_borders.borders.model.open_loop_gap_m`), or None."""
    if border.kind is not BorderKind.SEPARATING:
        return None
    gap = open_loop_gap_m(border.points, config)
    if gap is None:
        return None
    return (
        f"border {border.id}: the recording ended {gap:.2f} m from its start (a polygon must "
        f"end within close_distance_m = {config.close_distance_m:.2f} m), so it became a "
        "separating curve extended to the walls; if a polygon was meant, undo it (previous "
        "in Start) and end the recording nearer its start"
    )
