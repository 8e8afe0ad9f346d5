"""What a real robot's drivers publish, made from the simulated robot's motion (no rclpy).

* **Odometry** (``odom -> base_link``) at ``odom_rate_hz``: the true motion between two
  simulation steps, with a scale error on distance and on rotation and a random walk on the
  heading, integrated; samples between steps are interpolated, so odometry is smooth and
  drifts without bound, as wheel odometry does.
* **AMCL** (``amcl_pose``, ``map -> base_link``): the simulation's localisation estimate
  (truth + bounded drift + jitter), published once at the start (the initial pose) and then
  only after the odometry moved ``update_min_d_m`` or turned ``update_min_a_rad`` since the
  last one (AMCL's ``update_min_d`` / ``update_min_a``, Nav2 defaults 0.25 m / 0.2 rad) and
  at least ``min_interval_s`` after it (AMCL's filter update takes a laser scan). Each
  estimate makes ``map -> odom`` jump by the odometry error accumulated since the last.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from virtual_borders.control.command import VelocityCommand
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.teaching.poses import StampedPose, interpolate_pose, relative_pose

__all__ = ["OdometrySample", "RealisticSensors", "RealisticSensorsConfig"]

_KEEP_STEPS = 64  # simulation steps kept for interpolation (> what one node tick takes)


@dataclass(frozen=True)
class RealisticSensorsConfig:
    """Rates and errors of the simulated drivers (see the module docstring).

    Attributes:
        odom_rate_hz: odometry messages per second.
        odom_linear_scale: odometry distance per true distance (1.02: 2 % too long).
        odom_angular_scale: odometry rotation per true rotation.
        odom_heading_walk_rad: std of the heading random walk per metre travelled (rad).
        update_min_d_m: AMCL publishes after this much translation (m).
        update_min_a_rad: ... or this much rotation (rad).
        min_interval_s: ... and never sooner than this after its last estimate (s).
    """

    odom_rate_hz: float = 50.0
    odom_linear_scale: float = 1.02
    odom_angular_scale: float = 0.98
    odom_heading_walk_rad: float = 0.01
    update_min_d_m: float = 0.25
    update_min_a_rad: float = 0.2
    min_interval_s: float = 0.5

    def __post_init__(self) -> None:
        if not (self.odom_rate_hz > 0 and self.odom_linear_scale > 0):
            raise ConfigError("odom_rate_hz and odom_linear_scale must be positive")
        if not (self.update_min_d_m > 0 and self.update_min_a_rad > 0):
            raise ConfigError("update_min_d_m and update_min_a_rad must be positive")


@dataclass(frozen=True, slots=True)
class OdometrySample:
    """One odometry message: ``pose`` in ``odom`` and ``velocity`` in ``base_link``."""

    stamp_s: float
    pose: Pose2D
    velocity: VelocityCommand


class RealisticSensors:
    """Feed :meth:`record` after every simulation step; take the messages that are due with
    :meth:`odometry_until` and :meth:`amcl_after`. Times are simulation seconds."""

    def __init__(
        self,
        t0_s: float,
        true_pose: Pose2D,
        estimated_pose: Pose2D,
        config: RealisticSensorsConfig | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.config = config or RealisticSensorsConfig()
        self._rng = rng or np.random.default_rng(0)
        self._true = true_pose
        self._odom: list[StampedPose] = [StampedPose(t0_s, Pose2D())]
        self._estimates: list[StampedPose] = [StampedPose(t0_s, estimated_pose)]
        self._next_odom_s = t0_s
        self._last_amcl: StampedPose | None = None  # stamp and odometry pose of the last one

    def record(self, t_s: float, true_pose: Pose2D, estimated_pose: Pose2D) -> None:
        """The simulation stepped to ``t_s``; the robot is at ``true_pose`` now."""
        c = self.config
        delta = relative_pose(self._true, true_pose)
        self._true = true_pose
        dist = math.hypot(delta.x, delta.y)
        walk = c.odom_heading_walk_rad * math.sqrt(dist) * float(self._rng.standard_normal())
        odom_delta = Pose2D(
            delta.x * c.odom_linear_scale,
            delta.y * c.odom_linear_scale,
            wrap_angle(delta.yaw * c.odom_angular_scale + walk),
        )
        self._odom.append(StampedPose(t_s, self._odom[-1].pose.compose(odom_delta)))
        self._estimates.append(StampedPose(t_s, estimated_pose))
        del self._odom[:-_KEEP_STEPS], self._estimates[:-_KEEP_STEPS]

    def _at(self, samples: list[StampedPose], t_s: float) -> Pose2D:
        for b, a in itertools.pairwise(reversed(samples)):  # newest first
            if a.stamp_s <= t_s <= b.stamp_s:
                return interpolate_pose(a, b, t_s)
        return samples[-1].pose

    def odometry_until(self, t_s: float) -> list[OdometrySample]:
        """The odometry samples due up to ``t_s`` (and covered by the steps recorded)."""
        out: list[OdometrySample] = []
        period = 1.0 / self.config.odom_rate_hz
        while self._next_odom_s <= min(t_s, self._odom[-1].stamp_s) + 1e-9:
            t = self._next_odom_s
            pose = self._at(self._odom, t)
            before = self._at(self._odom, t - period)
            step = relative_pose(before, pose)
            velocity = VelocityCommand(step.x / period, step.yaw / period)
            out.append(OdometrySample(t, pose, velocity))
            self._next_odom_s = round(t + period, 9)
        return out

    def amcl_after(self, sample: OdometrySample) -> StampedPose | None:
        """AMCL's estimate at ``sample``'s stamp if AMCL publishes one then, else None."""
        c, last = self.config, self._last_amcl
        if last is not None:
            moved = relative_pose(last.pose, sample.pose)
            far = math.hypot(moved.x, moved.y) >= c.update_min_d_m
            turned = abs(moved.yaw) >= c.update_min_a_rad
            if not (far or turned) or sample.stamp_s - last.stamp_s < c.min_interval_s:
                return None
        self._last_amcl = StampedPose(sample.stamp_s, sample.pose)
        return StampedPose(sample.stamp_s, self._at(self._estimates, sample.stamp_s))
