"""The blob stages of the fast detector, for every blob of a rectangle.

The blobs are the 8-connected components of a rectangle's AND mask
(:class:`~virtual_borders.detection.masks.RectMasks`). A few go one by one through
:func:`~virtual_borders.detection.stages.evaluate_blob`, the reference's own filters; many (a
frame full of red clutter) go through the same filters vectorised over all blobs at once, with
the same floating-point operations in the same order, so that the results are bit-identical:
the moments are exact integer sums relative to each blob's bounding box (as ``cv2.moments`` of
the blob's crop gives them), the central moments follow OpenCV's formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.depth import spot_depth_m
from virtual_borders.detection.masks import RectMasks
from virtual_borders.detection.stages import Geometry, depth_filter, evaluate_blob

__all__ = ["Components", "evaluate", "label_blobs"]

Floats = npt.NDArray[np.float64]
Ints = npt.NDArray[np.int32]
_RADIUS_PX = 3  # the first window of spot_depth_m (its default radius_px)
FEW_BLOBS = 3  # up to this many candidates, the per-blob filters are cheaper
LARGE_PX = 40_000  # above this, label without OpenCV's statistics (slow on large images)
_L, _T, _W, _H, _A = (
    cv2.CC_STAT_LEFT,
    cv2.CC_STAT_TOP,
    cv2.CC_STAT_WIDTH,
    cv2.CC_STAT_HEIGHT,
    cv2.CC_STAT_AREA,
)


@dataclass(frozen=True, eq=False)
class Components:
    """The components of a rectangle's AND mask: ``labels`` (int32 image), ``stats`` (n, 5)
    as ``cv2.connectedComponentsWithStats`` gives them, ``candidate`` the labels that may pass
    (area within the limits, a pixel with V >= ``min_value``), and ``open_ended`` True when
    such a blob (or one still too small) touches an edge of the rectangle that lies inside the
    image, so that it may continue beyond."""

    labels: Ints
    stats: Ints
    candidate: npt.NDArray[np.bool_]
    open_ended: bool
    points: Ints | None = None  # (N, 2) x, y of the mask's pixels, when already found


def label_blobs(
    masks: RectMasks, inner_edges: tuple[bool, bool, bool, bool], config: DetectorConfig
) -> Components:
    """Label ``masks.combined``; ``inner_edges`` (left, top, right, bottom) tell which edges
    of the rectangle lie inside the image."""
    labels, stats, points = _components(masks.combined, masks.points)
    n = len(stats)
    if n == 1:
        return Components(labels, stats, np.zeros(1, dtype=bool), False)
    area = stats[:, _A]
    if not np.any(area[1:] <= config.max_area_px):  # every blob is already too large
        return Components(labels, stats, np.zeros(n, dtype=bool), False)
    may_grow = np.zeros(n, dtype=bool)
    if points is not None:  # the mask's pixels are known: their V decides
        xs, ys = points[:, 0], points[:, 1]
        strong = masks.value[ys, xs] >= config.min_value
        may_grow[labels[ys[strong], xs[strong]]] = True
    else:
        _, high = cv2.threshold(masks.value, config.min_value - 1, 255, cv2.THRESH_BINARY)
        found = cv2.findNonZero(cv2.bitwise_and(high, masks.combined))
        if found is not None:
            xy = np.asarray(found).reshape(-1, 2)
            may_grow[labels[xy[:, 1], xy[:, 0]]] = True
    may_grow[0] = False
    may_grow &= area <= config.max_area_px
    h, w = masks.combined.shape
    left, top, right, bottom = inner_edges
    open_ended = any(
        (left and x == 0) or (top and y == 0) or (right and x + bw == w) or (bottom and y + bh == h)
        for x, y, bw, bh, _ in stats[may_grow].tolist()
    )
    candidate = may_grow & (area >= config.min_area_px)
    return Components(labels, stats, candidate, open_ended, points)


def _components(
    combined: npt.NDArray[np.uint8], points: Ints | None = None
) -> tuple[Ints, Ints, Ints | None]:
    """Labels and statistics of the 8-connected components of ``combined``; on a large image
    the statistics come from the mask's pixels (``points``, (N, 2) x, y in raster order, when
    known; the same values, several times faster), which are returned too."""
    if combined.size <= LARGE_PX:
        _, small, small_stats, _ = cv2.connectedComponentsWithStats(combined, connectivity=8)
        return np.asarray(small, np.int32), np.asarray(small_stats, np.int32), points
    n, labels_ = cv2.connectedComponents(combined, connectivity=8, ltype=cv2.CV_32S)
    labels = np.asarray(labels_, np.int32)
    h, w = combined.shape
    stats = np.zeros((n, 5), dtype=np.int32)
    stats[0] = (0, 0, w, h, combined.size)
    if points is None:
        found = cv2.findNonZero(combined)
        points = np.zeros((0, 2), np.int32) if found is None else np.asarray(found, np.int32)
    xy = points.reshape(-1, 2)
    xs, ys = xy[:, 0], xy[:, 1]
    lab: Ints = labels[ys, xs]
    low = np.full((2, n), np.iinfo(np.int32).max, dtype=np.int32)
    high = np.full((2, n), -1, dtype=np.int32)
    for k, coord in enumerate((xs, ys)):
        np.minimum.at(low[k], lab, coord)
        np.maximum.at(high[k], lab, coord)
    area = np.bincount(lab, minlength=n)
    stats[1:] = np.stack([low[0], low[1], high[0] - low[0] + 1, high[1] - low[1] + 1, area], 1)[1:]
    stats[0, _A] = combined.size - int(area[1:].sum())
    return labels, stats, xy


def evaluate(
    masks: RectMasks,
    blobs: Components,
    origin: tuple[int, int],
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """Every candidate blob of ``masks`` (whose rectangle starts at ``origin`` (x, y) of the
    frame) that passes the blob filters, in label order."""
    candidates = np.flatnonzero(blobs.candidate)
    if len(candidates) <= FEW_BLOBS:
        found = []
        for label in candidates.tolist():
            x, y, w, h, _ = blobs.stats[label].tolist()
            blob = (blobs.labels[y : y + h, x : x + w] == label).view(np.uint8)
            det = evaluate_blob(blob, masks, (x, y), origin, config=config, geometry=geometry)
            if det is not None:
                found.append(det)
        return found
    return _all_at_once(masks, blobs, origin, config, geometry)


def _all_at_once(
    masks: RectMasks,
    blobs: Components,
    origin: tuple[int, int],
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """:func:`evaluate` vectorised over all candidate blobs."""
    xy = blobs.points
    if xy is None:
        xy = np.asarray(cv2.findNonZero(masks.combined), np.int32).reshape(-1, 2)
    lab = blobs.labels[xy[:, 1], xy[:, 0]]
    keep = blobs.candidate[lab]
    lab, xs, ys = lab[keep], xy[keep, 0], xy[keep, 1]
    n = len(blobs.stats)
    left, top = blobs.stats[:, _L], blobs.stats[:, _T]
    dx = (xs - left[lab]).astype(np.int64)
    dy = (ys - top[lab]).astype(np.int64)
    c = masks.contrast[ys, xs].astype(np.int64)
    idx = np.flatnonzero(blobs.candidate)

    def total(weights: npt.NDArray[np.int64] | None) -> Floats:
        return np.bincount(lab, weights, minlength=n).astype(np.float64)[idx]

    a = total(None)
    moments = {"m10": total(dx), "m01": total(dy)}
    moments |= {"m20": total(dx * dx), "m11": total(dx * dy), "m02": total(dy * dy)}
    major, minor = _axes(a, moments)
    fill = np.minimum(1.0, a / (4.0 * math.pi * np.sqrt(major * minor)))
    circularity = np.sqrt(minor / major) * fill
    w00, w10, w01 = total(c), total(c * dx), total(c * dy)
    colour = total((masks.colour[ys, xs] != 0).astype(np.int64))
    passed = ~(colour < config.min_colour_fraction * a) & ~(circularity < config.min_circularity)
    sel = np.flatnonzero(passed & (w00 > 0))
    cu, cv = w10[sel] / w00[sel], w01[sel] / w00[sel]
    labels = idx[sel]
    iu = np.floor(cu + 0.5).astype(np.int64)
    iv = np.floor(cv + 0.5).astype(np.int64)
    # the centre must lie on the blob (not a ring or a crescent) and pass the V threshold
    inside = (iu >= 0) & (iu < blobs.stats[labels, _W]) & (iv >= 0) & (iv < blobs.stats[labels, _H])
    py, px = np.where(inside, top[labels] + iv, 0), np.where(inside, left[labels] + iu, 0)
    on = inside & (blobs.labels[py, px] == labels)
    value = np.where(on, masks.value[py, px], 0)
    ok = value >= config.min_value
    # integer offsets first: the same blob gives bit-identical floats from any rectangle
    u = cu + (left[labels] + origin[0]).astype(np.float64)
    v = cv + (top[labels] + origin[1]).astype(np.float64)
    found = [
        SpotDetection(float(u[k]), float(v[k]), int(value[k]), float(a[s]), float(circularity[s]))
        for k, s in enumerate(sel.tolist())
        if ok[k]
    ]
    return _depth_filter(found, 4.0 * np.sqrt(major[sel][ok]), config, geometry)


def _axes(area: Floats, m: dict[str, Floats]) -> tuple[Floats, Floats]:
    """Eigenvalues (major, minor) per blob of the second central moments per pixel, px^2, with
    the 1/12 px^2 of each pixel's own extent (as stages._moment_axes, elementwise), from the
    raw moments ``m`` (m10, m01, m20, m11, m02) relative to each bounding box."""
    m10, m01, m20, m11, m02 = m["m10"], m["m01"], m["m20"], m["m11"], m["m02"]
    inv = 1.0 / area
    cx, cy = m10 * inv, m01 * inv
    a = (m20 - m10 * cx) / area + 1.0 / 12.0
    b = (m02 - m01 * cy) / area + 1.0 / 12.0
    c = (m11 - m10 * cy) / area
    mid = 0.5 * (a + b)
    half = np.sqrt(np.maximum(0.0, 0.25 * ((a - b) * (a - b)) + c * c))
    return mid + half, np.maximum(mid - half, 1e-12)


def _depth_filter(
    found: list[SpotDetection], axis_px: Floats, config: DetectorConfig, geometry: Geometry
) -> list[SpotDetection]:
    """:func:`~virtual_borders.detection.stages.depth_filter` on every detection at once (the
    same float operations elementwise); a detection without depth keeps the pixel verdict."""
    info, mount = geometry.camera_info, geometry.mount
    if geometry.depth is None or info is None or not found:
        return found
    if mount is not None and info.has_distortion:  # rare: the reference's own per-spot path
        depths = _spot_depths_m(geometry.depth, *_uv(found))
        kept = (
            depth_filter(d, float(a), config, geometry, z)
            for d, a, z in zip(found, axis_px, depths, strict=True)
        )
        return [d for d in kept if d is not None]
    u, v = _uv(found)
    depths = _spot_depths_m(geometry.depth, u, v)
    z = np.array([np.nan if d is None else d for d in depths])
    focal = math.sqrt(info.fx * info.fy)
    diameter = axis_px * z / focal
    largest = config.max_diameter_m + config.blur_allowance_px * z / focal
    ok = (config.min_diameter_m <= diameter) & (diameter <= largest)
    if mount is not None:
        r = mount.rotation_optical_to_base[2]
        x, y = (u - info.cx) / info.fx * z, (v - info.cy) / info.fy * z
        ok &= ~(np.abs(r[0] * x + r[1] * y + r[2] * z + mount.z_m) > config.max_height_m)
    out = []
    for k, det in enumerate(found):
        depth = depths[k]
        if depth is None:
            out.append(det)
        elif ok[k]:
            d_m = float(diameter[k])
            out.append(
                SpotDetection(det.u, det.v, det.value, det.area_px, det.circularity, d_m, depth)
            )
    return out


def _uv(found: list[SpotDetection]) -> tuple[Floats, Floats]:
    return np.array([d.u for d in found]), np.array([d.v for d in found])


def _spot_depths_m(depth: npt.NDArray[np.generic], u: Floats, v: Floats) -> list[float | None]:
    """:func:`~virtual_borders.detection.depth.spot_depth_m` at every (u, v), vectorised for
    the usual case (>= 3 valid depths in the first 7 x 7 window)."""
    h, w = depth.shape
    off = np.arange(-_RADIUS_PX, _RADIUS_PX + 1)
    xx = np.floor(u + 0.5).astype(np.int64)[:, None, None] + off[None, None, :]
    yy = np.floor(v + 0.5).astype(np.int64)[:, None, None] + off[None, :, None]
    inside = ((xx >= 0) & (xx < w) & (yy >= 0) & (yy < h)).reshape(len(u), -1)
    z = depth[np.clip(yy, 0, h - 1), np.clip(xx, 0, w - 1)].astype(np.float64)
    z = z.reshape(len(u), -1)
    if depth.dtype == np.uint16:
        z *= 0.001
    with np.errstate(invalid="ignore"):
        valid = inside & (z >= 0.1) & (z <= 10.0)
    z[~valid] = np.nan
    z.sort(axis=1)  # NaN last
    n = valid.sum(axis=1)
    rows = np.arange(len(u))
    median = (z[rows, np.maximum(n - 1, 0) // 2] + z[rows, n // 2]) / 2.0
    return [
        float(median[k]) if n[k] >= 3 else spot_depth_m(depth, float(u[k]), float(v[k]))
        for k in range(len(u))
    ]
