"""Events from marker cards: showing the ``next`` or ``previous`` card for a while.

The marker device's counterpart of blink codes (:mod:`virtual_borders.interaction.blink`): a
*showing* of an event card begins with the first frame it is seen and lasts while it stays in
view, frames without it for up to ``gap_s`` included (motion blur, a finger over a corner).
A showing makes exactly one event, once it has lasted ``hold_s``; to say it again the person
takes the card away (out of view for longer than ``gap_s``) and shows it again.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from virtual_borders.errors import ConfigError
from virtual_borders.interaction.events import Event

__all__ = ["MarkerEventConfig", "MarkerEventDecoder"]


@dataclass(frozen=True, slots=True)
class MarkerEventConfig:
    """Timing of marker events, in seconds.

    Attributes:
        hold_s: an event card must be shown this long for its event (s).
        gap_s: the card may be missed for this long without ending the showing (s).
    """

    hold_s: float = 1.0
    gap_s: float = 0.4

    def __post_init__(self) -> None:
        if not self.hold_s > 0:
            raise ConfigError(f"hold_s must be positive, got {self.hold_s}")
        if not 0 <= self.gap_s < self.hold_s:
            raise ConfigError("need 0 <= gap_s < hold_s")


@dataclass(slots=True)
class _Showing:
    since_s: float
    last_seen_s: float
    fired: bool = False


class MarkerEventDecoder:
    """Turns the event cards seen in each frame into ``next`` / ``previous`` events."""

    def __init__(self, config: MarkerEventConfig | None = None) -> None:
        self.config = config or MarkerEventConfig()
        self._showings: dict[Event, _Showing] = {}

    def reset(self) -> None:
        self._showings.clear()

    def update(self, now_s: float, seen: Collection[Event]) -> list[Event]:
        """The events completed at ``now_s`` (s), given which event cards this frame shows."""
        out: list[Event] = []
        for event in (Event.NEXT, Event.PREVIOUS):
            showing = self._showings.get(event)
            if showing is not None and now_s - showing.last_seen_s > self.config.gap_s:
                del self._showings[event]
                showing = None
            if event not in seen:
                continue
            if showing is None:
                showing = self._showings[event] = _Showing(now_s, now_s)
            showing.last_seen_s = now_s
            if not showing.fired and now_s - showing.since_s >= self.config.hold_s - 1e-9:
                showing.fired = True
                out.append(event)
        return out

    def showing_since(self, event: Event) -> float | None:
        """When the current showing of ``event`` began (s), None when none is under way."""
        showing = self._showings.get(event)
        return None if showing is None else showing.since_s
