"""The blob stages of the fast detector, for every blob of a rectangle.

The blobs are the 8-connected components of a rectangle's AND mask
(:class:`~virtual_borders.detection.masks.RectMasks`, its pixels in raster order).
:func:`~virtual_borders.detection.kernels.blob_rows` finds them and applies the pixel filters
of the reference's :func:`~virtual_borders.detection.stages.evaluate_blob` in compiled passes
over those pixels, with the same floating-point operations in the same order, so that the
results are bit-identical (the moments are exact integer sums relative to each blob's bounding
box, as ``cv2.moments`` of the blob's crop gives them, the central moments follow OpenCV's
formula); the survivors then go through the depth filters, compiled too.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.detection import kernels
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.depth import (
    MAX_DEPTH_M,
    MAX_RADIUS_PX,
    MIN_DEPTH_M,
    MIN_VALID_PX,
    RADIUS_PX,
)
from virtual_borders.detection.masks import RectMasks, colour_tables
from virtual_borders.detection.regions import CELL_PX, PAD_PX, Rect
from virtual_borders.detection.stages import Geometry, depth_filter

__all__ = [
    "FastParams",
    "blob_spots",
    "depth_filter_all",
    "fast_params",
    "frame_spots",
    "region_spots",
]

Floats = npt.NDArray[np.float64]
Ints = npt.NDArray[np.int32]


def blob_spots(
    masks: RectMasks,
    inner_edges: tuple[bool, bool, bool, bool],
    origin: tuple[int, int],
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection] | None:
    """Every blob of ``masks`` (a rectangle starting at ``origin`` (x, y) of the frame) that
    passes the blob filters, in the order of their first pixels; None when a blob that may pass
    (or one still too small) touches an edge of the rectangle that ``inner_edges`` (left, top,
    right, bottom) marks as inside the image, so that it may continue beyond."""
    area_limits, limits = _pixel_limits(config)
    rows, open_ended = kernels.blob_rows(
        masks.points, masks.contrast, masks.colour, masks.value, inner_edges, area_limits, limits
    )
    if open_ended:
        return None
    passed = rows[rows[:, 0] > 0]
    if len(passed) == 0:
        return []
    # integer offsets first: the same blob gives bit-identical floats from any rectangle
    u = passed[:, 1] + (passed[:, 7].astype(np.int64) + origin[0]).astype(np.float64)
    v = passed[:, 2] + (passed[:, 8].astype(np.int64) + origin[1]).astype(np.float64)
    return _spots(u, v, passed[:, 3:7], config, geometry)


@dataclass(frozen=True, eq=False)
class FastParams:
    """A configuration's arguments of the default path's kernels, with fixed types (one
    compiled version serves every configuration), made once per configuration."""

    seed_limits: tuple[int, int, int]
    seed_tables: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8], Ints, Ints]
    stages: tuple[int, int, npt.NDArray[np.uint8], npt.NDArray[np.uint8], Ints, Ints]
    area_limits: tuple[float, float]
    limits: tuple[float, float, int]
    # the same, as the plain arrays of kernels.frame_spots (FRAME_INTS, FRAME_FLOATS, the
    # stacked bits and verdicts, sdiv and hdiv)
    frame_ints: npt.NDArray[np.int64]
    frame_floats: Floats
    frame_tables: npt.NDArray[np.uint8]
    frame_divisors: Ints


@functools.lru_cache(maxsize=16)
def fast_params(config: DetectorConfig) -> FastParams:
    """The :class:`FastParams` of ``config``."""
    bits, verdicts = colour_tables(config)
    area_limits, limits = _pixel_limits(config)
    seed = kernels.seed_limits(config.min_value, config.core_min_value, config.min_saturation)
    window, offset = int(config.local_window_px), int(config.local_offset)
    return FastParams(
        seed,
        (bits, verdicts, kernels.SDIV, kernels.HDIV),
        (
            int(config.local_window_px),
            int(config.local_offset),
            bits,
            verdicts,
            kernels.SDIV,
            kernels.HDIV,
        ),
        area_limits,
        limits,
        np.array([CELL_PX, PAD_PX, *seed, window, offset], np.int64),
        np.array([*area_limits, *limits[:2], config.full_frame_fraction], np.float64),
        np.ascontiguousarray(np.concatenate([bits, verdicts]), dtype=np.uint8),
        np.ascontiguousarray(np.stack([kernels.SDIV, kernels.HDIV]), dtype=np.int32),
    )


def frame_spots(
    flat: npt.NDArray[np.uint8],
    origin: tuple[int, int],
    *,
    params: FastParams,
    config: DetectorConfig,
    geometry: Geometry,
) -> tuple[list[SpotDetection], list[Rect]]:
    """The default path's spots of a searched image (``flat``: its (H, 3 W) bytes; it starts
    at ``origin`` of the frame), seed cells, regions and all, in one compiled call
    (:func:`~.kernels.frame_spots`), through the depth filters; and the regions whose blob may
    continue beyond them (each blob once; the caller grows those regions)."""
    rows, open_ended = kernels.frame_spots(
        flat,
        flat.shape[1] // 3,
        params.frame_ints,
        params.frame_floats,
        params.frame_tables,
        params.frame_divisors,
        origin[0],
        origin[1],
    )
    spots = [] if len(rows) == 0 else _spots(rows[:, 0], rows[:, 1], rows[:, 2:6], config, geometry)
    rects: list[Rect] = [(x0, y0, x1, y1) for x0, y0, x1, y1 in open_ended.tolist()]
    return spots, rects


def region_spots(
    flat: npt.NDArray[np.uint8],
    rect: tuple[int, int, int, int],
    inner_edges: tuple[bool, bool, bool, bool],
    origin: tuple[int, int],
    *,
    params: FastParams,
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection] | None:
    """The default path's :func:`blob_spots` of ``rect`` of the searched image (``flat``: its
    (H, 3 W) bytes; it starts at ``origin`` of the frame), the pixel stages included, in one
    compiled call (:func:`~.kernels.region_spots`)."""
    rows, open_ended = kernels.region_spots(
        flat, rect, params.stages, inner_edges, params.area_limits, params.limits, origin
    )
    if open_ended:
        return None
    if len(rows) == 0:
        return []
    return _spots(rows[:, 0], rows[:, 1], rows[:, 2:6], config, geometry)


def _spots(
    u: Floats, v: Floats, rest: Floats, config: DetectorConfig, geometry: Geometry
) -> list[SpotDetection]:
    """The detections at (``u``, ``v``) with ``rest`` = (value, area, circularity, major
    axis) rows, through the depth filters (the rows' depths first, where the common case,
    no distortion, can be measured in one call: each detection is then made once)."""
    info, depth = geometry.camera_info, geometry.depth
    if depth is not None and info is not None:
        u, v, axis_px = (np.ascontiguousarray(a) for a in (u, v, rest[:, 3]))
        params, distorted = _depth_params(info, geometry.mount, config)
        if not distorted:
            rows = kernels.depth_rows(depth, depth.dtype == np.uint16, u, v, axis_px, params)
            return _with_depths(u, v, rest, rows)
    found = [
        SpotDetection(uk, vk, int(row[0]), row[1], row[2])
        for uk, vk, row in zip(u.tolist(), v.tolist(), rest.tolist(), strict=True)
    ]
    return depth_filter_all(found, u, v, rest[:, 3], config=config, geometry=geometry)


def _with_depths(u: Floats, v: Floats, rest: Floats, rows: Floats) -> list[SpotDetection]:
    """The detections of :func:`_spots` whose :func:`~.kernels.depth_rows` row keeps them
    (the same as :func:`depth_filter_all` on them: no depth keeps the pixel verdict, else the
    row's verdict with its diameter and depth)."""
    out = []
    for uk, vk, row, (d_m, keep, diameter) in zip(
        u.tolist(), v.tolist(), rest.tolist(), rows.tolist(), strict=True
    ):
        if math.isnan(d_m):
            out.append(SpotDetection(uk, vk, int(row[0]), row[1], row[2]))
        elif keep:
            out.append(SpotDetection(uk, vk, int(row[0]), row[1], row[2], diameter, d_m))
    return out


@functools.lru_cache(maxsize=16)
def _pixel_limits(
    config: DetectorConfig,
) -> tuple[tuple[float, float], tuple[float, float, int]]:
    """blob_rows' limits, with fixed types (one compiled version serves every config)."""
    return (float(config.min_area_px), float(config.max_area_px)), (
        float(config.min_colour_fraction),
        float(config.min_circularity),
        int(config.min_value),
    )


@functools.lru_cache(maxsize=16)
def _metric_limits(config: DetectorConfig) -> tuple[float, float, float, float]:
    """metric_filter's limits, with fixed types."""
    return (
        float(config.min_diameter_m),
        float(config.max_diameter_m),
        float(config.blur_allowance_px),
        float(config.max_height_m),
    )


def depth_filter_all(
    found: list[SpotDetection],
    u: Floats,
    v: Floats,
    axis_px: Floats,
    *,
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """:func:`~virtual_borders.detection.stages.depth_filter` on every detection (at pixels
    ``u``, ``v``; compiled, the same float operations, one call: :func:`~.kernels.depth_rows`);
    a detection without depth keeps the pixel verdict."""
    info, mount, depth = geometry.camera_info, geometry.mount, geometry.depth
    if depth is None or info is None:
        return found
    # contiguous: one compiled version per kernel, found by numba's fast dispatch (a strided
    # column would make it search its versions for a conversion at every call)
    u, v, axis_px = (np.ascontiguousarray(a) for a in (u, v, axis_px))
    params, distorted = _depth_params(info, mount, config)
    millimetres = depth.dtype == np.uint16
    if distorted:  # rare: the reference's own per-spot path
        z = kernels.spot_depths(
            depth, millimetres, u, v, (RADIUS_PX, MAX_RADIUS_PX, MIN_VALID_PX), RANGE_M
        )
        depths = [None if math.isnan(d) else d for d in z.tolist()]
        kept = (
            depth_filter(d, a, config, geometry, zk)
            for d, a, zk in zip(found, axis_px.tolist(), depths, strict=True)
        )
        return [d for d in kept if d is not None]
    rows = kernels.depth_rows(depth, millimetres, u, v, axis_px, params)
    out = []
    for det, (d_m, keep, diameter) in zip(found, rows.tolist(), strict=True):
        if math.isnan(d_m):
            out.append(det)
        elif keep:
            out.append(
                SpotDetection(det.u, det.v, det.value, det.area_px, det.circularity, diameter, d_m)
            )
    return out


RANGE_M = (MIN_DEPTH_M, MAX_DEPTH_M)
# the last geometry's depth_rows parameters: (camera info, mount, config, params, distorted),
# found by identity (a robot's frames share their camera info and mount objects)
_last_params: list[tuple[CameraInfo, CameraMount | None, DetectorConfig, Floats, bool]] = []


def _depth_params(
    info: CameraInfo, mount: CameraMount | None, config: DetectorConfig
) -> tuple[Floats, bool]:
    """:func:`~.kernels.depth_rows`' parameters (:data:`~.kernels.DEPTH_PARAMS`) for this
    camera, mount and config, and whether the reference's per-spot path is needed instead (a
    mount and a distorted camera)."""
    for last in _last_params:
        if last[0] is info and last[1] is mount and last[2] is config:
            return last[3], last[4]
    r = mount.rotation_optical_to_base[2] if mount is not None else np.zeros(3)
    z_m = float(mount.z_m) if mount is not None else 0.0
    params = np.array(
        [
            RADIUS_PX,
            MAX_RADIUS_PX,
            MIN_VALID_PX,
            *RANGE_M,
            float(info.fx),
            float(info.fy),
            float(info.cx),
            float(info.cy),
            float(r[0]),
            float(r[1]),
            float(r[2]),
            z_m,
            1.0 if mount is not None else 0.0,
            *_metric_limits(config),
        ],
        np.float64,
    )
    distorted = mount is not None and info.has_distortion
    _last_params[:] = [(info, mount, config, params, distorted)]
    return params, distorted
