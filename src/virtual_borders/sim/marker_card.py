"""A marker card drawn into a rendered RGB-D frame (a post-render overlay).

The card is a white square of ``card_side_m`` with the ArUco marker of ``marker_side_m`` in
its middle. :func:`draw_card` projects the card's four corners with the camera model
(:class:`~virtual_borders.detection.camera.CameraMount` and ``CameraInfo``), warps the card's
image there with ``cv2.warpPerspective`` and writes the card plane's depth under it, so the
card hides the floor behind it in both images. A thumb over the card's lower edge (a
fraction of the card's height) is the partial occlusion; ``brightness`` scales the card.

:class:`CardPose` places the card: its centre in ``base_link`` metres and its face's normal.
:func:`card_facing_camera` builds the usual one (held at ``height_m`` above a floor point,
facing the camera, leaning back by ``tilt_rad``, turned in its plane by ``roll_rad``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.aruco import MarkerDictionary, marker_image
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.errors import ConfigError

__all__ = ["CardConfig", "CardPose", "card_corners", "card_facing_camera", "draw_card"]

_SKIN_BGR = (120, 150, 200)


@dataclass(frozen=True, slots=True)
class CardConfig:
    """The printed card.

    Attributes:
        marker_side_m: the marker's side, black border included (m); what the detector's
            ``MarkerConfig.side_m`` must say.
        card_side_m: the white card's side (m), at least the marker's.
        texture_px: the card image's side in pixels before warping.
        dictionary: the ArUco dictionary the marker comes from.
    """

    marker_side_m: float = 0.15
    card_side_m: float = 0.2
    texture_px: int = 240
    dictionary: MarkerDictionary = MarkerDictionary.DICT_4X4_50

    def __post_init__(self) -> None:
        if not 0 < self.marker_side_m <= self.card_side_m:
            raise ConfigError("need 0 < marker_side_m <= card_side_m")
        if self.texture_px < 24:
            raise ConfigError(f"texture_px must be at least 24, got {self.texture_px}")


@dataclass(frozen=True, slots=True)
class CardPose:
    """Where the card is: centre, face normal (towards the viewer) and the card's ``up``
    direction, all in ``base_link`` (metres; the two directions unit and orthogonal)."""

    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    up: tuple[float, float, float]


def card_facing_camera(
    floor_xy_base: tuple[float, float],
    height_m: float,
    mount: CameraMount,
    *,
    tilt_rad: float = 0.0,
    roll_rad: float = 0.0,
    yaw_rad: float = 0.0,
) -> CardPose:
    """A card held ``height_m`` above the floor point (``base_link`` metres), upright and
    facing the camera horizontally, then leant back by ``tilt_rad`` (its face turned up),
    turned away by ``yaw_rad`` about the vertical and by ``roll_rad`` in its own plane."""
    cx, cy = floor_xy_base
    heading = math.atan2(mount.y_m - cy, mount.x_m - cx) + yaw_rad
    horizontal = np.array([math.cos(heading), math.sin(heading), 0.0])
    normal = math.cos(tilt_rad) * horizontal + math.sin(tilt_rad) * np.array([0.0, 0.0, 1.0])
    up = -math.sin(tilt_rad) * horizontal + math.cos(tilt_rad) * np.array([0.0, 0.0, 1.0])
    right = np.cross(up, normal)
    up_rolled = math.cos(roll_rad) * up - math.sin(roll_rad) * right
    n, u = normal / np.linalg.norm(normal), up_rolled / np.linalg.norm(up_rolled)
    return CardPose((cx, cy, height_m), _tuple3(n), _tuple3(u))


def _tuple3(v: npt.NDArray[np.float64]) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def card_corners(pose: CardPose, side_m: float) -> npt.NDArray[np.float64]:
    """The (4, 3) ``base_link`` corners of a square of ``side_m`` centred on the card, in
    OpenCV's marker order: top-left, top-right, bottom-right, bottom-left (seen from the
    front)."""
    c, n, u = (np.asarray(v, dtype=np.float64) for v in (pose.centre, pose.normal, pose.up))
    r = np.cross(u, n)  # right, seen from the front
    h = side_m / 2.0
    return np.array([c - h * r + h * u, c + h * r + h * u, c + h * r - h * u, c - h * r - h * u])


def _card_texture(marker_id: int, config: CardConfig, occlusion: float) -> npt.NDArray[np.uint8]:
    n = config.texture_px
    marker_px = round(n * config.marker_side_m / config.card_side_m)
    card = np.full((n, n, 3), 245, dtype=np.uint8)
    m = marker_image(marker_id, marker_px, config.dictionary)
    o = (n - marker_px) // 2
    card[o : o + marker_px, o : o + marker_px] = m[:, :, None]
    if occlusion > 0:
        top = round(n * (1.0 - min(occlusion, 1.0)))
        card[top:, round(0.35 * n) : round(0.65 * n)] = _SKIN_BGR
    return card


def draw_card(
    bgr: npt.NDArray[np.uint8],
    depth: npt.NDArray[np.uint16],
    info: CameraInfo,
    mount: CameraMount,
    pose: CardPose,
    *,
    marker_id: int,
    config: CardConfig | None = None,
    occlusion: float = 0.0,
    brightness: float = 1.0,
) -> bool:
    """Draw the card into ``bgr`` and ``depth`` (uint16 mm) in place; False when it is not
    in front of the camera (nothing drawn). ``occlusion`` is the fraction of the card's
    height a thumb covers from the lower edge."""
    cfg = config or CardConfig()
    corners_opt = mount.base_to_optical(card_corners(pose, cfg.card_side_m))
    if np.any(corners_opt[:, 2] < 0.05):
        return False
    dst = info.project(corners_opt).astype(np.float32)
    h, w = bgr.shape[:2]
    x0, y0 = np.floor(dst.min(axis=0)).astype(int)
    x1, y1 = np.ceil(dst.max(axis=0)).astype(int) + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x0 >= x1 or y0 >= y1:
        return False
    n = cfg.texture_px
    src = np.array([[0, 0], [n - 1, 0], [n - 1, n - 1], [0, n - 1]], dtype=np.float32)
    H = cv2.getPerspectiveTransform(src, dst - np.array([x0, y0], dtype=np.float32))
    size = (x1 - x0, y1 - y0)
    texture = _card_texture(marker_id, cfg, occlusion)
    warped = cv2.warpPerspective(texture, H, size, flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(np.full((n, n), 255, np.uint8), H, size, flags=cv2.INTER_NEAREST)
    inside = mask > 0
    shaded = np.clip(warped.astype(np.float32) * brightness, 0, 255).astype(np.uint8)
    bgr[y0:y1, x0:x1][inside] = shaded[inside]
    depth[y0:y1, x0:x1][inside] = _plane_depth_mm(info, mount, pose, (x0, y0, x1, y1))[inside]
    return True


def _plane_depth_mm(
    info: CameraInfo, mount: CameraMount, pose: CardPose, box: tuple[int, int, int, int]
) -> npt.NDArray[np.uint16]:
    """Depth (optical z, mm) of the card's plane along each pixel's ray in ``box``."""
    x0, y0, x1, y1 = box
    u, v = np.meshgrid(np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64))
    rays = np.stack([(u - info.cx) / info.fx, (v - info.cy) / info.fy, np.ones_like(u)], -1)
    R = mount.rotation_optical_to_base
    n_opt = R.T @ np.asarray(pose.normal, dtype=np.float64)
    c_opt = mount.base_to_optical(pose.centre)[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        z = float(n_opt @ c_opt) / (rays @ n_opt)
    z_mm = np.where(np.isfinite(z) & (z > 0), np.round(z * 1000.0), 0.0)
    out: npt.NDArray[np.uint16] = np.clip(z_mm, 0, 65535).astype(np.uint16)
    return out
