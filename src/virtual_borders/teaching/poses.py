"""Robot poses as Nav2 robots give them: odometry composed with a map correction.

A ROS 2 robot running AMCL (or any localisation of REP 105) publishes two things:

* **odometry** ``odom -> base_link`` at 20-100 Hz: smooth, but it drifts without bound;
* a **map correction** ``map -> odom``: AMCL publishes its estimate ``map -> base_link``
  (``amcl_pose``) only after the robot moved ``update_min_d`` (0.25 m) or turned
  ``update_min_a`` (0.2 rad), and each estimate may jump.

TF gives the pose at a time ``t`` as ``map->odom (newest) * odom->base_link (at t)``, and so
does :class:`PoseEstimator`: odometry is buffered (:class:`PoseBuffer`) and interpolated at the
frame's stamp; each map pose ``M`` stamped ``s`` becomes the correction
``C = M * odom(s)^-1`` (what AMCL itself broadcasts as ``map -> odom``); the newest correction
is used for every later query. Before the first map pose there is no map pose at all (the node
drops frames with a warning). A pose topic at camera rate (``pose_source: pose``) is the same
buffer without a correction.

Time is the messages' stamps. :func:`stamp_age_s` judges a stamp against the node's clock: a
stamp up to ``clock_tolerance_s`` in the future (clocks of two machines that differ by a few
milliseconds under NTP/chrony) counts as age 0; a stamp further ahead is refused
(:class:`StampProblem.FUTURE`), because it would keep a watchdog quiet for as long as the
offset. This module does not import rclpy: the ROS node feeds it floats.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from enum import Enum

from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D, wrap_angle

__all__ = [
    "PoseBuffer",
    "PoseEstimator",
    "PoseEstimatorConfig",
    "PoseSource",
    "StampProblem",
    "StampedPose",
    "interpolate_pose",
    "relative_pose",
    "stamp_age_s",
    "stamp_problem",
]


class PoseSource(Enum):
    """Where the robot's map pose comes from."""

    #: ``odom`` (nav_msgs/Odometry) corrected by ``amcl_pose`` (map -> odom), the default
    ODOM_AMCL = "odom_amcl"
    #: one PoseWithCovarianceStamped topic in ``map`` at camera rate (no correction)
    POSE = "pose"


class StampProblem(Enum):
    """Why a stamp is not usable now."""

    STALE = "stale"
    FUTURE = "future"


@dataclass(frozen=True, slots=True)
class StampedPose:
    """A pose of ``base_link`` at ``stamp_s`` (s)."""

    stamp_s: float
    pose: Pose2D


@dataclass(frozen=True)
class PoseEstimatorConfig:
    """How poses are buffered and judged.

    Attributes:
        buffer_s: odometry (or pose-topic) history kept for interpolation (s).
        max_hold_s: a query up to this much newer than the newest sample gets the newest
            sample (no extrapolation); newer queries get no pose (s).
        max_age_s: a frame or pose older than this by its stamp is stale (s).
        clock_tolerance_s: a stamp up to this far ahead of the node's clock counts as now;
            further ahead it is refused as a clock offset (s).
    """

    buffer_s: float = 2.0
    max_hold_s: float = 0.1
    max_age_s: float = 0.3
    clock_tolerance_s: float = 0.05

    def __post_init__(self) -> None:
        if not (self.buffer_s > 0 and self.max_age_s > 0):
            raise ConfigError("buffer_s and max_age_s must be positive")
        if not (self.max_hold_s >= 0 and self.clock_tolerance_s >= 0):
            raise ConfigError("max_hold_s and clock_tolerance_s must not be negative")


def relative_pose(a: Pose2D, b: Pose2D) -> Pose2D:
    """``a^-1 * b``: pose ``b`` expressed in the frame of ``a`` (both in one parent frame)."""
    ((x, y),) = a.inverse_transform_points([[b.x, b.y]])
    return Pose2D(float(x), float(y), wrap_angle(b.yaw - a.yaw))


def _inverse(p: Pose2D) -> Pose2D:
    return relative_pose(p, Pose2D())


def interpolate_pose(a: StampedPose, b: StampedPose, stamp_s: float) -> Pose2D:
    """The pose at ``stamp_s`` between ``a`` and ``b``: positions linearly, yaw along the
    shorter arc (what tf2 does for two transforms with one rotation axis)."""
    span = b.stamp_s - a.stamp_s
    if span <= 0:
        return b.pose
    f = min(max((stamp_s - a.stamp_s) / span, 0.0), 1.0)
    dyaw = wrap_angle(b.pose.yaw - a.pose.yaw)
    return Pose2D(
        a.pose.x + f * (b.pose.x - a.pose.x),
        a.pose.y + f * (b.pose.y - a.pose.y),
        wrap_angle(a.pose.yaw + f * dyaw),
    )


def stamp_age_s(now_s: float, stamp_s: float, clock_tolerance_s: float) -> float | None:
    """Age of ``stamp_s`` at ``now_s`` (s, >= 0); None when it lies more than
    ``clock_tolerance_s`` in the future."""
    age = now_s - stamp_s
    if age < -clock_tolerance_s:
        return None
    return max(age, 0.0)


def stamp_problem(now_s: float, stamp_s: float, config: PoseEstimatorConfig) -> StampProblem | None:
    """What is wrong with a stamp now (stale, or too far in the future), or None."""
    age = stamp_age_s(now_s, stamp_s, config.clock_tolerance_s)
    if age is None:
        return StampProblem.FUTURE
    return StampProblem.STALE if age > config.max_age_s else None


class PoseBuffer:
    """Poses by stamp, the last ``buffer_s`` seconds; interpolated at a query stamp."""

    def __init__(self, config: PoseEstimatorConfig | None = None) -> None:
        self.config = config or PoseEstimatorConfig()
        self._stamps: list[float] = []
        self._poses: list[StampedPose] = []

    def __len__(self) -> int:
        return len(self._poses)

    @property
    def newest(self) -> StampedPose | None:
        return self._poses[-1] if self._poses else None

    def add(self, stamp_s: float, pose: Pose2D) -> bool:
        """Add a sample; False (ignored) when it is not finite or not newer than the newest."""
        if not (math.isfinite(stamp_s) and pose.is_finite()):
            return False
        if self._stamps and stamp_s <= self._stamps[-1]:
            return False
        self._stamps.append(stamp_s)
        self._poses.append(StampedPose(stamp_s, pose))
        cut = bisect.bisect_left(self._stamps, stamp_s - self.config.buffer_s)
        if cut > 0:
            del self._stamps[:cut], self._poses[:cut]
        return True

    def clear(self) -> None:
        self._stamps.clear()
        self._poses.clear()

    def at(self, stamp_s: float) -> Pose2D | None:
        """The pose at ``stamp_s``: interpolated between the samples around it, the newest up
        to ``max_hold_s`` after it; None before the oldest sample or further after the newest."""
        if not self._poses:
            return None
        newest = self._poses[-1]
        if stamp_s >= newest.stamp_s:
            return newest.pose if stamp_s - newest.stamp_s <= self.config.max_hold_s else None
        i = bisect.bisect_right(self._stamps, stamp_s)
        if i == 0:
            return None
        return interpolate_pose(self._poses[i - 1], self._poses[i], stamp_s)


class PoseEstimator:
    """The map pose of ``base_link`` at a stamp, from odometry + map correction (or a pose
    topic alone); see the module docstring."""

    def __init__(
        self, source: PoseSource = PoseSource.ODOM_AMCL, config: PoseEstimatorConfig | None = None
    ) -> None:
        self.source = source
        self.config = config or PoseEstimatorConfig()
        self._buffer = PoseBuffer(self.config)
        self._correction: StampedPose | None = None  # map -> odom, stamped by its map pose
        self._pending: StampedPose | None = None  # a map pose newer than the odometry
        self.corrections = 0

    @property
    def correction(self) -> Pose2D | None:
        """The newest map -> odom (None before the first map pose; identity for POSE)."""
        if self.source is PoseSource.POSE:
            return Pose2D()
        return None if self._correction is None else self._correction.pose

    @property
    def newest_stamp_s(self) -> float | None:
        """Stamp of the newest odometry (or pose-topic) sample."""
        newest = self._buffer.newest
        return None if newest is None else newest.stamp_s

    def add_odometry(self, stamp_s: float, odom_pose: Pose2D) -> bool:
        """An odometry sample ``odom -> base_link`` (or, for POSE, a map pose); a map pose
        that waited for odometry at its stamp is applied now."""
        added = self._buffer.add(stamp_s, odom_pose)
        pending = self._pending
        if added and pending is not None and stamp_s >= pending.stamp_s:
            self._pending = None
            self._apply(pending)
        return added

    def add_map_pose(self, stamp_s: float, map_pose: Pose2D) -> bool:
        """A localisation estimate ``map -> base_link`` (AMCL) at ``stamp_s``: the new
        correction is ``map_pose * odom(stamp_s)^-1``. An estimate newer than the newest
        odometry waits for it (the messages of two topics arrive in any order; True). False
        (ignored): not finite, older than the current correction's, or older than the
        odometry buffer."""
        if self.source is PoseSource.POSE or not map_pose.is_finite():
            return False
        if self._correction is not None and stamp_s < self._correction.stamp_s:
            return False
        newest = self.newest_stamp_s
        if newest is None or stamp_s > newest:
            self._pending = StampedPose(stamp_s, map_pose)
            return True
        return self._apply(StampedPose(stamp_s, map_pose))

    def _apply(self, map_pose: StampedPose) -> bool:
        odom = self._buffer.at(map_pose.stamp_s)
        if odom is None:
            return False
        self._correction = StampedPose(map_pose.stamp_s, map_pose.pose.compose(_inverse(odom)))
        self.corrections += 1
        return True

    def pose_at(self, stamp_s: float) -> Pose2D | None:
        """``map -> base_link`` at ``stamp_s`` (newest correction * odometry at the stamp)."""
        odom = self._buffer.at(stamp_s)
        correction = self.correction
        if odom is None or correction is None:
            return None
        return correction.compose(odom)
