"""The stages of the paper's pipeline, shared by the fast detector and the reference one.

1. colour mask: HSV hue in one of the configured ranges, saturation and V high enough, OR a
   saturated core pixel (V >= ``core_min_value``, saturation < ``core_max_saturation``, any
   hue: the white middle of a real spot and the pale ring between it and the coloured rim);
2. locally bright mask: V - mean of V over a ``local_window_px`` box > ``local_offset``;
3. their AND; 8-connected blobs; with ``red_excess_offset`` or ``grey_offset`` set, the
   blobs of a second mask too, the red path: pixels whose red excess R - max(G, B) exceeds
   its own box mean by more than ``red_excess_offset``, or whose grey level exceeds its box
   mean by more than ``grey_offset`` (a red spot that is not of the pointer's hue after JPEG
   or white balance, or not locally bright in V on a sun patch or a white floor);
4. blob filters: area, share of true colour pixels, circularity, V at the centre (the paper's V
   threshold), and with depth the metric diameter and (with a camera mount) the floor height;
5. the brightest survivor wins (ties: the larger blob, then the upper-left one).

Every stage works on any sub-image (a crop keeps its offset), so that the fast detector can run
them on small regions of interest and get exactly what the whole frame would give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.depth import pixel_to_optical, spot_depth_m

__all__ = [
    "Geometry",
    "HsvBox",
    "StageMasks",
    "box_mean",
    "colour_boxes",
    "colour_masks",
    "compute_stages",
    "core_box",
    "depth_filter",
    "evaluate_blob",
    "grey_level",
    "rank",
    "red_excess",
]

Mask = npt.NDArray[np.uint8]


@dataclass(frozen=True, eq=False)
class StageMasks:
    """Each stage's output over one (sub-)image; masks are 0 / 255 uint8."""

    value: Mask  # V channel
    contrast: Mask  # V - local mean, saturated at 0
    colour: Mask  # true colour pixels (hue, saturation, V)
    core: Mask  # saturated white pixels
    bright: Mask  # locally bright
    combined: Mask  # (colour | core) & bright
    red: Mask  # the red path's mask (all 0 without it)
    red_contrast: Mask  # its contrast: red excess or grey level - local mean (0 without it)


@dataclass(frozen=True, eq=False)
class Geometry:
    """What the metric stages need; any of it may be missing (the stage is then skipped)."""

    depth: npt.NDArray[np.generic[object]] | None = None
    camera_info: CameraInfo | None = None
    mount: CameraMount | None = None


def compute_stages(bgr: npt.NDArray[np.uint8], config: DetectorConfig) -> StageMasks:
    """Run the pixel stages on ``bgr`` (any size >= 1x1). The box mean mirrors at the edges of
    ``bgr`` (OpenCV BORDER_REFLECT_101)."""
    hsv = cast(Mask, cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV))
    colour, core = colour_masks(hsv, config)
    value = cv2.extractChannel(hsv, 2)
    win = config.local_window_px
    mean = cv2.blur(value, (win, win), borderType=cv2.BORDER_REFLECT_101)
    contrast = cv2.subtract(value, mean)
    _, bright = cv2.threshold(contrast, config.local_offset, 255, cv2.THRESH_BINARY)
    combined = cv2.bitwise_and(cv2.bitwise_or(colour, core), bright)
    red, red_contrast = _red_path(bgr, config)
    return StageMasks(
        cast(Mask, value),
        cast(Mask, contrast),
        colour,
        core,
        cast(Mask, bright),
        cast(Mask, combined),
        red,
        red_contrast,
    )


def _red_path(bgr: npt.NDArray[np.uint8], config: DetectorConfig) -> tuple[Mask, Mask]:
    """The red path's mask and its contrast: the red excess minus its box mean above
    ``red_excess_offset``, OR the grey level minus its box mean above ``grey_offset``; the
    contrast is the larger of the two (a test that is off contributes neither; all 0 when
    both are)."""
    mask = np.zeros(bgr.shape[:2], np.uint8)
    contrast = np.zeros(bgr.shape[:2], np.uint8)
    win = config.local_window_px
    for offset, channel in (
        (config.red_excess_offset, red_excess),
        (config.grey_offset, grey_level),
    ):
        if offset is None:
            continue
        level = channel(bgr)
        above = cast(Mask, cv2.subtract(level, box_mean(level, win)))
        _, passed = cv2.threshold(above, offset, 255, cv2.THRESH_BINARY)
        mask = cast(Mask, cv2.bitwise_or(mask, passed))
        contrast = cast(Mask, cv2.max(contrast, above))
    return mask, contrast


def red_excess(bgr: npt.NDArray[np.uint8]) -> Mask:
    """R - max(G, B) of each pixel, saturated at 0 (uint8): what a red laser adds and white
    light, a sun patch or a clipped core does not."""
    b, g, r = cv2.split(bgr)
    return cast(Mask, cv2.subtract(r, cv2.max(g, b)))


def grey_level(bgr: npt.NDArray[np.uint8]) -> Mask:
    """(B + G + R) // 3 of each pixel (uint8)."""
    b, g, r = (cast(Mask, c) for c in cv2.split(bgr))
    total = b.astype(np.uint16)
    total += g
    total += r
    grey: Mask = (total // np.uint16(3)).astype(np.uint8)
    return grey


def box_mean(channel: Mask, win: int) -> Mask:
    """The mean of ``channel`` over a ``win`` x ``win`` box (uint8; mirrored at the edges,
    OpenCV BORDER_REFLECT_101)."""
    return cast(Mask, cv2.blur(channel, (win, win), borderType=cv2.BORDER_REFLECT_101))


def colour_masks(hsv: Mask, config: DetectorConfig) -> tuple[Mask, Mask]:
    """The colour mask and the core mask (0 / 255) of an HSV image."""
    colour = np.zeros(hsv.shape[:2], dtype=np.uint8)
    for lower, upper in colour_boxes(config):
        colour |= cast(Mask, cv2.inRange(hsv, lower, upper))
    return colour, cast(Mask, cv2.inRange(hsv, *core_box(config)))


HsvBox = tuple[tuple[int, int, int], tuple[int, int, int]]


def colour_boxes(config: DetectorConfig) -> list[HsvBox]:
    """Inclusive (lower, upper) HSV boxes of the true colour pixels: each hue range with
    saturation >= ``min_saturation`` and V >= ``min_colour_value``; and, for clipped pixels
    (V >= ``core_min_value``), each range widened by ``clipped_hue_margin`` (clipping the
    pointer's channel pulls the recorded hue towards the floor's)."""
    boxes: list[HsvBox] = []
    m = config.clipped_hue_margin
    for low, high in config.hue_ranges:
        boxes.append(((low, config.min_saturation, config.min_colour_value), (high, 255, 255)))
        if m > 0:
            wide = (max(0, low - m), config.min_saturation, config.core_min_value)
            boxes.append((wide, (min(179, high + m), 255, 255)))
    return boxes


def core_box(config: DetectorConfig) -> HsvBox:
    """Inclusive HSV box of the saturated core pixels (any hue; empty when
    ``core_max_saturation`` is 0)."""
    return (0, 0, config.core_min_value), (179, config.core_max_saturation - 1, 255)


def _moment_axes(m: dict[str, float]) -> tuple[float, float]:
    """Eigenvalues (major, minor) of a blob's second central moments per pixel, px^2, with the
    1/12 px^2 of each pixel's own extent (a single pixel is a 1 x 1 square, not a point)."""
    area = m["m00"]
    a = m["mu20"] / area + 1.0 / 12.0
    b = m["mu02"] / area + 1.0 / 12.0
    c = m["mu11"] / area
    mid = 0.5 * (a + b)
    half = math.sqrt(max(0.0, 0.25 * ((a - b) * (a - b)) + c * c))
    return mid + half, max(mid - half, 1e-12)


def evaluate_blob(
    blob: Mask,
    stages: StageMasks,
    blob_xy: tuple[int, int],
    crop_xy: tuple[int, int],
    *,
    config: DetectorConfig,
    geometry: Geometry,
) -> SpotDetection | None:
    """Apply the blob filters to one blob; None when it fails any of them.

    ``blob`` is the blob's 0/1 mask over its bounding box, which starts at ``blob_xy`` (x, y)
    in ``stages``' pixels; ``stages`` itself starts at ``crop_xy`` of the frame whose pixel
    coordinates the result (and ``geometry.depth``) uses.
    """
    x0, y0 = blob_xy
    h, w = blob.shape
    window = np.s_[y0 : y0 + h, x0 : x0 + w]
    shape = cv2.moments(blob, binaryImage=True)
    area = shape["m00"]
    if not config.min_area_px <= area <= config.max_area_px:
        return None
    colour_px = cv2.countNonZero(stages.colour[window] & blob)
    major, minor = _moment_axes(shape)
    fill = min(1.0, area / (4.0 * math.pi * math.sqrt(major * minor)))
    circularity = math.sqrt(minor / major) * fill
    weights = cv2.moments(stages.contrast[window] * blob)
    if (
        colour_px < config.min_colour_fraction * area
        or circularity < config.min_circularity
        or weights["m00"] <= 0
    ):
        return None
    cu, cv = weights["m10"] / weights["m00"], weights["m01"] / weights["m00"]
    iu, iv = math.floor(cu + 0.5), math.floor(cv + 0.5)
    # The centre must lie on the blob (not a ring or a crescent) and pass the V threshold.
    inside = 0 <= iu < w and 0 <= iv < h and bool(blob[iv, iu])
    value = int(stages.value[y0 + iv, x0 + iu]) if inside else 0
    if value < config.min_value:
        return None
    # integer offsets first: the same blob gives bit-identical floats from any crop
    ox, oy = x0 + crop_xy[0], y0 + crop_xy[1]
    pixel = SpotDetection(cu + ox, cv + oy, value, area, circularity)
    return _metric_filter(pixel, 4.0 * math.sqrt(major), config, geometry)


def _metric_filter(
    det: SpotDetection, major_axis_px: float, config: DetectorConfig, geometry: Geometry
) -> SpotDetection | None:
    """The depth stages; a blob without depth keeps only the pixel filters' verdict."""
    info = geometry.camera_info
    if geometry.depth is None or info is None:
        return det
    return depth_filter(
        det, major_axis_px, config, geometry, spot_depth_m(geometry.depth, det.u, det.v)
    )


def depth_filter(
    det: SpotDetection,
    major_axis_px: float,
    config: DetectorConfig,
    geometry: Geometry,
    z: float | None,
) -> SpotDetection | None:
    """:func:`_metric_filter` with the spot's depth ``z`` (m) already found (None: none)."""
    info = geometry.camera_info
    if z is None or info is None:
        return det
    u, v = det.u, det.v
    focal = math.sqrt(info.fx * info.fy)
    diameter = major_axis_px * z / focal
    largest = config.max_diameter_m + config.blur_allowance_px * z / focal
    if not config.min_diameter_m <= diameter <= largest:
        return None
    if geometry.mount is not None and abs(_height_m(u, v, z, info, geometry.mount)) > (
        config.max_height_m
    ):
        return None
    return SpotDetection(u, v, det.value, det.area_px, det.circularity, diameter, z)


def _height_m(u: float, v: float, z: float, info: CameraInfo, mount: CameraMount) -> float:
    """Height (m) above the floor of ``base_link`` of raw pixel (u, v) at depth z."""
    if info.has_distortion:
        x, y, _ = pixel_to_optical(u, v, z, info)
    else:
        x, y = (u - info.cx) / info.fx * z, (v - info.cy) / info.fy * z
    r = mount.rotation_optical_to_base[2]
    return float(r[0] * x + r[1] * y + r[2] * z + mount.z_m)


def rank(candidates: list[SpotDetection]) -> list[SpotDetection]:
    """Brightest first; ties go to the larger blob, then to the upper-left one."""
    return sorted(candidates, key=lambda d: (-d.value, -d.area_px, d.v, d.u))
