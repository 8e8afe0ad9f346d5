"""Odometry buffering, interpolation and the AMCL map correction, with known answers."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.teaching.poses import (
    PoseBuffer,
    PoseEstimator,
    PoseEstimatorConfig,
    PoseSource,
    StampedPose,
    StampProblem,
    interpolate_pose,
    relative_pose,
    stamp_age_s,
    stamp_problem,
)

TOL = 1e-9


def _close(a: Pose2D | None, b: Pose2D, tol: float = TOL) -> bool:
    assert a is not None
    dyaw = (a.yaw - b.yaw + math.pi) % (2 * math.pi) - math.pi
    return abs(a.x - b.x) < tol and abs(a.y - b.y) < tol and abs(dyaw) < tol


def test_compose_as_tf_does() -> None:
    # map -> odom: 1 m along x, turned 90 deg; odom -> base: 2 m along odom's x.
    map_odom = Pose2D(1.0, 0.0, math.pi / 2)
    odom_base = Pose2D(2.0, 0.0, 0.0)
    assert _close(map_odom.compose(odom_base), Pose2D(1.0, 2.0, math.pi / 2))
    assert _close(relative_pose(map_odom, Pose2D(1.0, 2.0, math.pi / 2)), odom_base)


def test_interpolation_halfway_and_across_pi() -> None:
    a = StampedPose(10.0, Pose2D(0.0, 0.0, 3.0))
    b = StampedPose(11.0, Pose2D(1.0, 2.0, -3.0))  # 0.283 rad further, across +pi
    mid = interpolate_pose(a, b, 10.5)
    assert _close(mid, Pose2D(0.5, 1.0, 3.0 + (2 * math.pi - 6.0) / 2))
    assert _close(interpolate_pose(a, b, 10.0), a.pose)
    assert _close(interpolate_pose(a, b, 11.0), b.pose)


def test_buffer_interpolates_holds_and_refuses() -> None:
    buf = PoseBuffer(PoseEstimatorConfig(buffer_s=1.0, max_hold_s=0.1))
    for i in range(6):  # 50 Hz, 0.01 m per sample along x
        assert buf.add(100.0 + 0.02 * i, Pose2D(0.01 * i, 0.0, 0.0))
    assert not buf.add(100.05, Pose2D())  # older than the newest: ignored
    assert not buf.add(math.nan, Pose2D())
    assert _close(buf.at(100.03), Pose2D(0.015, 0.0, 0.0))
    assert _close(buf.at(100.15), Pose2D(0.05, 0.0, 0.0))  # held: 0.05 s after the newest
    assert buf.at(100.25) is None  # 0.15 s after the newest
    assert buf.at(99.9) is None  # before the oldest
    buf.add(102.0, Pose2D(1.0, 0.0, 0.0))  # the buffer keeps 1 s
    assert len(buf) == 1


def test_map_correction_is_applied_to_later_odometry() -> None:
    est = PoseEstimator()
    assert est.pose_at(0.0) is None
    for i in range(11):  # odometry: 0.1 m/s along odom x, 10 Hz
        est.add_odometry(0.1 * i, Pose2D(0.01 * i, 0.0, 0.0))
    assert est.pose_at(0.5) is None  # no map pose yet
    # AMCL at t=0.5 says the robot is at (2, 1) facing +y: odom said (0.005... ) -> (0.05, 0)
    assert est.add_map_pose(0.5, Pose2D(2.0, 1.0, math.pi / 2))
    assert est.corrections == 1
    # at t=1.0 odometry moved 0.05 m further along its x, i.e. along map +y
    assert _close(est.pose_at(1.0), Pose2D(2.0, 1.05, math.pi / 2))
    assert est.correction is not None
    assert _close(est.correction.compose(Pose2D(0.05, 0.0, 0.0)), Pose2D(2.0, 1.0, math.pi / 2))


def test_a_jump_of_the_correction_moves_every_later_pose() -> None:
    est = PoseEstimator()
    for i in range(21):
        est.add_odometry(0.1 * i, Pose2D(0.1 * i, 0.0, 0.0))
    est.add_map_pose(0.0, Pose2D(0.0, 0.0, 0.0))
    assert _close(est.pose_at(1.5), Pose2D(1.5, 0.0, 0.0))
    # AMCL at t=1.0: odometry drifted, the robot is really 0.2 m further and 0.1 rad turned
    assert est.add_map_pose(1.0, Pose2D(1.2, 0.0, 0.1))
    expected = Pose2D(1.2 + 0.5 * math.cos(0.1), 0.5 * math.sin(0.1), 0.1)
    assert _close(est.pose_at(1.5), expected)
    assert not est.add_map_pose(0.5, Pose2D(9.0, 9.0, 0.0))  # older than the correction
    assert est.corrections == 2


def test_a_map_pose_before_its_odometry_waits_for_it() -> None:
    """AMCL's pose and the odometry of its stamp come on two topics in any order."""
    est = PoseEstimator()
    est.add_odometry(0.0, Pose2D(0.0, 0.0, 0.0))
    assert est.add_map_pose(0.1, Pose2D(5.0, 5.0, 0.0))  # odometry only reaches 0.0
    assert est.corrections == 0
    assert est.pose_at(0.0) is None
    est.add_odometry(0.2, Pose2D(0.2, 0.0, 0.0))  # now 0.1 is covered: odom (0.1, 0)
    assert est.corrections == 1
    assert _close(est.pose_at(0.2), Pose2D(5.1, 5.0, 0.0))
    est2 = PoseEstimator(config=PoseEstimatorConfig(buffer_s=1.0))
    est2.add_odometry(5.0, Pose2D())
    assert not est2.add_map_pose(1.0, Pose2D())  # older than the buffer


def test_pose_topic_needs_no_correction() -> None:
    est = PoseEstimator(PoseSource.POSE)
    est.add_odometry(1.0, Pose2D(1.0, 2.0, 0.5))
    assert not est.add_map_pose(1.0, Pose2D())
    assert _close(est.pose_at(1.05), Pose2D(1.0, 2.0, 0.5))
    assert est.newest_stamp_s == 1.0


def test_stamps_stale_and_from_the_future() -> None:
    cfg = PoseEstimatorConfig(max_age_s=0.3, clock_tolerance_s=0.05)
    assert stamp_age_s(10.0, 9.8, 0.05) == pytest.approx(0.2)
    assert stamp_age_s(10.0, 10.04, 0.05) == 0.0
    assert stamp_age_s(10.0, 10.06, 0.05) is None
    assert stamp_problem(10.0, 9.8, cfg) is None
    assert stamp_problem(10.0, 9.69, cfg) is StampProblem.STALE
    assert stamp_problem(10.0, 10.2, cfg) is StampProblem.FUTURE


def test_config_is_checked() -> None:
    with pytest.raises(ConfigError):
        PoseEstimatorConfig(max_age_s=0.0)
    with pytest.raises(ConfigError):
        PoseEstimatorConfig(clock_tolerance_s=-1.0)


finite = st.floats(-50, 50, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


poses = st.builds(Pose2D, finite, finite, angle)


@given(poses, poses)
def test_correction_reproduces_the_map_pose(map_pose: Pose2D, odom_pose: Pose2D) -> None:
    est = PoseEstimator()
    est.add_odometry(0.0, odom_pose)
    assert est.add_map_pose(0.0, map_pose)
    assert _close(est.pose_at(0.0), map_pose, 1e-6)
