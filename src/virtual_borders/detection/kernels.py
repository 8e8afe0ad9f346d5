"""Compiled (numba) loops of the fast detector, each a single pass over its pixels.

What OpenCV would do in several whole-array calls (each a pass over memory plus Python
overhead per call) is one loop here: the V channel and the hot cells in one read of the frame;
a rectangle's contrast, colour test and AND mask in one pass, the HSV conversion only at the
locally bright pixels; a rectangle's blob filters in one pass per blob. The arithmetic is
OpenCV's own where the reference uses OpenCV: the 8-bit BGR -> HSV conversion is the integer
code of ``cv2.COLOR_BGR2HSV`` (``RGB2HSV_b``: 12-bit fixed-point division tables), the blob
moments are exact integer sums, and the floating-point formulas are the reference's in the same
order (numba does not reassociate or fuse them), so results are bit-identical; tests check
every byte of the HSV conversion and the blob filters against the reference.

Every kernel is compiled once per argument types on first use and cached on disk.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

__all__ = [
    "BLOB_FIELDS",
    "HSV_SHIFT",
    "bgr_to_hsv",
    "blob_rows",
    "components",
    "metric_filter",
    "rect_stages",
    "spot_depths",
    "value_and_cells",
]

F = TypeVar("F", bound=Callable[..., Any])


def _compiled(fn: F) -> F:
    return cast(F, numba.njit(cache=True, nogil=True, boundscheck=False)(fn))


HSV_SHIFT = 12  # OpenCV's hsv_shift
# OpenCV's tables: saturate_cast<int>((255 << 12) / i), saturate_cast<int>((180 << 12) / (6 i));
# no quotient is a tie at .5 for i <= 255, so rounding half up is OpenCV's rounding.
_I = np.arange(1, 256, dtype=np.float64)
SDIV = np.concatenate([[0], np.floor((255 << HSV_SHIFT) / _I + 0.5)]).astype(np.int32)
HDIV = np.concatenate([[0], np.floor((180 << HSV_SHIFT) / (6.0 * _I) + 0.5)]).astype(np.int32)
_HALF = 1 << (HSV_SHIFT - 1)


@_compiled
def _hsv(b: Any, g: Any, r: Any, sdiv: Any, hdiv: Any) -> tuple[int, int, int]:
    """OpenCV's 8-bit BGR -> HSV (hue 0..179) of one pixel."""
    v = max(b, g, r)
    diff = v - min(b, g, r)
    s = (diff * sdiv[v] + _HALF) >> HSV_SHIFT
    if v == r:
        h = g - b
    elif v == g:
        h = b - r + 2 * diff
    else:
        h = r - g + 4 * diff
    h = (h * hdiv[diff] + _HALF) >> HSV_SHIFT
    if h < 0:
        h += 180
    return h, s, v


@_compiled
def bgr_to_hsv(bgr: Any, sdiv: Any, hdiv: Any) -> Any:
    """(N, 3) BGR uint8 -> (N, 3) HSV uint8, as ``cv2.cvtColor(..., COLOR_BGR2HSV)``."""
    out = np.empty_like(bgr)
    for i in range(bgr.shape[0]):
        h, s, v = _hsv(np.int32(bgr[i, 0]), np.int32(bgr[i, 1]), np.int32(bgr[i, 2]), sdiv, hdiv)
        out[i, 0], out[i, 1], out[i, 2] = h, s, v
    return out


@_compiled
def value_and_cells(flat: Any, w: int, cell: int, value: Any) -> Any:
    """Write V = max(B, G, R) of the frame, given as its (H, 3 W) interleaved bytes, into
    ``value`` (H, W) and return the (ceil(H / cell), ceil(W / cell)) largest V of each cell."""
    h = flat.shape[0]
    gh, gw = (h + cell - 1) // cell, (w + cell - 1) // cell
    cells = np.zeros((gh, gw), np.uint8)
    top = np.empty(w, np.uint8)  # the largest V of each column within the band of cells
    for cy in range(gh):
        top[:] = 0
        for y in range(cy * cell, min(h, cy * cell + cell)):
            src, dst = flat[y], value[y]
            # two simple loops (each vectorised by the compiler) rather than one
            for x in range(w):
                dst[x] = max(src[3 * x], src[3 * x + 1], src[3 * x + 2])
            for x in range(w):
                top[x] = max(top[x], dst[x])
        for cx in range(gw):
            best = np.uint8(0)
            for x in range(cx * cell, min(w, cx * cell + cell)):
                best = max(best, top[x])
            cells[cy, cx] = best
    return cells


@_compiled
def rect_stages(
    flat: Any,
    value: Any,
    mean: Any,
    origin: tuple[int, int],
    rect: tuple[int, int, int, int],
    offset: int,
    bits: Any,
    verdicts: Any,
    sdiv: Any,
    hdiv: Any,
) -> tuple[Any, Any, Any]:
    """The pixel stages of ``rect`` (x0, y0, x1, y1, frame pixels) of the frame (``flat``: its
    (H, 3 W) interleaved BGR bytes) with its V channel ``value``; ``mean`` is the box mean of V
    over a rectangle starting at ``origin`` (x, y) that holds ``rect``. ``bits`` (3, 256) are
    the per-channel code bits, ``verdicts`` (2, 256) the (colour OR core, colour) verdicts of a
    code (0 / 255).

    Returns the AND mask's pixels ((N, 2) int32 x, y in ``rect``'s pixels, raster order) with
    their contrast (V - mean, uint8) and true-colour verdict (0 / 255).
    """
    x0, y0, x1, y1 = rect
    ox, oy = origin
    h, w = y1 - y0, x1 - x0
    size = max(16, h * w // 16)
    points = np.empty((size, 2), np.int32)
    contrast = np.empty(size, np.uint8)
    colour = np.empty(size, np.uint8)
    n = 0
    for y in range(h):
        # row slices indexed from 0: the compiler then knows no index is negative
        vrow, mrow = value[y0 + y, x0:x1], mean[y0 + y - oy, x0 - ox : x1 - ox]
        src = flat[y0 + y, 3 * x0 : 3 * x1]
        for x in range(w):
            c = np.int32(vrow[x]) - np.int32(mrow[x])
            if c <= offset:
                continue
            i = 3 * x
            hue, sat, val = _hsv(
                np.int32(src[i]), np.int32(src[i + 1]), np.int32(src[i + 2]), sdiv, hdiv
            )
            code = bits[0, hue] + bits[1, sat] + bits[2, val]
            if verdicts[0, code] == 0:
                continue
            if n == len(contrast):
                points, contrast, colour = _grow(points, contrast, colour)
            points[n, 0], points[n, 1] = x, y
            contrast[n], colour[n] = c, verdicts[1, code]
            n += 1
    return points[:n], contrast[:n], colour[:n]


@_compiled
def _grow(points: Any, contrast: Any, colour: Any) -> tuple[Any, Any, Any]:
    n = len(contrast)
    more = (np.empty((2 * n, 2), np.int32), np.empty(2 * n, np.uint8), np.empty(2 * n, np.uint8))
    more[0][:n], more[1][:n], more[2][:n] = points, contrast, colour
    return more


@_compiled
def _root(parent: Any, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]  # path halving
        i = parent[i]
    return i


@_compiled
def components(points: Any) -> tuple[Any, int]:
    """The 8-connected components of a set of pixels given in raster order ((N, 2) x, y):
    (component of each pixel, numbered 0.. in the order of their first pixel; count). Each
    pixel is joined to its left neighbour and to the pixels x - 1 .. x + 1 of the row above,
    found by one pointer that moves along that row."""
    n = len(points)
    parent = np.arange(n)
    row_y, row_start, above_start, above_end, j = -2, 0, 0, 0, 0
    for i in range(n):
        x, y = points[i, 0], points[i, 1]
        if y != row_y:
            if y == row_y + 1:
                above_start, above_end = row_start, i
            else:
                above_start = above_end = i
            row_y, row_start, j = y, i, above_start
        if i > row_start and points[i - 1, 0] == x - 1:
            parent[_root(parent, i)] = _root(parent, i - 1)
        while j < above_end and points[j, 0] < x - 1:
            j += 1
        k = j
        while k < above_end and points[k, 0] <= x + 1:
            a, b = _root(parent, i), _root(parent, k)
            if a != b:
                parent[max(a, b)] = min(a, b)
            k += 1
    label = np.empty(n, np.int64)
    count = 0
    for i in range(n):
        r = _root(parent, i)
        if r == i:
            label[i] = count
            count += 1
        else:
            label[i] = label[r]
    return label, count


# the columns of blob_rows' result
BLOB_FIELDS = ("passed", "u", "v", "value", "area", "circularity", "major_axis_px", "left", "top")


@_compiled
def blob_rows(
    points: Any,
    contrast: Any,
    colour: Any,
    value: Any,
    inner_edges: tuple[bool, bool, bool, bool],
    area_limits: tuple[float, float],
    limits: tuple[float, float, int],
) -> tuple[Any, bool]:
    """The blobs of a rectangle's AND mask (``points`` in raster order with their ``contrast``
    and ``colour``, from :func:`rect_stages`; ``value`` is the rectangle's V) and the pixel
    filters of ``stages.evaluate_blob`` for each that may pass, with the same floating-point
    operations in the same order.

    A blob may pass with its area within ``area_limits`` (min, max px) and a pixel with V >=
    ``min_value``; ``limits`` = (min_colour_fraction, min_circularity, min_value). When such a
    blob (or one still too small) touches an edge of the rectangle that ``inner_edges`` (left,
    top, right, bottom) marks as inside the image, it may continue beyond: the result is then
    (no rows, True). Otherwise (rows, False), rows of BLOB_FIELDS: passed (0 / 1), the
    contrast-weighted centroid (u, v) relative to the blob's bounding box, V at its pixel, area
    (px), circularity, the major axis 4 sqrt(lambda_max) (px), the box's left and top.
    """
    min_area, max_area = area_limits
    min_colour_fraction, min_circularity, min_value = limits
    label, count = components(points)
    area, box, strong = _boxes(points, label, count, value, min_value)
    h, w = value.shape
    left, top, right, bottom = inner_edges
    candidate = np.zeros(count, np.bool_)
    for k in range(count):
        if not strong[k] or area[k] > max_area:
            continue
        if (
            (left and box[k, 0] == 0)
            or (top and box[k, 1] == 0)
            or (right and box[k, 2] == w - 1)
            or (bottom and box[k, 3] == h - 1)
        ):
            return np.zeros((0, 9), np.float64), True
        candidate[k] = area[k] >= min_area
    sums = _moments(points, contrast, colour, label, box, candidate)
    picked = np.flatnonzero(candidate)
    out = np.zeros((len(picked), 9), np.float64)
    for row in range(len(picked)):
        k = picked[row]
        s = sums[k]
        a = float(area[k])
        major, minor = _axes(a, float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(s[4]))
        fill = min(1.0, a / (4.0 * math.pi * math.sqrt(major * minor)))
        circularity = math.sqrt(minor / major) * fill
        out[row, 4], out[row, 5], out[row, 6] = a, circularity, 4.0 * math.sqrt(major)
        out[row, 7], out[row, 8] = box[k, 0], box[k, 1]
        if s[8] < min_colour_fraction * a or circularity < min_circularity or s[5] <= 0:
            continue
        cu, cv = float(s[6]) / float(s[5]), float(s[7]) / float(s[5])
        iu, iv = math.floor(cu + 0.5), math.floor(cv + 0.5)
        # the centre must lie on the blob (not a ring or a crescent) and pass the V threshold
        cx, cy = box[k, 0] + iu, box[k, 1] + iv
        centre = 0
        inside = 0 <= iu <= box[k, 2] - box[k, 0] and 0 <= iv <= box[k, 3] - box[k, 1]
        if inside and _label_at(points, label, cx, cy) == k:
            centre = value[cy, cx]
        out[row, 1], out[row, 2], out[row, 3] = cu, cv, centre
        out[row, 0] = 1.0 if centre >= min_value else 0.0
    return out, False


@_compiled
def _boxes(points: Any, label: Any, count: int, value: Any, min_value: int) -> tuple[Any, Any, Any]:
    """Per component: area (px), bounding box (left, top, right, bottom; inclusive) and
    whether a pixel has V >= ``min_value``."""
    area = np.zeros(count, np.int64)
    box = np.empty((count, 4), np.int64)
    box[:, 0:2] = 1 << 30
    box[:, 2:4] = -1
    strong = np.zeros(count, np.bool_)
    for i in range(len(points)):
        k, x, y = label[i], points[i, 0], points[i, 1]
        area[k] += 1
        box[k, 0], box[k, 1] = min(box[k, 0], x), min(box[k, 1], y)
        box[k, 2], box[k, 3] = max(box[k, 2], x), max(box[k, 3], y)
        if value[y, x] >= min_value:
            strong[k] = True
    return area, box, strong


@_compiled
def _moments(points: Any, contrast: Any, colour: Any, label: Any, box: Any, candidate: Any) -> Any:
    """Per candidate component, the exact integer sums relative to its bounding box: m10 m01
    m20 m11 m02 of its pixels, w00 w10 w01 of its contrast, its true-colour pixels."""
    sums = np.zeros((len(box), 9), np.int64)
    for i in range(len(points)):
        k = label[i]
        if not candidate[k]:
            continue
        dx, dy = np.int64(points[i, 0]) - box[k, 0], np.int64(points[i, 1]) - box[k, 1]
        c = np.int64(contrast[i])
        s = sums[k]
        s[0] += dx
        s[1] += dy
        s[2] += dx * dx
        s[3] += dx * dy
        s[4] += dy * dy
        s[5] += c
        s[6] += c * dx
        s[7] += c * dy
        s[8] += colour[i] != 0
    return sums


@_compiled
def _label_at(points: Any, label: Any, x: int, y: int) -> int:
    """The component of pixel (x, y) among ``points`` (raster order), -1 if it is not one."""
    lo, hi = 0, len(points)
    while lo < hi:  # the first point at or after (x, y) in raster order
        mid = (lo + hi) // 2
        if points[mid, 1] < y or (points[mid, 1] == y and points[mid, 0] < x):
            lo = mid + 1
        else:
            hi = mid
    if lo < len(points) and points[lo, 0] == x and points[lo, 1] == y:
        return int(label[lo])
    return -1


@_compiled
def _axes(
    area: float, m10: float, m01: float, m20: float, m11: float, m02: float
) -> tuple[float, float]:
    """(major, minor) eigenvalues of the second central moments per pixel plus 1/12 px^2, from
    raw moments relative to the bounding box (OpenCV's central moments, then
    ``stages._moment_axes``)."""
    inv = 1.0 / area
    cx, cy = m10 * inv, m01 * inv
    a = (m20 - m10 * cx) / area + 1.0 / 12.0
    b = (m02 - m01 * cy) / area + 1.0 / 12.0
    c = (m11 - m10 * cy) / area
    mid = 0.5 * (a + b)
    half = math.sqrt(max(0.0, 0.25 * ((a - b) * (a - b)) + c * c))
    return mid + half, max(mid - half, 1e-12)


@_compiled
def spot_depths(
    depth: Any,
    millimetres: bool,
    us: Any,
    vs: Any,
    windows: tuple[int, int, int],
    range_m: tuple[float, float],
) -> Any:
    """:func:`~virtual_borders.detection.depth.spot_depth_m` at every (u, v) (NaN: no depth),
    with ``windows`` = (radius_px, max_radius_px, min_valid_px) and ``range_m`` = (min, max)
    valid depth; ``millimetres``: the depth is uint16 mm (times 0.001, as there), else metres."""
    radius_px, max_radius_px, min_valid = windows
    min_m, max_m = range_m
    h, w = depth.shape
    out = np.full(len(us), np.nan)
    buffer = np.empty((2 * max_radius_px + 1) ** 2, np.float64)
    for k in range(len(us)):
        if not (math.isfinite(us[k]) and math.isfinite(vs[k])):
            continue
        col, row = math.floor(us[k] + 0.5), math.floor(vs[k] + 0.5)
        radius = max(0, radius_px)
        while True:
            r = min(radius, max_radius_px)
            n = 0
            for y in range(max(0, row - r), min(h, row + r + 1)):
                for x in range(max(0, col - r), min(w, col + r + 1)):
                    z = np.float64(depth[y, x])
                    if millimetres:
                        z *= 0.001
                    if z >= min_m and z <= max_m:  # NaN fails both, inf the second
                        buffer[n] = z
                        n += 1
            if n >= min_valid:
                z_sorted = np.sort(buffer[:n])
                out[k] = (z_sorted[(n - 1) // 2] + z_sorted[n // 2]) / 2.0
                break
            if r >= max_radius_px:
                break
            radius = max(1, 2 * r)
    return out


@_compiled
def metric_filter(
    us: Any,
    vs: Any,
    axes_px: Any,
    zs: Any,
    intrinsics: tuple[float, float, float, float],
    floor: tuple[float, float, float, float, bool],
    limits: tuple[float, float, float, float],
) -> Any:
    """The verdicts (True: kept) of ``stages.depth_filter`` for spots at (u, v) with major axes
    ``axes_px`` and depths ``zs`` (m; NaN: none, kept), with the same floating-point operations:
    ``intrinsics`` = (fx, fy, cx, cy) of an undistorted camera, ``floor`` = the optical-to-base
    rotation's last row, the camera height (m) and whether to check the height at all,
    ``limits`` = (min_diameter_m, max_diameter_m, blur_allowance_px, max_height_m)."""
    fx, fy, cx, cy = intrinsics
    r0, r1, r2, z_m, check_height = floor
    min_d, max_d, blur, max_height = limits
    focal = math.sqrt(fx * fy)
    ok = np.ones(len(us), np.bool_)
    for k in range(len(us)):
        z = zs[k]
        if math.isnan(z):
            continue
        diameter = axes_px[k] * z / focal
        largest = max_d + blur * z / focal
        if not min_d <= diameter <= largest:
            ok[k] = False
        elif check_height:
            x, y = (us[k] - cx) / fx * z, (vs[k] - cy) / fy * z
            ok[k] = not abs(r0 * x + r1 * y + r2 * z + z_m) > max_height
    return ok
