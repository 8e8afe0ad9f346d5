"""Blob kernels: 8-connected components of a set of pixels, and the pixel filters of
``stages.evaluate_blob`` for each component, from the pixels alone."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from virtual_borders.detection.kernels.jit import compiled
from virtual_borders.detection.kernels.pixels import rect_stages_box

__all__ = ["BLOB_FIELDS", "SPOT_FIELDS", "blob_rows", "cell_groups", "components", "region_spots"]


@compiled
def _root(parent: Any, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]  # path halving
        i = parent[i]
    return i


@compiled
def components(points: Any) -> tuple[Any, int]:
    """The 8-connected components of a set of pixels given in raster order ((N, 2) x, y):
    (component of each pixel, numbered 0.. in the order of their first pixel; count).

    The pixels are first cut into runs (consecutive pixels of a row); each run is joined to
    the runs of the row above that reach from its first column - 1 to its last + 1, found by
    one pointer that moves along that row (union-find over runs, not pixels: a dense blob has
    about one run per row)."""
    n = len(points)
    starts = _runs(points)
    m = len(starts) - 1
    parent = np.arange(m)
    row_y, row_start, above_start, above_end, j = -2, 0, 0, 0, 0
    for r in range(m):
        first, last = starts[r], starts[r + 1] - 1
        y, x0, x1 = points[first, 1], points[first, 0], points[last, 0]
        if y != row_y:
            if y == row_y + 1:
                above_start, above_end = row_start, r
            else:
                above_start = above_end = r
            row_y, row_start, j = y, r, above_start
        while j < above_end and points[starts[j + 1] - 1, 0] < x0 - 1:
            j += 1
        k = j
        while k < above_end and points[starts[k], 0] <= x1 + 1:
            a, b = _root(parent, r), _root(parent, k)
            if a != b:
                parent[max(a, b)] = min(a, b)
            k += 1
    # a root is the smallest run of its component (unions keep the smaller), its first
    run_label = np.empty(m, np.int64)
    count = 0
    for r in range(m):
        root = _root(parent, r)
        if root == r:
            run_label[r] = count
            count += 1
        else:
            run_label[r] = run_label[root]
    label = np.empty(n, np.int64)
    for r in range(m):
        label[starts[r] : starts[r + 1]] = run_label[r]
    return label, count


@compiled
def _runs(points: Any) -> Any:
    """The first pixel of each run of consecutive pixels of a row (``points`` in raster
    order), then len(points)."""
    n = len(points)
    starts = np.empty(n + 1, np.int64)
    m = 0
    for i in range(n):
        if i == 0 or points[i, 1] != points[i - 1, 1] or points[i, 0] != points[i - 1, 0] + 1:
            starts[m] = i
            m += 1
    starts[m] = n
    return starts[: m + 1]


# the columns of blob_rows' result
BLOB_FIELDS = ("passed", "u", "v", "value", "area", "circularity", "major_axis_px", "left", "top")


@compiled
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


# the columns of region_spots' result
SPOT_FIELDS = ("u", "v", "value", "area", "circularity", "major_axis_px")


@compiled
def region_spots(
    flat: Any,
    rect: tuple[int, int, int, int],
    stages: tuple[int, int, Any, Any, Any, Any],
    inner_edges: tuple[bool, bool, bool, bool],
    area_limits: tuple[float, float],
    limits: tuple[float, float, int],
    origin: tuple[int, int],
) -> tuple[Any, bool]:
    """The default path's whole work on one rectangle in one call: :func:`rect_stages_box`
    (``stages`` = win, local_offset, bits, verdicts, sdiv, hdiv), then :func:`blob_rows`. Returns
    (rows of SPOT_FIELDS of the blobs that passed, in the order of their first pixels, with
    (u, v) in the frame's pixels: the rectangle starts at ``origin`` (x, y) of the frame
    plus ``rect``'s corner; the open-ended flag of :func:`blob_rows`)."""
    win, offset, bits, verdicts, sdiv, hdiv = stages
    value, points, contrast, colour = rect_stages_box(
        flat, rect, win, offset, bits, verdicts, sdiv, hdiv
    )
    rows, open_ended = blob_rows(points, contrast, colour, value, inner_edges, area_limits, limits)
    n = 0
    for k in range(len(rows)):
        n += rows[k, 0] > 0
    out = np.empty((n, 6), np.float64)
    ox, oy = origin[0] + rect[0], origin[1] + rect[1]
    j = 0
    for k in range(len(rows)):
        if rows[k, 0] > 0:
            # integer offsets first: the same blob gives bit-identical floats from any rectangle
            out[j, 0] = rows[k, 1] + np.float64(np.int64(rows[k, 7]) + ox)
            out[j, 1] = rows[k, 2] + np.float64(np.int64(rows[k, 8]) + oy)
            out[j, 2:6] = rows[k, 3:7]
            j += 1
    return out, open_ended


@compiled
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


@compiled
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


@compiled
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


@compiled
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


@compiled
def cell_groups(cells: Any) -> Any:
    """Bounding boxes ((n, 4) left, top, right, bottom; inclusive, in cells) of the groups of
    True cells of a (H, W) grid, where a group is an 8-connected component of the grid dilated
    by 3 x 3 (so cells with up to two empty cells between them share a group)."""
    gh, gw = cells.shape
    dilated = np.zeros((gh + 2, gw + 2), np.bool_)  # framed: cell (y, x) is (y + 1, x + 1)
    for y in range(gh):
        for x in range(gw):
            if cells[y, x]:
                dilated[y : y + 3, x : x + 3] = True
    ys, xs = np.nonzero(dilated)  # raster order
    points = np.empty((len(xs), 2), np.int32)
    points[:, 0], points[:, 1] = xs, ys
    label, count = components(points)
    box = np.empty((count, 4), np.int64)
    box[:, 0:2] = 1 << 30
    box[:, 2:4] = -1
    for i in range(len(points)):
        k, x, y = label[i], points[i, 0] - 1, points[i, 1] - 1  # back to grid cells
        box[k, 0], box[k, 1] = min(box[k, 0], x + 1), min(box[k, 1], y + 1)
        box[k, 2], box[k, 3] = max(box[k, 2], x - 1), max(box[k, 3], y - 1)
    return box
