"""The simulated drivers: odometry at 50 Hz with drift, AMCL only after motion, at most 2 Hz."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.ros.sim_sensors import (
    OdometrySample,
    RealisticSensors,
    RealisticSensorsConfig,
)
from virtual_borders.teaching.poses import PoseEstimator, StampedPose, relative_pose

pytestmark = pytest.mark.ros

STEP_S = 1 / 15


def _drive(
    v_mps: float, w_radps: float, duration_s: float
) -> tuple[list[OdometrySample], list[StampedPose | None], list[Pose2D]]:
    """A robot driving an arc from (1, 2, 0), its estimate the truth, the messages taken after
    every step as the sim node does: odometry samples, the AMCL estimate after each (or None)
    and the true pose per step."""
    pose = Pose2D(1.0, 2.0, 0.0)
    sensors = RealisticSensors(0.0, pose, pose, rng=np.random.default_rng(1))
    truth, samples, amcl = [pose], [], []
    for k in range(1, round(duration_s / STEP_S) + 1):
        pose = pose.compose(Pose2D(v_mps * STEP_S, 0.0, w_radps * STEP_S))
        sensors.record(k * STEP_S, pose, pose)
        truth.append(pose)
        for sample in sensors.odometry_until(k * STEP_S):
            samples.append(sample)
            amcl.append(sensors.amcl_after(sample))
    return samples, amcl, truth


def test_odometry_comes_at_50_hz_and_drifts_by_its_scale_error() -> None:
    samples, _, _ = _drive(0.3, 0.0, 3.0)
    assert len(samples) == 151
    assert np.allclose(np.diff([s.stamp_s for s in samples]), 0.02)
    last = samples[-1]
    assert last.pose.x == pytest.approx(0.9 * 1.02, abs=1e-4)  # 2 % too long (+ the walk)
    assert last.velocity.linear_mps == pytest.approx(0.3 * 1.02, abs=1e-6)


def test_amcl_publishes_after_0_25_m_and_at_most_twice_a_second() -> None:
    samples, amcl, _ = _drive(0.3, 0.0, 3.0)
    stamps = [s.stamp_s for s, a in zip(samples, amcl, strict=True) if a is not None]
    assert stamps[0] == 0.0  # the initial pose
    # 0.25 m of odometry at 0.306 m/s: 0.817 s, rounded up to the 0.02 s odometry grid
    assert np.allclose(np.diff(stamps), 0.82, atol=0.021)
    samples, amcl, _ = _drive(0.0, 1.0, 3.0)  # 0.2 rad takes 0.2 s: the 0.5 s limit decides
    spins = [s.stamp_s for s, a in zip(samples, amcl, strict=True) if a is not None]
    assert np.allclose(np.diff(spins), 0.5, atol=0.021)


def test_odometry_composed_with_amcl_follows_the_truth() -> None:
    """What the teach node computes from these messages: within the odometry error grown
    since the last AMCL update (2 % of <= 0.25 m, plus the heading walk)."""
    samples, amcl, truth = _drive(0.25, 0.3, 6.0)
    estimator = PoseEstimator()
    worst = 0.0
    for sample, estimate in zip(samples, amcl, strict=True):
        estimator.add_odometry(sample.stamp_s, sample.pose)
        if estimate is not None:
            assert estimator.add_map_pose(estimate.stamp_s, estimate.pose)
        k = round(sample.stamp_s / STEP_S)
        if abs(k * STEP_S - sample.stamp_s) < 1e-6:
            pose = estimator.pose_at(sample.stamp_s)
            assert pose is not None
            err = relative_pose(truth[k], pose)
            worst = max(worst, math.hypot(err.x, err.y))
    assert estimator.corrections >= 6
    assert worst < 0.02


def test_config_is_checked() -> None:
    with pytest.raises(ConfigError):
        RealisticSensorsConfig(odom_rate_hz=0.0)
    with pytest.raises(ConfigError):
        RealisticSensorsConfig(update_min_d_m=0.0)
