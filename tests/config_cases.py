"""Config dataclasses with every kind of leaf the generic config walk supports, shared by the
tests of :mod:`virtual_borders.configtree` and of its ROS adapter. Import as
``from tests.config_cases import Outer``."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from virtual_borders.control import FollowerConfig
from virtual_borders.errors import ConfigError
from virtual_borders.interaction.events import BlinkCodeConfig

__all__ = ["Colour", "Inner", "Outer"]


class Colour(enum.Enum):
    RED = "red"
    BLUE = "blue"


@dataclass(frozen=True)
class Inner:
    gain_per_s: float = 1.5
    window_px: int = 7
    sizes_px: tuple[int, ...] = (3, 5)
    weights: tuple[float, ...] = ()
    limit_m: float | None = None
    offset_m: tuple[float, float] = (0.0, 0.5)
    ranges: tuple[tuple[int, int], ...] = ((1, 2), (5, 9))
    corners_m: tuple[tuple[float, float, float], ...] | None = None
    lookup: dict[str, int] = field(default_factory=dict)  # not a supported leaf: not exposed

    def __post_init__(self) -> None:
        if self.window_px <= 0:
            raise ConfigError("window_px must be positive")


@dataclass(frozen=True)
class Outer:
    inner: Inner = field(default_factory=Inner)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    blink: BlinkCodeConfig = field(default_factory=BlinkCodeConfig)
    colour: Colour = Colour.RED
    name: str = "robot"
    enabled: bool = True
    timeout_s: float = 1  # an int default for a float field stays a float parameter
    _private: int = 0
