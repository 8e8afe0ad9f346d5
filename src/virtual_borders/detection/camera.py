"""The pinhole camera of the paper, ROS ``CameraInfo`` intrinsics and the camera's mounting.

Frames (REP 103): the camera's *optical* frame has z forward, x right, y down; the robot's
``base_link`` has x forward, y left, z up, on the floor under the robot's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import yaml

from virtual_borders.atomic import write_text_atomic
from virtual_borders.errors import CameraInfoError
from virtual_borders.frames import Pose2D

__all__ = [
    "DISTORTION_MODELS",
    "CameraInfo",
    "CameraMount",
    "camera_info_to_yaml",
    "kinect_camera_info",
    "load_camera_info",
    "save_camera_info",
    "undistort_points",
]

#: Distortion models :func:`undistort_points` removes, with their coefficient counts.
DISTORTION_MODELS: dict[str, tuple[int, ...]] = {
    "none": (0, 1, 2, 3, 4, 5, 8),
    "plumb_bob": (4, 5),
    "rational_polynomial": (8,),
}


@dataclass(frozen=True, eq=False)
class CameraInfo:
    """Intrinsics of a pinhole camera, as in ``sensor_msgs/CameraInfo``.

    Attributes:
        width, height: image size in pixels.
        K: 3x3 camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] in pixels.
        D: distortion coefficients of ``distortion_model`` (plumb_bob: k1, k2, t1, t2, k3).
        distortion_model: ``plumb_bob`` (the ROS default) or ``none``.
        frame_id: the optical frame's name.
    """

    width: int
    height: int
    K: npt.NDArray[np.float64]
    D: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    distortion_model: str = "plumb_bob"
    frame_id: str = "camera_color_optical_frame"

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise CameraInfoError(f"K must be a finite 3x3 matrix, got shape {K.shape}")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise CameraInfoError("K must have positive focal lengths fx, fy")
        if self.width <= 0 or self.height <= 0:
            raise CameraInfoError(f"image size must be positive, got {self.width}x{self.height}")
        if not all(math.isfinite(d) for d in self.D):
            raise CameraInfoError("D must hold finite numbers")
        K.flags.writeable = False
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", tuple(float(d) for d in self.D))

    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])

    @property
    def has_distortion(self) -> bool:
        return self.distortion_model != "none" and any(d != 0.0 for d in self.D)

    def project(self, points_optical: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Ideal pinhole projection (no distortion) of (N, 3) optical-frame metres to (N, 2)
        pixel coordinates (u, v); points with z <= 0 give NaN."""
        pts = np.asarray(points_optical, dtype=np.float64).reshape(-1, 3)
        z = pts[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(z > 0, self.fx * pts[:, 0] / z + self.cx, np.nan)
            v = np.where(z > 0, self.fy * pts[:, 1] / z + self.cy, np.nan)
        return np.stack([u, v], axis=1)

    def back_project(self, u: float, v: float, z_m: float) -> npt.NDArray[np.float64]:
        """The paper's pinhole inverse, L = ((u-cx)/fx Z, (v-cy)/fy Z, Z), optical frame."""
        return np.array(
            [(u - self.cx) / self.fx * z_m, (v - self.cy) / self.fy * z_m, z_m], dtype=np.float64
        )


def kinect_camera_info(width: int = 640, height: int = 480) -> CameraInfo:
    """Kinect-like colour intrinsics (fx = fy = 525 px at 640 x 480), no distortion."""
    scale = width / 640.0
    f = 525.0 * scale
    K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
    return CameraInfo(width=width, height=height, K=K, D=(0.0,) * 5)


# Rotation taking optical-frame vectors (z fwd, x right, y down) to body-frame vectors
# (x fwd, y left, z up): x_b = z_o, y_b = -x_o, z_b = -y_o.
_OPTICAL_TO_BODY = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> npt.NDArray[np.float64]:
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    out: npt.NDArray[np.float64] = rz @ ry @ rx
    return out


@dataclass(frozen=True, eq=False)
class CameraMount:
    """Pose of the camera's body frame (x forward, y left, z up) in ``base_link``.

    ``pitch_rad`` > 0 tilts the camera down towards the floor (REP 103: positive pitch about
    y turns x towards -z). Metres and radians.
    """

    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.5
    roll_rad: float = 0.0
    pitch_rad: float = 0.6
    yaw_rad: float = 0.0
    _R: npt.NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        body = _rpy_matrix(self.roll_rad, self.pitch_rad, self.yaw_rad)
        R = body @ _OPTICAL_TO_BODY
        R.flags.writeable = False
        object.__setattr__(self, "_R", R)

    @property
    def rotation_optical_to_base(self) -> npt.NDArray[np.float64]:
        """3x3 rotation taking optical-frame vectors to ``base_link`` vectors."""
        return self._R

    @property
    def translation(self) -> npt.NDArray[np.float64]:
        """Optical centre in ``base_link`` (metres)."""
        return np.array([self.x_m, self.y_m, self.z_m])

    def optical_to_base(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(N, 3) optical-frame points to (N, 3) ``base_link`` points."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out: npt.NDArray[np.float64] = pts @ self._R.T + self.translation
        return out

    def base_to_optical(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(N, 3) ``base_link`` points to (N, 3) optical-frame points."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out: npt.NDArray[np.float64] = (pts - self.translation) @ self._R
        return out

    @staticmethod
    def base_to_map(points_base: npt.ArrayLike, robot_pose: Pose2D) -> npt.NDArray[np.float64]:
        """(N, 3) ``base_link`` points to (N, 3) ``map`` points, given the robot's planar pose."""
        pts = np.asarray(points_base, dtype=np.float64).reshape(-1, 3)
        xy = robot_pose.transform_points(pts[:, :2])
        return np.column_stack([xy, pts[:, 2]])


# -- ROS CameraInfo YAML (camera_calibration_parsers) and undistortion ------------------------
def undistort_points(info: CameraInfo, uv: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """(N, 2) raw pixel coordinates to the (N, 2) pixels an ideal pinhole camera with the same
    K would see (distortion removed; ``plumb_bob`` / ``rational_polynomial``, as OpenCV)."""
    pts = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    if not info.has_distortion or len(pts) == 0:
        return pts.copy()
    if info.distortion_model not in DISTORTION_MODELS:
        raise CameraInfoError(f"cannot undistort the {info.distortion_model!r} model")
    dist = np.asarray(info.D, dtype=np.float64)
    out = cv2.undistortPoints(pts.reshape(-1, 1, 2), info.K, dist, P=info.K)
    result: npt.NDArray[np.float64] = np.asarray(out, dtype=np.float64).reshape(-1, 2)
    return result


def load_camera_info(path: Path | str) -> CameraInfo:
    """Read a ROS ``camera_calibration_parsers`` YAML file (``image_width``, ``image_height``,
    ``camera_matrix``, ``distortion_model``, ``distortion_coefficients``).

    A missing distortion block means no distortion; ``camera_name``, ``rectification_matrix``
    and ``projection_matrix`` are not used. Any problem raises :class:`CameraInfoError` naming
    the file.
    """
    file = Path(path)
    try:
        data = yaml.safe_load(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CameraInfoError(f"{file}: cannot read: {exc.strerror or exc}") from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise CameraInfoError(f"{file}: not a YAML file: {exc}") from None
    try:
        return camera_info_from_dict(data)
    except CameraInfoError as exc:
        raise CameraInfoError(f"{file}: {exc}") from None


def camera_info_from_dict(data: object) -> CameraInfo:
    """A :class:`CameraInfo` from the parsed YAML mapping of :func:`load_camera_info`."""
    if not isinstance(data, dict):
        raise CameraInfoError("expected a mapping with image_width, image_height, camera_matrix")
    width = _int_field(data, "image_width")
    height = _int_field(data, "image_height")
    K = _matrix_field(data, "camera_matrix", 3, 3)
    model = str(data.get("distortion_model", "plumb_bob") or "plumb_bob")
    D: tuple[float, ...] = (0.0,) * 5
    if data.get("distortion_coefficients") is not None:
        D = tuple(_matrix_field(data, "distortion_coefficients", 1, None).ravel())
    if model not in DISTORTION_MODELS:
        known = ", ".join(sorted(DISTORTION_MODELS))
        raise CameraInfoError(f"unsupported distortion_model {model!r} (supported: {known})")
    if len(D) not in DISTORTION_MODELS[model]:
        raise CameraInfoError(
            f"{model} needs {DISTORTION_MODELS[model]} coefficients, got {len(D)}"
        )
    if K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
        raise CameraInfoError("camera_matrix's last row must be [0, 0, 1]")
    return CameraInfo(width=width, height=height, K=K, D=D, distortion_model=model)


def _int_field(data: dict[object, object], key: str) -> int:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise CameraInfoError(f"{key} must be a positive integer, got {value!r}")
    return value


def _matrix_field(
    data: dict[object, object], key: str, rows: int, cols: int | None
) -> npt.NDArray[np.float64]:
    block = data.get(key)
    if not isinstance(block, dict) or "data" not in block:
        raise CameraInfoError(f"{key} must be a mapping with rows, cols and data")
    try:
        values = np.asarray(block["data"], dtype=np.float64).ravel()
        n_rows = int(block.get("rows", rows))
        n_cols = int(block.get("cols", len(values) if cols is None else cols))
    except (TypeError, ValueError):
        raise CameraInfoError(f"{key}: data must be a list of numbers") from None
    if n_rows != rows or (cols is not None and n_cols != cols) or values.size != n_rows * n_cols:
        raise CameraInfoError(f"{key} must be {rows}x{cols or 'N'} with rows*cols numbers")
    if not np.all(np.isfinite(values)):
        raise CameraInfoError(f"{key} must hold finite numbers")
    return values.reshape(n_rows, n_cols)


def camera_info_to_yaml(info: CameraInfo, camera_name: str = "camera") -> str:
    """The ``camera_calibration_parsers`` YAML text of ``info`` (P = [K | 0], R = I)."""
    P = np.hstack([info.K, np.zeros((3, 1))])

    def block(rows: int, cols: int, values: npt.ArrayLike) -> dict[str, object]:
        flat = [float(x) for x in np.asarray(values, dtype=np.float64).ravel()]
        return {"rows": rows, "cols": cols, "data": flat}

    data = {
        "image_width": info.width,
        "image_height": info.height,
        "camera_name": camera_name,
        "camera_matrix": block(3, 3, info.K),
        "distortion_model": info.distortion_model,
        "distortion_coefficients": block(1, len(info.D), info.D),
        "rectification_matrix": block(3, 3, np.eye(3)),
        "projection_matrix": block(3, 4, P),
    }
    return yaml.safe_dump(data, sort_keys=False)


def save_camera_info(info: CameraInfo, path: Path | str, camera_name: str = "camera") -> None:
    """Write ``info`` as a ROS CameraInfo YAML file, atomically."""
    write_text_atomic(path, camera_info_to_yaml(info, camera_name))
