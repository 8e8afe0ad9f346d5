"""Interaction devices other than the laser pointer, for :class:`TeachingSession`.

The laser pointer is built into the session (detector, blink codes). Another device plugs in
as a :class:`GuidanceDevice`: for each frame it says where the point to follow is and which
events the person made; the session's state machine, follower, recording and border
creation are the same for every device. :class:`MarkerDevice` is the paper's baseline
(Sprute et al. 2017): ArUco marker cards, one to follow, one for ``next``, one for
``previous``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from virtual_borders.detection.aruco import (
    MarkerConfig,
    MarkerDetection,
    MarkerDetector,
    MarkerRole,
    marker_floor_point,
)
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.markers import MarkerEventConfig, MarkerEventDecoder
from virtual_borders.teaching.device_kind import DeviceKind
from virtual_borders.teaching.protocols import SensorFrame
from virtual_borders.teaching.session import SpotObservation

__all__ = [
    "DeviceKind",
    "DeviceReading",
    "GuidanceDevice",
    "MarkerDevice",
    "MarkerDeviceConfig",
]


@dataclass(frozen=True, slots=True)
class DeviceReading:
    """What a device saw in one frame: the point to follow (None: none) and the events."""

    point: SpotObservation | None
    events: tuple[Event, ...] = ()


class GuidanceDevice(Protocol):
    """A device that guides the robot and makes events, read once per frame."""

    def observe(self, frame: SensorFrame) -> DeviceReading: ...


@dataclass(frozen=True)
class MarkerDeviceConfig:
    """The marker cards (:class:`MarkerConfig`) and their event timing
    (:class:`MarkerEventConfig`)."""

    markers: MarkerConfig = field(default_factory=MarkerConfig)
    events: MarkerEventConfig = field(default_factory=MarkerEventConfig)


_ROLE_EVENT = {MarkerRole.NEXT: Event.NEXT, MarkerRole.PREVIOUS: Event.PREVIOUS}


class MarkerDevice:
    """Marker cards as a :class:`GuidanceDevice`: the floor point under the follow card is
    the point to follow; the ``next`` / ``previous`` card shown for ``hold_s`` is the event.

    ``last_detections`` keeps the frame's markers (for a live view or logs).
    """

    def __init__(self, config: MarkerDeviceConfig | None = None) -> None:
        self.config = config or MarkerDeviceConfig()
        self._detector = MarkerDetector(self.config.markers)
        self._decoder = MarkerEventDecoder(self.config.events)
        self.last_detections: list[MarkerDetection] = []

    def observe(self, frame: SensorFrame) -> DeviceReading:
        detections = self._detector.detect(frame.bgr, frame.camera_info)
        self.last_detections = detections
        seen = set()
        point: SpotObservation | None = None
        for det in detections:
            role = self.config.markers.role(det.marker_id)
            if role in _ROLE_EVENT:
                seen.add(_ROLE_EVENT[role])
            elif role is MarkerRole.FOLLOW and point is None:
                point = self._locate(frame, det)
        return DeviceReading(point, tuple(self._decoder.update(frame.stamp_s, seen)))

    def _locate(self, frame: SensorFrame, det: MarkerDetection) -> SpotObservation | None:
        where = marker_floor_point(det, frame.mount, frame.pose, self.config.markers.max_height_m)
        if where is None:
            return None
        return SpotObservation(frame.stamp_s, where.map, where.base, det.centre_px)
