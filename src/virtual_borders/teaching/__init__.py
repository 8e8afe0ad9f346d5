"""The teaching run: detection, following, the state machine and the border layer as one."""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.teaching.protocols import FrameFill, PixelRect, Robot, SensorFrame
    from virtual_borders.teaching.run import FeedbackTee, TeachingLog, run_teaching
    from virtual_borders.teaching.session import (
        CommittedBorder,
        SpotObservation,
        TeachingConfig,
        TeachingSession,
    )

__all__ = [
    "CommittedBorder",
    "FeedbackTee",
    "FrameFill",
    "PixelRect",
    "Robot",
    "SensorFrame",
    "SpotObservation",
    "TeachingConfig",
    "TeachingLog",
    "TeachingSession",
    "run_teaching",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "protocols": (
        "FrameFill",
        "PixelRect",
        "Robot",
        "SensorFrame",
    ),
    "run": (
        "FeedbackTee",
        "TeachingLog",
        "run_teaching",
    ),
    "session": (
        "CommittedBorder",
        "SpotObservation",
        "TeachingConfig",
        "TeachingSession",
    ),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
