"""What the robot shows the person: an LED colour per state and a beep pattern per change."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol

__all__ = [
    "STATE_LED",
    "Beep",
    "Feedback",
    "FeedbackLog",
    "LedColor",
    "TeachingState",
]


class TeachingState(enum.Enum):
    """The three states of the paper's teaching process."""

    START = "start"
    RECORD = "record"
    KEEP_OFF = "keep_off"


@dataclass(frozen=True, slots=True)
class LedColor:
    """An LED colour, RGB in 0..1 (as ``std_msgs/ColorRGBA``), with a human name."""

    name: str
    r: float
    g: float
    b: float


#: Start: blue (idle, waiting), Record: green (go, follow me), Keep Off: red (this side is banned).
STATE_LED: dict[TeachingState, LedColor] = {
    TeachingState.START: LedColor("blue", 0.0, 0.0, 1.0),
    TeachingState.RECORD: LedColor("green", 0.0, 1.0, 0.0),
    TeachingState.KEEP_OFF: LedColor("red", 1.0, 0.0, 0.0),
}


class Beep(enum.Enum):
    """Named beep patterns; the value is the pattern as tone/pause durations in ms."""

    START_RECORD = "short-short"  # Start -> Record
    RECORD_KEEP_OFF = "short-long"  # Record -> Keep Off
    COMMIT = "long"  # Keep Off -> Start, border committed
    BACK = "long-short"  # a step back (Record -> Start, Keep Off -> Record)
    UNDO = "long-long"  # previous in Start removed the last border
    ERROR = "low-low-low"  # an event that could not be carried out
    # after COMMIT: the path nearly closed but ended more than close_distance_m from its start,
    # so the border is a separating curve extended to the walls, not a polygon
    NOT_CLOSED = "long-short-short"


class Feedback(Protocol):
    """A sink for the robot's signals (real LED and buzzer, a ROS topic, or a log)."""

    def show_state(self, state: TeachingState, led: LedColor) -> None: ...

    def beep(self, pattern: Beep) -> None: ...


@dataclass
class FeedbackLog:
    """A :class:`Feedback` that remembers everything, with the time it was told (seconds)."""

    states: list[tuple[float, TeachingState, LedColor]] = field(default_factory=list)
    beeps: list[tuple[float, Beep]] = field(default_factory=list)
    clock_s: float = 0.0

    def show_state(self, state: TeachingState, led: LedColor) -> None:
        self.states.append((self.clock_s, state, led))

    def beep(self, pattern: Beep) -> None:
        self.beeps.append((self.clock_s, pattern))

    @property
    def current_state(self) -> TeachingState | None:
        return self.states[-1][1] if self.states else None
