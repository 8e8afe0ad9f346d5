"""The live teaching view's data: what the robot is doing now, as an in-process feed.

A producer (the simulator's teaching loop, or the ROS node through a thin adapter) publishes
:class:`LiveUpdate` values and camera frames into a :class:`LiveHub`; the web app reads the
newest of each (``GET /api/live`` streams them as Server-Sent Events, ``GET
/api/live/eyes.jpg`` draws the borders into the newest frame). The hub keeps only the newest
values: a slow page never holds up the robot.

:class:`TeachingObserver` is the producer for any :class:`~virtual_borders.teaching.Robot`: it
wraps the robot (a frame is kept when sensed, an update published after each command, i.e.
after the session processed the frame) and is a :class:`~virtual_borders.interaction.Feedback`
(a state change is published at once). The ROS node can do the same from its own callbacks.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import STATE_LED, Beep, LedColor, TeachingState
from virtual_borders.teaching.protocols import Robot, SensorFrame
from virtual_borders.teaching.session import TeachingSession

__all__ = [
    "CameraView",
    "LiveConfig",
    "LiveFeed",
    "LiveHub",
    "LiveUpdate",
    "TeachingObserver",
    "update_json",
]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class LiveConfig:
    """How the live view is fed and streamed.

    Attributes:
        stream_rate_hz: most updates per second sent to a page (the issue asks >= 5).
        heartbeat_s: a comment line is sent after this long without an update, seconds.
        path_points: most points of the robot's path kept (oldest dropped).
        path_step_m: a new path point is kept once the robot moved this far, metres.
        jpeg_quality: quality (1..100) of the camera picture.
    """

    stream_rate_hz: float = 10.0
    heartbeat_s: float = 10.0
    path_points: int = 2000
    path_step_m: float = 0.05
    jpeg_quality: int = 80

    def __post_init__(self) -> None:
        if not 0.5 <= self.stream_rate_hz <= 60.0:
            raise ConfigError(f"stream_rate_hz must be in 0.5..60, got {self.stream_rate_hz}")
        if not self.heartbeat_s > 0 or self.path_points < 2 or not self.path_step_m >= 0:
            raise ConfigError("heartbeat_s > 0, path_points >= 2, path_step_m >= 0 required")
        if not 1 <= self.jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality must be in 1..100, got {self.jpeg_quality}")


@dataclass(frozen=True, eq=False)
class LiveUpdate:
    """The robot's teaching state at one moment (map frame, metres, radians).

    Attributes:
        stamp_s: the robot's time (sim or ROS time), seconds.
        state: the teaching state; ``led`` its LED colour.
        pose: the robot's estimated pose; None before the first one.
        path: (N, 2) the robot's recent positions, oldest first.
        last_spot: the last laser spot located (x, y), or None.
        recording: (M, 2) the pose history recorded so far in Record (empty otherwise).
        borders: how many borders the session holds.
    """

    stamp_s: float
    state: TeachingState
    led: LedColor
    pose: Pose2D | None
    path: FloatArray
    last_spot: tuple[float, float] | None
    recording: FloatArray
    borders: int = 0


@dataclass(frozen=True, eq=False)
class CameraView:
    """One camera frame with what is needed to draw into it."""

    stamp_s: float
    bgr: npt.NDArray[np.uint8]
    info: CameraInfo
    mount: CameraMount
    pose: Pose2D


#: Most points of a path or recording sent in one event (longer ones are thinned evenly).
MAX_SENT_POINTS = 400


def _xy_list(points: FloatArray) -> list[list[float]]:
    if len(points) > MAX_SENT_POINTS:
        keep = np.unique(np.linspace(0, len(points) - 1, MAX_SENT_POINTS).round().astype(int))
        points = points[keep]
    return [[round(float(x), 3), round(float(y), 3)] for x, y in points]


def update_json(update: LiveUpdate, sequence: int) -> dict[str, object]:
    """The JSON of one Server-Sent Event of ``GET /api/live``."""
    led = update.led
    pose = update.pose
    spot = update.last_spot
    return {
        "seq": sequence,
        "stamp_s": round(update.stamp_s, 3),
        "state": update.state.value,
        "led": {"name": led.name, "rgb": [led.r, led.g, led.b]},
        "pose": None
        if pose is None
        else {"x": round(pose.x, 3), "y": round(pose.y, 3), "yaw_rad": round(pose.yaw, 4)},
        "path": _xy_list(update.path),
        "last_spot": None if spot is None else [round(spot[0], 3), round(spot[1], 3)],
        "recording": _xy_list(update.recording),
        "borders": update.borders,
    }


class LiveFeed(Protocol):
    """What the web app reads: the newest update and frame, each with a sequence number that
    grows with every publication (0: nothing yet)."""

    def latest(self) -> tuple[int, LiveUpdate | None]: ...

    def latest_camera(self) -> tuple[int, CameraView | None]: ...

    @property
    def closed(self) -> bool:
        """No more updates will come: open streams end (the producer shuts down)."""
        ...


class LiveHub:
    """A thread-safe in-process :class:`LiveFeed`: producers publish, the app reads."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._update: LiveUpdate | None = None
        self._sequence = 0
        self._camera: CameraView | None = None
        self._camera_sequence = 0
        self._closed = False

    def close(self) -> None:
        """The producer is done: the page's open streams end (before a server shuts down)."""
        self._closed = True

    @property
    def closed(self) -> bool:
        return self._closed

    def publish(self, update: LiveUpdate) -> None:
        with self._lock:
            self._update = update
            self._sequence += 1

    def publish_camera(self, view: CameraView) -> None:
        with self._lock:
            self._camera = view
            self._camera_sequence += 1

    def latest(self) -> tuple[int, LiveUpdate | None]:
        with self._lock:
            return self._sequence, self._update

    def latest_camera(self) -> tuple[int, CameraView | None]:
        with self._lock:
            return self._camera_sequence, self._camera


class TeachingObserver:
    """A :class:`Robot` wrapper and :class:`Feedback` sink that feeds a :class:`LiveHub`.

    Build it around the robot, give it to the session's feedback (with a
    :class:`~virtual_borders.teaching.FeedbackTee`), then :meth:`attach` the session and pass
    the observer to :func:`~virtual_borders.teaching.run_teaching` as the robot. A caller that
    drives the session itself (the ROS node) builds it with ``robot=None`` and calls
    :meth:`frame_seen` and :meth:`frame_processed` around ``session.process_frame``.
    """

    def __init__(self, robot: Robot | None, hub: LiveHub, config: LiveConfig | None = None) -> None:
        self._robot = robot
        self._hub = hub
        self._config = config if config is not None else LiveConfig()
        self._session: TeachingSession | None = None
        self._path: list[tuple[float, float]] = []
        self._frame: SensorFrame | None = None
        self._state = TeachingState.START

    def attach(self, session: TeachingSession) -> None:
        """The session whose state, spot and recording are published."""
        self._session = session

    # -- for a caller that runs the session itself (the ROS node's frame callback) ------------
    def frame_seen(self, frame: SensorFrame) -> None:
        """A frame arrived (before the session processes it): keep it, publish the picture
        (the whole frame: asked for first, ``SensorFrame.complete``)."""
        frame.complete()
        self._frame = frame
        self._add_to_path(frame.pose)
        view = CameraView(frame.stamp_s, frame.bgr, frame.camera_info, frame.mount, frame.pose)
        self._hub.publish_camera(view)

    def frame_processed(self) -> None:
        """The session processed the last frame: publish the state, pose, spot, recording."""
        self._publish()

    # -- Robot -------------------------------------------------------------------------------
    def sense(self) -> SensorFrame | None:
        if self._robot is None:
            return None
        frame = self._robot.sense()
        if frame is not None:
            self.frame_seen(frame)
        return frame

    def drive(self, command: VelocityCommand) -> None:
        if self._robot is not None:
            self._robot.drive(command)
        self.frame_processed()

    def button_events(self) -> Sequence[Event]:
        return self._robot.button_events() if self._robot is not None else ()

    # -- Feedback ----------------------------------------------------------------------------
    def show_state(self, state: TeachingState, led: LedColor) -> None:
        self._state = state
        self._publish()

    def beep(self, pattern: Beep) -> None:
        """Beeps are not shown."""

    # -- internals ---------------------------------------------------------------------------
    def _add_to_path(self, pose: Pose2D) -> None:
        if not pose.is_finite():
            return
        if self._path:
            lx, ly = self._path[-1]
            if math.hypot(pose.x - lx, pose.y - ly) < self._config.path_step_m:
                return
        self._path.append((pose.x, pose.y))
        if len(self._path) > self._config.path_points:
            del self._path[: len(self._path) - self._config.path_points]

    def _publish(self) -> None:
        session = self._session
        frame = self._frame
        spot = None
        recording = np.empty((0, 2))
        borders = 0
        if session is not None:
            last = session.last_spot
            spot = None if last is None else (last.map_xyz[0], last.map_xyz[1])
            recording = session.recording[:, 1:3]
            borders = len(session.layer)
        self._hub.publish(
            LiveUpdate(
                stamp_s=frame.stamp_s if frame is not None else 0.0,
                state=self._state,
                led=STATE_LED[self._state],
                pose=frame.pose if frame is not None else None,
                path=np.array(self._path, dtype=np.float64).reshape(-1, 2),
                last_spot=spot,
                recording=recording,
                borders=borders,
            )
        )
