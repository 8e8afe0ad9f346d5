"""ArUco markers: the paper's baseline device (Sprute et al. 2017), detection and floor point.

A marker card carries one ArUco marker of a standard dictionary (DICT_4X4_50 by default).
:class:`MarkerDetector` finds the markers in a BGR frame with OpenCV's
``cv2.aruco.ArucoDetector`` and estimates each one's pose from its four corners with
``cv2.solvePnP`` (``SOLVEPNP_IPPE_SQUARE``, the camera's intrinsics and the marker's side
length). :func:`marker_floor_point` drops the marker's centre vertically onto the floor
(``base_link`` z = 0): the point under the card is what the robot follows.

Frames as in :mod:`virtual_borders.detection.camera`: the pose is in the camera's optical
frame (z forward, x right, y down); the marker's own frame has its origin at the marker's
centre, x right, y up and z out of the printed face (OpenCV's IPPE_SQUARE convention).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D

__all__ = [
    "MarkerConfig",
    "MarkerDetection",
    "MarkerDetector",
    "MarkerDictionary",
    "MarkerLocation",
    "MarkerRole",
    "marker_floor_point",
    "marker_image",
    "marker_object_points",
]


class MarkerDictionary(enum.Enum):
    """The ArUco dictionaries a card may use (OpenCV's predefined ones)."""

    DICT_4X4_50 = "DICT_4X4_50"
    DICT_5X5_50 = "DICT_5X5_50"
    DICT_6X6_50 = "DICT_6X6_50"

    @property
    def opencv_id(self) -> int:
        ids = {
            MarkerDictionary.DICT_4X4_50: cv2.aruco.DICT_4X4_50,
            MarkerDictionary.DICT_5X5_50: cv2.aruco.DICT_5X5_50,
            MarkerDictionary.DICT_6X6_50: cv2.aruco.DICT_6X6_50,
        }
        return int(ids[self])

    @property
    def size(self) -> int:
        """How many marker ids the dictionary has."""
        return 50


class MarkerRole(enum.Enum):
    """What a marker id means to the robot."""

    FOLLOW = "follow"
    NEXT = "next"
    PREVIOUS = "previous"


@dataclass(frozen=True, slots=True)
class MarkerConfig:
    """The marker cards and how they are detected.

    Attributes:
        dictionary: the ArUco dictionary the cards are printed from.
        follow_id, next_id, previous_id: the marker id of each card (all different).
        side_m: the printed marker's side, black border included (m).
        max_range_m: markers farther from the camera than this are ignored (m).
        max_height_m: markers higher above the floor than this are ignored (m); a card
            lying on the floor or held low is fine, one across the room on a shelf is not.
        max_reprojection_px: poses whose corners reproject worse than this are refused (px).
    """

    dictionary: MarkerDictionary = MarkerDictionary.DICT_4X4_50
    follow_id: int = 0
    next_id: int = 1
    previous_id: int = 2
    side_m: float = 0.15
    max_range_m: float = 5.0
    max_height_m: float = 1.5
    max_reprojection_px: float = 3.0

    def __post_init__(self) -> None:
        ids = (self.follow_id, self.next_id, self.previous_id)
        if len(set(ids)) != 3:
            raise ConfigError(f"follow_id, next_id and previous_id must differ, got {ids}")
        if not all(0 <= i < self.dictionary.size for i in ids):
            raise ConfigError(f"marker ids must lie in 0..{self.dictionary.size - 1}, got {ids}")
        if not self.side_m > 0:
            raise ConfigError(f"side_m must be positive, got {self.side_m}")
        if not self.max_range_m > 0 or not self.max_reprojection_px > 0:
            raise ConfigError("max_range_m and max_reprojection_px must be positive")

    def role(self, marker_id: int) -> MarkerRole | None:
        """The role of ``marker_id``, None for a marker that is not one of the cards."""
        return {
            self.follow_id: MarkerRole.FOLLOW,
            self.next_id: MarkerRole.NEXT,
            self.previous_id: MarkerRole.PREVIOUS,
        }.get(marker_id)

    def marker_id(self, role: MarkerRole) -> int:
        if role is MarkerRole.FOLLOW:
            return self.follow_id
        return self.next_id if role is MarkerRole.NEXT else self.previous_id


@dataclass(frozen=True, eq=False)
class MarkerDetection:
    """One marker seen: id, corners (4, 2) pixels (OpenCV order: top-left, top-right,
    bottom-right, bottom-left), rotation ``rvec`` and centre ``tvec`` in the optical frame
    (metres), and the RMS corner reprojection error (px)."""

    marker_id: int
    corners: npt.NDArray[np.float64]
    rvec: npt.NDArray[np.float64]
    tvec: npt.NDArray[np.float64]
    reprojection_px: float

    @property
    def centre_px(self) -> tuple[float, float]:
        u, v = self.corners.mean(axis=0)
        return float(u), float(v)

    @property
    def normal_optical(self) -> npt.NDArray[np.float64]:
        """The printed face's outward normal in the optical frame (unit vector)."""
        R, _ = cv2.Rodrigues(self.rvec)
        out: npt.NDArray[np.float64] = np.asarray(R, dtype=np.float64)[:, 2]
        return out


@dataclass(frozen=True, slots=True)
class MarkerLocation:
    """The point on the floor under a marker's centre (``base`` and ``map`` metres, z = 0)
    and the centre's height above the floor (m)."""

    base: tuple[float, float, float]
    map: tuple[float, float, float]
    height_m: float


def marker_object_points(side_m: float) -> npt.NDArray[np.float64]:
    """The four corners in the marker's frame, in the order IPPE_SQUARE needs (metres)."""
    h = side_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]], dtype=np.float64)


def marker_image(
    marker_id: int,
    side_px: int,
    dictionary: MarkerDictionary = MarkerDictionary.DICT_4X4_50,
) -> npt.NDArray[np.uint8]:
    """The printed marker, ``side_px`` square, uint8 grey (0 black, 255 white)."""
    d = cv2.aruco.getPredefinedDictionary(dictionary.opencv_id)
    out: npt.NDArray[np.uint8] = np.asarray(
        cv2.aruco.generateImageMarker(d, marker_id, side_px), dtype=np.uint8
    )
    return out


class MarkerDetector:
    """Finds the configured marker cards in BGR frames and estimates their poses."""

    def __init__(self, config: MarkerConfig | None = None) -> None:
        self.config = config or MarkerConfig()
        dictionary = cv2.aruco.getPredefinedDictionary(self.config.dictionary.opencv_id)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detector = cv2.aruco.ArucoDetector(dictionary, params)
        self._object = marker_object_points(self.config.side_m)

    def detect(self, bgr: npt.NDArray[np.uint8], info: CameraInfo) -> list[MarkerDetection]:
        """The cards (ids of :class:`MarkerConfig`) in ``bgr`` with plausible poses,
        nearest first. Other ids and poses beyond ``max_range_m`` are left out."""
        grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY) if bgr.ndim == 3 else bgr
        corners, ids, _ = self._detector.detectMarkers(grey)
        if ids is None:
            return []
        found: list[MarkerDetection] = []
        for quad, marker_id in zip(corners, ids.ravel(), strict=True):
            if self.config.role(int(marker_id)) is None:
                continue
            detection = self._pose(int(marker_id), np.asarray(quad, np.float64).reshape(4, 2), info)
            if detection is not None:
                found.append(detection)
        found.sort(key=lambda d: float(np.linalg.norm(d.tvec)))
        return found

    def _pose(
        self, marker_id: int, corners: npt.NDArray[np.float64], info: CameraInfo
    ) -> MarkerDetection | None:
        dist = np.asarray(info.D, dtype=np.float64) if info.has_distortion else None
        solution = _solve_square(self._object, corners, info, dist)
        if solution is None:
            return None
        rvec, tvec, error = solution
        if tvec[2] <= 0 or float(np.linalg.norm(tvec)) > self.config.max_range_m:
            return None
        if error > self.config.max_reprojection_px:
            return None
        return MarkerDetection(marker_id, corners, rvec, tvec, error)


def _solve_square(
    obj: npt.NDArray[np.float64],
    corners: npt.NDArray[np.float64],
    info: CameraInfo,
    dist: npt.NDArray[np.float64] | None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float] | None:
    """The best of IPPE's two planar poses (rvec, tvec, RMS reprojection px), or None.

    ``SOLVEPNP_IPPE_SQUARE`` returns NaN for an exactly mirror-symmetric quadrilateral (a
    card straight ahead, upright or leaning back: OpenCV 5.1); the general planar
    ``SOLVEPNP_IPPE`` solves the same problem then, and where it fails too, the iterative
    (Levenberg-Marquardt) solver does."""
    for flag in (cv2.SOLVEPNP_IPPE_SQUARE, cv2.SOLVEPNP_IPPE, cv2.SOLVEPNP_ITERATIVE):
        n, rvecs, tvecs, errors = cv2.solvePnPGeneric(obj, corners, info.K, dist, flags=flag)
        best: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float] | None = None
        for i in range(int(n)):
            r = np.asarray(rvecs[i], dtype=np.float64).ravel()
            t = np.asarray(tvecs[i], dtype=np.float64).ravel()
            e = float(np.asarray(errors).ravel()[i])
            finite = np.all(np.isfinite(r)) and np.all(np.isfinite(t)) and math.isfinite(e)
            if finite and (best is None or e < best[2]):
                best = (r, t, e)
        if best is not None:
            return best
    return None


def marker_floor_point(
    detection: MarkerDetection,
    mount: CameraMount,
    pose: Pose2D,
    max_height_m: float = float("inf"),
) -> MarkerLocation | None:
    """The floor point under ``detection``'s centre, or None when the centre is more than
    ``max_height_m`` above (or more than 0.2 m below) the floor plane or the pose is lost."""
    centre = mount.optical_to_base(detection.tvec)[0]
    height = float(centre[2])
    if not -0.2 <= height <= max_height_m or not pose.is_finite():
        return None
    base = np.array([[centre[0], centre[1], 0.0]])
    world = CameraMount.base_to_map(base, pose)[0]
    return MarkerLocation(
        (float(base[0, 0]), float(base[0, 1]), 0.0),
        (float(world[0]), float(world[1]), 0.0),
        height,
    )
