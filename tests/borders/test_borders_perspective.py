"""Floor borders projected into the camera: the pinhole model's pixels, clipping behind it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from virtual_borders.borders.perspective import (
    map_to_optical,
    project_floor_line,
    project_floor_ring,
)
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.errors import BorderError
from virtual_borders.frames import Pose2D

INFO = kinect_camera_info()
HEIGHT_M = 0.5
PITCH_RAD = 0.6
MOUNT = CameraMount(z_m=HEIGHT_M, pitch_rad=PITCH_RAD)
#: The robot at (1, 2) m facing +y (yaw 90 degrees).
POSE = Pose2D(1.0, 2.0, math.pi / 2)


def _pinhole(forward_m: float, left_m: float) -> tuple[float, float]:
    """The pixel of the floor point (forward, left) of base_link, derived by hand: the camera
    at height h pitched down by t has optical z = X cos t + h sin t, x = -Y,
    y = h cos t - X sin t."""
    c, s = math.cos(PITCH_RAD), math.sin(PITCH_RAD)
    z = forward_m * c + HEIGHT_M * s
    x = -left_m
    y = HEIGHT_M * c - forward_m * s
    return INFO.fx * x / z + INFO.cx, INFO.fy * y / z + INFO.cy


def _to_map(forward_m: float, left_m: float) -> list[float]:
    # facing +y: forward is +y in map, left is -x
    return [POSE.x - left_m, POSE.y + forward_m]


def test_the_floor_point_on_the_optical_axis_projects_to_the_principal_point() -> None:
    ahead = HEIGHT_M / math.tan(PITCH_RAD)
    ((line),) = project_floor_line(
        np.array([_to_map(ahead, 0.0), _to_map(ahead + 1.0, 0.0)]), POSE, MOUNT, INFO
    )
    assert line[0] == pytest.approx([INFO.cx, INFO.cy], abs=1e-9)
    # a point farther ahead is higher in the image (smaller v), on the same column
    assert line[1][0] == pytest.approx(INFO.cx, abs=1e-9)
    assert line[1][1] < INFO.cy


@settings(max_examples=60, deadline=None)
@given(st.floats(0.5, 6.0), st.floats(-2.0, 2.0))
def test_floor_points_project_where_the_pinhole_model_says(forward: float, left: float) -> None:
    ((line),) = project_floor_line(
        np.array([_to_map(forward, left), _to_map(forward + 0.1, left)]), POSE, MOUNT, INFO
    )
    assert tuple(line[0]) == pytest.approx(_pinhole(forward, left), abs=1e-6)


def test_a_line_from_behind_the_camera_is_cut_at_the_near_plane() -> None:
    points = np.array([_to_map(-2.0, 0.3), _to_map(3.0, 0.3)])
    ((line),) = project_floor_line(points, POSE, MOUNT, INFO, near_m=0.1)
    assert len(line) == 2
    cut = map_to_optical(np.array([_to_map(-2.0, 0.3)]), POSE, MOUNT)[0]
    far = map_to_optical(np.array([_to_map(3.0, 0.3)]), POSE, MOUNT)[0]
    t = (0.1 - cut[2]) / (far[2] - cut[2])
    expected = INFO.project((cut + t * (far - cut))[None, :])[0]
    assert tuple(line[0]) == pytest.approx(tuple(expected))
    assert tuple(line[1]) == pytest.approx(_pinhole(3.0, 0.3))


def test_a_line_wholly_behind_gives_nothing_and_a_ring_behind_is_empty() -> None:
    behind = np.array([_to_map(-1.0, 0.0), _to_map(-3.0, 1.0), _to_map(-2.0, -1.0)])
    assert project_floor_line(behind, POSE, MOUNT, INFO) == []
    assert project_floor_ring(behind, POSE, MOUNT, INFO).shape == (0, 2)


def test_a_ring_in_front_keeps_its_corners_and_one_across_the_plane_is_clipped() -> None:
    square = [_to_map(f, s) for f, s in [(1, -0.5), (2, -0.5), (2, 0.5), (1, 0.5), (1, -0.5)]]
    ring = project_floor_ring(np.array(square), POSE, MOUNT, INFO)
    assert ring.shape == (4, 2)
    assert tuple(ring[1]) == pytest.approx(_pinhole(2.0, -0.5))
    across = [_to_map(f, s) for f, s in [(-1, -0.5), (2, -0.5), (2, 0.5), (-1, 0.5)]]
    clipped = project_floor_ring(np.array(across), POSE, MOUNT, INFO, near_m=0.2)
    assert clipped.shape == (4, 2)
    depths = map_to_optical(np.array(across), POSE, MOUNT)[:, 2]
    assert depths.min() < 0.2  # the ring did cross the plane
    assert np.all(np.isfinite(clipped))


def test_bad_shapes_are_refused() -> None:
    with pytest.raises(BorderError, match="shape"):
        map_to_optical(np.zeros((3, 4)), POSE, MOUNT)
