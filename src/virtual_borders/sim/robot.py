"""A differential-drive (unicycle) robot with limits, a round footprint and a noisy pose estimate.

Velocity commands are clamped to the speed limits and approached at no more than the
acceleration limits; each step integrates the unicycle exactly along an arc, in sub-steps of
at most half a cell, and stops at the last sub-step whose footprint (a disc of ``radius_m``)
keeps clear of every obstacle cell (``collided`` is then True and the speeds drop to zero).
Turning on the spot is always allowed (the footprint is round).

The pose estimate is the true pose plus a slowly varying localisation error (an
Ornstein-Uhlenbeck process per axis with stationary std ``drift_std_m`` / ``drift_std_rad``
and correlation time ``drift_time_s``: bounded, as with AMCL on a known map) plus white
jitter (``noise_std_m`` / ``noise_std_rad``) on every estimate. The error is in the map frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from virtual_borders.control.command import VelocityCommand
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.sim.world import World

__all__ = ["DiffDriveRobot", "RobotConfig"]


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """A small indoor robot (the paper's was a TurtleBot-like base).

    Attributes:
        radius_m: footprint radius.
        max_linear_mps, max_angular_radps: speed limits (forward and backward; CCW and CW).
        max_linear_accel_mps2, max_angular_accel_radps2: acceleration limits.
        noise_std_m, noise_std_rad: white jitter of each pose estimate.
        drift_std_m, drift_std_rad: stationary std of the slowly varying localisation error.
        drift_time_s: its correlation time.
    """

    radius_m: float = 0.18
    max_linear_mps: float = 0.4
    max_angular_radps: float = 1.5
    max_linear_accel_mps2: float = 0.8
    max_angular_accel_radps2: float = 3.0
    noise_std_m: float = 0.005
    noise_std_rad: float = 0.005
    drift_std_m: float = 0.02
    drift_std_rad: float = 0.01
    drift_time_s: float = 10.0

    def __post_init__(self) -> None:
        positive = (
            self.radius_m,
            self.max_linear_mps,
            self.max_angular_radps,
            self.max_linear_accel_mps2,
            self.max_angular_accel_radps2,
            self.drift_time_s,
        )
        noise = (self.noise_std_m, self.noise_std_rad, self.drift_std_m, self.drift_std_rad)
        if not all(math.isfinite(v) and v > 0 for v in positive):
            raise ConfigError("RobotConfig: radius, limits and drift_time_s must be > 0")
        if not all(math.isfinite(v) and v >= 0 for v in noise):
            raise ConfigError("RobotConfig: noise and drift std must be >= 0")

    @classmethod
    def perfect_localisation(cls, **overrides: float) -> RobotConfig:
        """The same robot whose estimate equals its true pose."""
        values = {"noise_std_m": 0.0, "noise_std_rad": 0.0, "drift_std_m": 0.0}
        values["drift_std_rad"] = 0.0
        values.update(overrides)
        return cls(**values)


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _approach(current: float, target: float, max_change: float) -> float:
    return current + _clamp(target - current, max_change)


def _arc(pose: Pose2D, v: float, w: float, dt: float) -> Pose2D:
    """Exact unicycle motion at constant (v, w) for dt seconds.

    The chord form (length v dt sinc(w dt / 2) along the mean heading yaw + w dt / 2) has no
    cancellation: the radius form r (sin(yaw1) - sin(yaw0)) loses digits when w is tiny.
    """
    half = 0.5 * w * dt
    chord = v * dt * (math.sin(half) / half if half != 0.0 else 1.0)
    heading = pose.yaw + half
    return Pose2D(
        pose.x + chord * math.cos(heading),
        pose.y + chord * math.sin(heading),
        wrap_angle(pose.yaw + w * dt),
    )


class DiffDriveRobot:
    """The simulated base: true pose, estimate, current speeds (see the module docstring).

    ``world`` may be None (no obstacles). ``rng`` draws the localisation error.
    """

    def __init__(
        self,
        start: Pose2D,
        world: World | None = None,
        config: RobotConfig | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.config = config or RobotConfig()
        self.world = world
        self.rng = rng or np.random.default_rng(0)
        self.true_pose = start
        self.linear_mps = 0.0
        self.angular_radps = 0.0
        self.collided = False
        c = self.config
        n = self.rng.standard_normal(3)
        self._drift = (
            c.drift_std_m * float(n[0]),
            c.drift_std_m * float(n[1]),
            c.drift_std_rad * float(n[2]),
        )
        self.estimated_pose = self._estimate()

    def clearance_m(self, pose: Pose2D | None = None) -> float:
        """Metres from the footprint's edge to the nearest obstacle (inf without a world)."""
        p = pose or self.true_pose
        if self.world is None:
            return math.inf
        return self.world.clearance_at(p.x, p.y) - self.config.radius_m

    # The localisation error in scalar arithmetic: per axis the float64 operations numpy's
    # element-wise ones made, in their order, from the same draws (the same bits, faster).
    def _estimate(self) -> Pose2D:
        c = self.config
        p = self.true_pose
        dx, dy, dyaw = self._drift
        if not (c.noise_std_m or c.noise_std_rad or dx or dy or dyaw):
            return p
        n = self.rng.standard_normal(3)
        ex = dx + c.noise_std_m * float(n[0])
        ey = dy + c.noise_std_m * float(n[1])
        eyaw = dyaw + c.noise_std_rad * float(n[2])
        return Pose2D(p.x + ex, p.y + ey, wrap_angle(p.yaw + eyaw))

    def _update_drift(self, dt_s: float) -> None:
        c = self.config
        decay = math.exp(-dt_s / c.drift_time_s)
        root = math.sqrt(1.0 - decay * decay)
        n = self.rng.standard_normal(3)
        dx, dy, dyaw = self._drift
        self._drift = (
            dx * decay + c.drift_std_m * root * float(n[0]),
            dy * decay + c.drift_std_m * root * float(n[1]),
            dyaw * decay + c.drift_std_rad * root * float(n[2]),
        )

    def step(self, cmd: VelocityCommand, dt_s: float) -> None:
        """Apply ``cmd`` for ``dt_s`` seconds (speeds limited, then integrated; see above)."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ConfigError(f"dt_s must be a positive number of seconds, got {dt_s}")
        c = self.config
        v_target = _clamp(cmd.linear_mps, c.max_linear_mps) if math.isfinite(cmd.linear_mps) else 0
        w_target = (
            _clamp(cmd.angular_radps, c.max_angular_radps)
            if math.isfinite(cmd.angular_radps)
            else 0.0
        )
        self.linear_mps = _approach(self.linear_mps, v_target, c.max_linear_accel_mps2 * dt_s)
        self.angular_radps = _approach(
            self.angular_radps, w_target, c.max_angular_accel_radps2 * dt_s
        )
        self._move(dt_s)
        self._update_drift(dt_s)
        self.estimated_pose = self._estimate()

    def _move(self, dt_s: float) -> None:
        cell = self.world.scenario.prior.resolution if self.world is not None else 0.05
        n = max(1, math.ceil(abs(self.linear_mps) * dt_s / (0.5 * cell)))
        sub = dt_s / n
        self.collided = False
        for k in range(n):
            nxt = _arc(self.true_pose, self.linear_mps, self.angular_radps, sub)
            ahead = self.clearance_m(nxt)  # free (>= 0), or farther from the obstacle:
            if ahead >= 0.0 or ahead > self.clearance_m():
                self.true_pose = nxt
                continue
            # Blocked: keep the rotation, lose the translation, stop.
            yaw = wrap_angle(self.true_pose.yaw + self.angular_radps * sub * (n - k))
            self.true_pose = Pose2D(self.true_pose.x, self.true_pose.y, yaw)
            self.linear_mps = 0.0
            self.collided = True
            break
