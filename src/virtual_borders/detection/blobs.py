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

import numpy as np
import numpy.typing as npt

from virtual_borders.detection import kernels
from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.depth import (
    MAX_DEPTH_M,
    MAX_RADIUS_PX,
    MIN_DEPTH_M,
    MIN_VALID_PX,
    RADIUS_PX,
)
from virtual_borders.detection.masks import RectMasks
from virtual_borders.detection.stages import Geometry, depth_filter

__all__ = ["blob_spots"]

Floats = npt.NDArray[np.float64]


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
    found = [
        SpotDetection(uk, vk, int(row[3]), row[4], row[5])
        for uk, vk, row in zip(u.tolist(), v.tolist(), passed.tolist(), strict=True)
    ]
    return _depth_filter(found, u, v, passed[:, 6], config=config, geometry=geometry)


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


def _depth_filter(
    found: list[SpotDetection],
    u: Floats,
    v: Floats,
    axis_px: Floats,
    *,
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """:func:`~virtual_borders.detection.stages.depth_filter` on every detection (at pixels
    ``u``, ``v``; compiled, the same float operations); a detection without depth keeps the
    pixel verdict."""
    info, mount, depth = geometry.camera_info, geometry.mount, geometry.depth
    if depth is None or info is None:
        return found
    z = kernels.spot_depths(
        depth,
        depth.dtype == np.uint16,
        u,
        v,
        (RADIUS_PX, MAX_RADIUS_PX, MIN_VALID_PX),
        (MIN_DEPTH_M, MAX_DEPTH_M),
    )
    depths = [None if math.isnan(d) else d for d in z.tolist()]
    if mount is not None and info.has_distortion:  # rare: the reference's own per-spot path
        kept = (
            depth_filter(d, a, config, geometry, zk)
            for d, a, zk in zip(found, axis_px.tolist(), depths, strict=True)
        )
        return [d for d in kept if d is not None]
    r = mount.rotation_optical_to_base[2] if mount is not None else np.zeros(3)
    z_m = float(mount.z_m) if mount is not None else 0.0
    ok, diameters = kernels.metric_filter(
        u,
        v,
        axis_px,
        z,
        (float(info.fx), float(info.fy), float(info.cx), float(info.cy)),
        (float(r[0]), float(r[1]), float(r[2]), z_m, mount is not None),
        _metric_limits(config),
    )
    out = []
    for det, d_m, keep, diameter in zip(
        found, depths, ok.tolist(), diameters.tolist(), strict=True
    ):
        if d_m is None:
            out.append(det)
        elif keep:
            out.append(
                SpotDetection(det.u, det.v, det.value, det.area_px, det.circularity, diameter, d_m)
            )
    return out
