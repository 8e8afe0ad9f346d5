"""Temporal consistency: a candidate fixed to one world point while the robot moves is not the
pointer.

A person's spot jitters with the hand and moves along the floor with the person; a glint on a
glossy object or a standby LED stays at one point of the ``map`` frame. With depth, the camera
mount and the robot's pose every candidate has a map position; :class:`FixedPointFilter`
follows candidates from frame to frame (nearest neighbour within ``max_step_m``) and refuses a
track that has stayed within ``still_radius_m`` of where it was first seen for at least
``min_frames`` frames and ``min_still_s`` seconds while the robot drove ``min_travel_m`` or
turned ``min_turn_rad``. A track that ever moved beyond ``still_radius_m`` is the pointer's
(or at least not fixed to the world) and is never refused; neither is a candidate without
depth (nothing is known). Among the candidates that remain, the detector's order holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.detection.config import SpotDetection
from virtual_borders.detection.depth import SpotLocation, locate_spot
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D

__all__ = ["FixedPointFilter", "TemporalConfig"]


@dataclass(frozen=True)
class TemporalConfig:
    """Knobs of :class:`FixedPointFilter` (metres, seconds, radians, frames).

    Attributes:
        enabled: False passes every candidate through.
        still_radius_m: a track whose every map position lies within this of its first one
            has not moved (depth noise of a Kinect at 3 m is ~1.5 cm; a held pointer's
            tremor moves its spot by several centimetres within a second).
        max_step_m: a candidate continues the nearest track within this distance (m) of its
            last position.
        min_frames: a still track is refused only after this many frames...
        min_still_s: ...spanning at least this many seconds...
        min_travel_m: ...while the robot drove at least this far (m)...
        min_turn_rad: ...or turned at least this much (rad).
        forget_s: a track not seen for this long is forgotten.
    """

    enabled: bool = True
    still_radius_m: float = 0.02
    max_step_m: float = 0.3
    min_frames: int = 10
    min_still_s: float = 1.0
    min_travel_m: float = 0.25
    min_turn_rad: float = 0.35
    forget_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("still_radius_m", "max_step_m", "min_travel_m", "min_turn_rad", "forget_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be a finite number > 0, got {value!r}")
        if not (math.isfinite(self.min_still_s) and self.min_still_s >= 0):
            raise ConfigError("min_still_s must be a finite number >= 0")
        if self.min_frames < 2:
            raise ConfigError("min_frames must be >= 2")
        if self.max_step_m <= self.still_radius_m:
            raise ConfigError("max_step_m must exceed still_radius_m")


@dataclass
class _Track:
    anchor: npt.NDArray[np.float64]  # map xyz where first seen
    last: npt.NDArray[np.float64]
    first_s: float
    last_s: float
    first_pose: Pose2D
    frames: int = 1
    moved: bool = False
    travel_m: float = 0.0
    turn_rad: float = 0.0


class FixedPointFilter:
    """Refuses candidates fixed to the world while the robot moves (see the module doc)."""

    def __init__(self, config: TemporalConfig | None = None) -> None:
        self.config = config or TemporalConfig()
        self._tracks: list[_Track] = []
        self._located: dict[SpotDetection, SpotLocation] = {}

    def reset(self) -> None:
        """Forget every track."""
        self._tracks = []
        self._located = {}

    def location(self, det: SpotDetection) -> SpotLocation | None:
        """The map position the last :meth:`filter` call computed for ``det`` (one of the
        candidates it was given), None when it computed none (no depth at the spot, the
        rule disabled, the pose lost). Saves the caller a second ``locate_spot`` of the same
        frame's detection: the same function of the same arguments."""
        return self._located.get(det)

    def choose(
        self,
        found: list[SpotDetection],
        stamp_s: float,
        *,
        depth: npt.NDArray[np.generic[object]] | None,
        camera_info: CameraInfo,
        mount: CameraMount,
        pose: Pose2D,
    ) -> SpotDetection | None:
        """The first of ``found`` (the detector's order) that is not fixed to the world."""
        kept = self.filter(
            found, stamp_s, depth=depth, camera_info=camera_info, mount=mount, pose=pose
        )
        return kept[0] if kept else None

    def filter(
        self,
        found: list[SpotDetection],
        stamp_s: float,
        *,
        depth: npt.NDArray[np.generic[object]] | None,
        camera_info: CameraInfo,
        mount: CameraMount,
        pose: Pose2D,
    ) -> list[SpotDetection]:
        """``found`` without the candidates fixed to the world, order kept."""
        cfg = self.config
        self._located = {}
        if not cfg.enabled:
            return found
        self._tracks = [t for t in self._tracks if stamp_s - t.last_s <= cfg.forget_s]
        kept: list[SpotDetection] = []
        used: set[int] = set()
        for det in found:
            location = (
                locate_spot(det, depth, camera_info, mount, pose) if pose.is_finite() else None
            )
            if location is None:
                kept.append(det)
                continue
            self._located[det] = location
            track = self._update(np.asarray(location.map, np.float64), stamp_s, pose, used)
            if not self._fixed(track):
                kept.append(det)
        return kept

    def _update(
        self, point: npt.NDArray[np.float64], stamp_s: float, pose: Pose2D, used: set[int]
    ) -> _Track:
        cfg = self.config
        best, best_d = -1, cfg.max_step_m
        for i, track in enumerate(self._tracks):
            d = float(np.linalg.norm(point - track.last))
            if i not in used and d <= best_d:
                best, best_d = i, d
        if best < 0:
            self._tracks.append(_Track(point, point, stamp_s, stamp_s, pose))
            used.add(len(self._tracks) - 1)
            return self._tracks[-1]
        track = self._tracks[best]
        used.add(best)
        if track.last_s >= stamp_s:  # seen in this frame already (a second search of it)
            return track
        track.last, track.last_s, track.frames = point, stamp_s, track.frames + 1
        if float(np.linalg.norm(point - track.anchor)) > cfg.still_radius_m:
            track.moved = True
        start = track.first_pose
        track.travel_m = max(track.travel_m, math.hypot(pose.x - start.x, pose.y - start.y))
        turn = abs(math.remainder(pose.yaw - start.yaw, math.tau))
        track.turn_rad = max(track.turn_rad, turn)
        return track

    def _fixed(self, track: _Track) -> bool:
        cfg = self.config
        return (
            not track.moved
            and track.frames >= cfg.min_frames
            and track.last_s - track.first_s >= cfg.min_still_s
            and (track.travel_m >= cfg.min_travel_m or track.turn_rad >= cfg.min_turn_rad)
        )
