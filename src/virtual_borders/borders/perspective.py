"""Borders seen through the robot's camera: floor shapes in the ``map`` frame to image pixels.

The web page's "through the robot's eyes" panel draws the borders into the latest camera frame,
the digital counterpart of the projector that Sprute et al. propose as future work. A border
lies on the floor (z = 0 in ``map``); a point goes ``map`` -> ``base_link`` (the robot's planar
pose) -> the camera's optical frame (:class:`CameraMount`) -> pixels with the ideal pinhole
model of :meth:`CameraInfo.project` (lens distortion is not added: the frames drawn into are
the camera's as published, and the error at the image border of a Kinect-like lens is a few
pixels).

Lines and rings are clipped at a near plane (``near_m`` in front of the optical centre, as a
renderer does) before projection, so a border running behind the camera is cut where it leaves
the view instead of wrapping around through infinity.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import BorderError
from virtual_borders.frames import Pose2D

__all__ = ["DEFAULT_NEAR_M", "map_to_optical", "project_floor_line", "project_floor_ring"]

FloatArray = npt.NDArray[np.float64]

#: Points closer than this in front of the camera (optical z, metres) are clipped away.
DEFAULT_NEAR_M = 0.05


def map_to_optical(points_map: npt.ArrayLike, pose: Pose2D, mount: CameraMount) -> FloatArray:
    """(N, 2) floor points or (N, 3) points in ``map`` metres to (N, 3) optical-frame metres,
    for a robot at ``pose`` (its ``base_link`` in ``map``) with its camera at ``mount``."""
    pts = np.asarray(points_map, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise BorderError(f"points must have shape (N, 2) or (N, 3), got {pts.shape}")
    z = pts[:, 2] if pts.shape[1] == 3 else np.zeros(len(pts))
    base_xy = pose.inverse_transform_points(pts[:, :2])
    return mount.base_to_optical(np.column_stack([base_xy, z]))


def _cut(a: FloatArray, b: FloatArray, near_m: float) -> FloatArray:
    """The point of segment a-b (optical frame) where z equals ``near_m``."""
    t = float((near_m - a[2]) / (b[2] - a[2]))
    out: FloatArray = a + t * (b - a)
    return out


def project_floor_line(
    points_map: npt.ArrayLike,
    pose: Pose2D,
    mount: CameraMount,
    info: CameraInfo,
    near_m: float = DEFAULT_NEAR_M,
) -> list[FloatArray]:
    """The pixel polylines ((M, 2) u, v each) of an open floor line ``points_map`` (N, 2).

    The line is clipped at ``near_m``: each run of it in front of the camera gives one
    polyline (none when all of it is behind). Pixels may lie outside the image; the drawing
    clips them.
    """
    optical = map_to_optical(points_map, pose, mount)
    runs: list[list[FloatArray]] = []
    current: list[FloatArray] = []
    for i, p in enumerate(optical):
        inside = p[2] >= near_m
        if i > 0:
            q = optical[i - 1]
            was_inside = q[2] >= near_m
            if inside != was_inside:
                current.append(_cut(q, p, near_m))
                if was_inside:
                    runs.append(current)
                    current = []
        if inside:
            current.append(p)
    if current:
        runs.append(current)
    return [info.project(np.array(run)) for run in runs if len(run) >= 2]


def project_floor_ring(
    ring_map: npt.ArrayLike,
    pose: Pose2D,
    mount: CameraMount,
    info: CameraInfo,
    near_m: float = DEFAULT_NEAR_M,
) -> FloatArray:
    """The pixel polygon (M, 2) of a closed floor ring ``ring_map`` (N, 2; the first point
    may be repeated at the end), clipped at ``near_m`` (Sutherland-Hodgman against one plane).
    Empty (0, 2) when the whole ring is behind the camera."""
    optical = map_to_optical(ring_map, pose, mount)
    if len(optical) > 1 and np.array_equal(optical[0], optical[-1]):
        optical = optical[:-1]
    out: list[FloatArray] = []
    count = len(optical)
    for i in range(count):
        p, q = optical[i], optical[(i + 1) % count]
        p_in, q_in = p[2] >= near_m, q[2] >= near_m
        if p_in:
            out.append(p)
        if p_in != q_in:
            out.append(_cut(p, q, near_m))
    if len(out) < 3:
        return np.empty((0, 2), dtype=np.float64)
    return info.project(np.array(out))
