"""The peak proposal of the verified path: small local maxima that the blob masks miss.

The blob stages propose a spot only when a box-mean threshold (V, red excess or grey level
above its 41 px mean) cuts a blob out of it and the blob passes the blob filters. What that
misses (issue 19, the corpus' tuning seeds): 1-2 px far spots, spots whose core is off-hue and
below the clipping level, spots merged with a bright neighbour into one large blob, and faint
spots on bright floors. A laser spot is, whatever its size, a peak: brighter at its centre
than in a ring a few pixels around it, in red excess R - max(G, B), in R and in V. This
proposal measures exactly that at the 1-2 px scale, for every pixel of the searched image:

    contrast = mean over the 3 x 3 box - mean over the ring between the
               ``2 peak_inner_px + 1`` and the ``2 peak_outer_px + 1`` boxes

for each of the three channels, and proposes every pixel whose contrast in one channel is a
local maximum (over the 5 x 5 box) above ``peak_offset``, the strongest ``max_peaks`` of them
(by that contrast, after suppressing a weaker peak within 3 px of a stronger one). With
``peak_texture_px`` set (the verified path, session 9) a peak's strength is instead how far its
contrast stands out of the contrasts around it: (contrast - their mean) / (their standard
deviation + 1 DN) over the (2 ``peak_texture_px`` + 1) box, in its channel (:func:`standing`):
on a textured floor thousands of grains rise by as much as a faint spot, which then ranked in
the hundreds; on the validation fifth the share of spot frames with a candidate at the spot
rose from 0.798 to 0.825 at about the same number of candidates. With
``learned_peak_rank`` (opt-in, tried in session 10) the strength is the logit of a small
learned score over cues at the peak (:mod:`.peak_rank`; 0.848 there, but no gain end to end). Each
proposal's centre is the centroid of the channel's rise above the ring over the 5 x 5 box
around it, its area the pixels of that box above half the peak's rise, and with depth it
passes the same metric filters as a blob (diameter, height above the floor plane). It is
meant for the verifier to judge: on a textured floor most peaks are texture.

All of it is OpenCV over the whole searched image (no per-region tricks), so the fast
detector and the reference give the same proposals: both call :func:`peak_candidates` on the
same pixels.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.depth import spot_depth_m
from virtual_borders.detection.peak_rank import Learned, learned_ranking, peak_features
from virtual_borders.detection.stages import Geometry, depth_filter

__all__ = [
    "BLOB",
    "NMS_PX",
    "PAPER",
    "PEAK",
    "Proposals",
    "merged",
    "peak_candidates",
    "peak_contrast",
    "reference_peak_candidates",
    "standing",
]

#: a peak within this many pixels (Chebyshev) of a stronger one is the same spot
NMS_PX = 3
_CENTROID_HALF_PX = 2  # the centroid and area are measured over a 5 x 5 box
_BOX_5 = np.ones((5, 5), np.uint8)  # the box of a local maximum
#: where a candidate came from (the verifier's ``source`` cue)
BLOB, PEAK, PAPER = 0, 1, 2


@dataclass(frozen=True, eq=False)
class Proposals:
    """The candidates of one searched window, by proposal: the blob stages' (brightest
    first), the peaks (strongest first) and the paper pipeline's own detection (0 or 1)."""

    blobs: list[SpotDetection]
    peaks: list[SpotDetection]
    paper: list[SpotDetection]


def merged(proposals: Proposals, limit: int | None) -> tuple[list[SpotDetection], list[int]]:
    """One candidate list and each one's source (:data:`BLOB`, :data:`PEAK`, :data:`PAPER`):
    the paper's detection first, then blobs and peaks alternately, each in its own order; a
    candidate within NMS_PX (both axes) of one already listed is the same spot and left out;
    at most ``limit`` (None: all)."""
    pairs = itertools.zip_longest(proposals.blobs, proposals.peaks)
    queue = [(d, PAPER) for d in proposals.paper]
    for blob, peak in pairs:
        queue += [(d, s) for d, s in ((blob, BLOB), (peak, PEAK)) if d is not None]
    found: list[SpotDetection] = []
    sources: list[int] = []
    cells: dict[tuple[int, int], list[SpotDetection]] = {}  # listed ones, by NMS_PX cell
    for det, source in queue:
        if limit is not None and len(found) >= limit:
            break
        cu, cv = math.floor(det.u / NMS_PX), math.floor(det.v / NMS_PX)
        near = (
            o for du in (-1, 0, 1) for dv in (-1, 0, 1) for o in cells.get((cu + du, cv + dv), ())
        )
        if any(abs(det.u - o.u) <= NMS_PX and abs(det.v - o.v) <= NMS_PX for o in near):
            continue
        cells.setdefault((cu, cv), []).append(det)
        found.append(det)
        sources.append(source)
    return found, sources


def _box_mean(img: npt.NDArray[np.uint8], half: int) -> npt.NDArray[np.uint8]:
    side = 2 * half + 1
    return cast(
        npt.NDArray[np.uint8],
        cv2.blur(img, (side, side), borderType=cv2.BORDER_REFLECT_101),
    )


def peak_contrast(
    channels: npt.NDArray[np.uint8], inner_px: int, outer_px: int
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    """(contrast, ring mean) of a uint8 image (any number of channels, each on its own): its
    3 x 3 box mean minus the mean over the ring between the (2 inner + 1) and (2 outer + 1)
    boxes (saturated at 0), and that ring mean; uint8 throughout (each box mean rounded, as
    OpenCV's ``blur`` gives it: the ring is within 1 DN of the exact mean), mirrored at the
    image's edges."""
    n_in, n_out = (2 * inner_px + 1) ** 2, (2 * outer_px + 1) ** 2
    n_ring = float(n_out - n_in)
    ring = cv2.addWeighted(
        _box_mean(channels, outer_px),
        n_out / n_ring,
        _box_mean(channels, inner_px),
        -n_in / n_ring,
        0.0,
    )
    contrast = cv2.subtract(_box_mean(channels, 1), ring)
    return cast(npt.NDArray[np.uint8], contrast), cast(npt.NDArray[np.uint8], ring)


def _channels(bgr: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """(H, W, 3) uint8: red excess R - max(G, B) (saturated at 0), R and V = max(B, G, R)."""
    b, g, r = cv2.split(bgr)
    gb = cv2.max(g, b)
    return cast(npt.NDArray[np.uint8], cv2.merge([cv2.subtract(r, gb), r, cv2.max(gb, r)]))


#: (mean, standard deviation) of the contrast around each pixel, per channel (float32)
Texture = tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]
_Index = npt.NDArray[np.int32] | npt.NDArray[np.int64]
_TEXTURE_FLOOR_DN = 1.0  # added to the standard deviation: a flat floor has none


def standing(contrast: npt.NDArray[np.uint8], half_px: int | None) -> Texture | None:
    """The mean and standard deviation (float32, the shape of ``contrast``: (H, W, C)) of
    the contrast over the (2 ``half_px`` + 1) box around each pixel, per channel, mirrored at
    the edges; None when ``half_px`` is None (peaks ranked by their contrast alone)."""
    if half_px is None:
        return None
    side = 2 * half_px + 1
    c = contrast.astype(np.float32)
    mean = np.asarray(cv2.blur(c, (side, side), borderType=cv2.BORDER_REFLECT_101), np.float32)
    square = np.asarray(
        cv2.blur(c * c, (side, side), borderType=cv2.BORDER_REFLECT_101), np.float32
    )
    sd = np.sqrt(np.maximum(square - mean * mean, np.float32(0.0)))
    return mean.reshape(contrast.shape), sd.reshape(contrast.shape)


def _top(
    rows: _Index,
    cols: _Index,
    strength: _Index,
    k: int,
    *,
    limit: int,
    texture: Texture | None,
    learned: Learned | None = None,
) -> list[tuple[float, int, int, int]]:
    """(strength, row, column, channel) of channel ``k``'s peaks (``strength``: the integer
    keys contrast << 8 | value, in row-major order), the ``limit`` strongest; with
    ``texture`` the strength is how far the contrast stands out of its surround's
    (:func:`standing`); with ``learned`` it is the learned ranking's logit
    (:mod:`.peak_rank`). What both detectors do with the same arrays."""
    if learned is not None:
        maps, ranker = learned
        score = ranker.scores(peak_features(maps, rows, cols, k))
    elif texture is None:
        score = strength / 256.0  # exact: the same order as the integer keys
    else:
        mean, sd = texture
        score = (strength / 256.0 - mean[rows, cols, k].astype(np.float64)) / (
            sd[rows, cols, k].astype(np.float64) + _TEXTURE_FLOOR_DN
        )
    if len(score) > limit:
        top = np.argpartition(-score, limit - 1)[:limit]
        rows, cols, score = rows[top], cols[top], score[top]
    return list(zip(score.tolist(), rows.tolist(), cols.tolist(), [k] * len(rows), strict=True))


def _maxima(
    contrast: npt.NDArray[np.uint8],
    channels: npt.NDArray[np.uint8],
    offset: float,
    limit: int,
    texture: Texture | None = None,
    *,
    learned: Learned | None = None,
) -> list[tuple[float, int, int, int]]:
    """(contrast, row, column, channel) of the 5 x 5 local maxima above ``offset`` in each
    channel of the (H, W, C) ``contrast``, at most the ``limit`` strongest of each channel.
    On a plateau of equal contrast (the 3 x 3 mean is flat around a 1 px spot) the pixel
    brightest in the channel itself is the maximum."""
    key = (contrast.astype(np.uint16) << np.uint16(8)) | channels
    dilated = cv2.dilate(key, np.ones((5, 5), np.uint8), borderType=cv2.BORDER_REPLICATE)
    key = key.reshape(dilated.shape)
    out: list[tuple[float, int, int, int]] = []
    for k in range(key.shape[2]):
        c = key[:, :, k]
        rows, cols = np.nonzero((c >= dilated[:, :, k]) & ((c >> np.uint16(8)) > offset))
        strength = c[rows, cols].astype(np.int32)
        out += _top(rows, cols, strength, k, limit=limit, texture=texture, learned=learned)
    return out


def _strongest(
    peaks: list[tuple[float, int, int, int]], limit: int
) -> list[tuple[float, int, int, int]]:
    """Strongest first (ties: upper-left, then by channel); a peak within NMS_PX of a
    stronger one is dropped; at most ``limit``."""
    kept: list[tuple[float, int, int, int]] = []
    for peak in sorted(peaks, key=lambda p: (-p[0], p[1], p[2], p[3])):
        _, row, col, _ = peak
        if all(max(abs(row - r), abs(col - c)) > NMS_PX for _, r, c, _ in kept):
            kept.append(peak)
            if len(kept) >= limit:
                break
    return kept


def _describe(
    channel: npt.NDArray[np.uint8], ring: float, row: int, col: int, value: npt.NDArray[np.uint8]
) -> tuple[SpotDetection, float] | None:
    """The proposal at a peak: centroid of the rise above ``ring`` over the 5 x 5 box, V
    there, the box's pixels above half the peak's rise (area, circularity from their
    moments), and its major axis (px) for the metric filter."""
    h, w = channel.shape
    k = _CENTROID_HALF_PX
    y0, y1, x0, x1 = max(0, row - k), min(h, row + k + 1), max(0, col - k), min(w, col + k + 1)
    rise = np.maximum(channel[y0:y1, x0:x1].astype(np.float32) - np.float32(ring), np.float32(0.0))
    total = float(rise.sum())
    if total <= 0.0:
        return None
    yy, xx = np.mgrid[y0:y1, x0:x1]
    cu, cv = float((rise * xx).sum()) / total, float((rise * yy).sum()) / total
    above = rise >= np.float32(0.5) * rise.max()
    area = float(above.sum())
    du, dv = xx[above] - cu, yy[above] - cv
    a = float((du * du).mean()) + 1.0 / 12.0
    b = float((dv * dv).mean()) + 1.0 / 12.0
    c = float((du * dv).mean())
    half = math.sqrt(max(0.0, 0.25 * (a - b) ** 2 + c * c))
    major, minor = 0.5 * (a + b) + half, max(0.5 * (a + b) - half, 1e-12)
    det = SpotDetection(
        cu,
        cv,
        int(value[math.floor(cv + 0.5), math.floor(cu + 0.5)]),
        area,
        math.sqrt(minor / major),
    )
    return det, 4.0 * math.sqrt(major)


def peak_candidates(
    bgr: npt.NDArray[np.uint8],
    origin: tuple[int, int],
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """The peak proposals of ``bgr`` (an image of its own, starting at ``origin`` (x, y) of
    the frame whose pixels the results and ``geometry.depth`` use), strongest first; [] when
    ``config.peak_offset`` is None. The local maxima and each proposal's description are
    compiled (:mod:`.kernels.peaks`); the results are those of
    :func:`reference_peak_candidates`, bit for bit (a test compares them)."""
    from virtual_borders.detection.kernels.peaks import describe_peak, peak_maxima

    if config.peak_offset is None or bgr.shape[0] < 3 or bgr.shape[1] < 3:
        return []
    if config.peak_offset >= 255:  # no contrast (uint8) is above it: no peak
        return []
    channels = _channels(bgr)
    contrast, rings = peak_contrast(channels, config.peak_inner_px, config.peak_outer_px)
    rings = rings.reshape(channels.shape)
    found_rows, starts = peak_maxima(
        channels.shape, *_peak_hits(contrast, channels, config.peak_offset)
    )
    limit = 4 * config.max_peaks
    texture = standing(contrast, config.peak_texture_px)
    learned = learned_ranking(config.learned_peak_rank, channels, contrast, rings, texture)
    peaks: list[tuple[float, int, int, int]] = []
    for k in range(channels.shape[2]):
        rows, cols, strength = found_rows[starts[k] : starts[k + 1]].T
        # the same arrays as _maxima's: the same picks among ties
        peaks += _top(rows, cols, strength, k, limit=limit, texture=texture, learned=learned)
    value = channels[:, :, 2]
    found: list[SpotDetection] = []
    axes: list[float] = []
    for _, row, col, k in _strongest(peaks, config.max_peaks):
        got = describe_peak(channels[:, :, k], int(rings[row, col, k]), row, col, value)
        if len(got) == 0:
            continue
        cu, cv, v, area, circularity, axis_px = got.tolist()
        found.append(SpotDetection(cu + origin[0], cv + origin[1], int(v), area, circularity))
        axes.append(axis_px)
    if not found or geometry.depth is None or geometry.camera_info is None:
        return found
    # the metric filters of all of them in one compiled call: what _metric does to each
    # (the blobs' own depth filter, checked against the reference's per-blob one)
    return depth_filtered(found, axes, config, geometry)


def _peak_hits(
    contrast: npt.NDArray[np.uint8], channels: npt.NDArray[np.uint8], offset: float
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint64], npt.NDArray[np.uint16]]:
    """The peaks of :func:`_maxima`, as :func:`.kernels.peaks.peak_maxima` reads them: the
    flat (H W C) mask (nonzero at a peak), its first bytes as uint64 words, and the keys
    (H, W C) uint16. The same test as there, in OpenCV's SIMD passes over the frame: the key
    contrast << 8 | value is made by interleaving the two bytes (little-endian uint16), a peak
    has its key equal to the 5 x 5 dilation's (``>=``, BORDER_REPLICATE, per channel) and a
    contrast above ``offset`` (integer contrasts: > floor(offset))."""
    h = contrast.shape[0]
    flat, values = contrast.reshape(h, -1), channels.reshape(h, -1)
    merged = cast(npt.NDArray[np.uint8], cv2.merge([values, flat]))
    keys: npt.NDArray[np.uint16] = merged.view("<u2").reshape(channels.shape)  # low: value
    top = cv2.dilate(keys, _BOX_5, borderType=cv2.BORDER_REPLICATE).reshape(h, -1)
    keys = keys.reshape(h, -1)
    above = cv2.threshold(flat, math.floor(offset), 255, cv2.THRESH_BINARY)[1]
    hits = cv2.bitwise_and(cv2.compare(keys, top, cv2.CMP_GE), above)
    mask = cast(npt.NDArray[np.uint8], hits).reshape(-1)
    return mask, mask[: len(mask) // 8 * 8].view(np.uint64), keys


def reference_peak_candidates(
    bgr: npt.NDArray[np.uint8],
    origin: tuple[int, int],
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """:func:`peak_candidates` in numpy and OpenCV alone (the readable specification the
    compiled one is checked against)."""
    if config.peak_offset is None or bgr.shape[0] < 3 or bgr.shape[1] < 3:
        return []
    channels = _channels(bgr)
    contrast, rings = peak_contrast(channels, config.peak_inner_px, config.peak_outer_px)
    rings = rings.reshape(channels.shape)
    texture = standing(contrast, config.peak_texture_px)
    learned = learned_ranking(config.learned_peak_rank, channels, contrast, rings, texture)
    limit = 4 * config.max_peaks
    peaks = _maxima(contrast, channels, config.peak_offset, limit, texture, learned=learned)
    value = channels[:, :, 2]
    found: list[SpotDetection] = []
    for _, row, col, k in _strongest(peaks, config.max_peaks):
        described = _describe(channels[:, :, k], float(rings[row, col, k]), row, col, value)
        if described is None:
            continue
        local, axis_px = described
        det = SpotDetection(
            local.u + origin[0],
            local.v + origin[1],
            local.value,
            local.area_px,
            local.circularity,
        )
        kept = _metric(det, axis_px, config, geometry)
        if kept is not None:
            found.append(kept)
    return found


def depth_filtered(
    found: list[SpotDetection], axes: list[float], config: DetectorConfig, geometry: Geometry
) -> list[SpotDetection]:
    """:func:`_metric` of each of ``found`` (with its major axis in ``axes``), in order."""
    from virtual_borders.detection.blobs import depth_filter_all

    u = np.array([d.u for d in found], np.float64)
    v = np.array([d.v for d in found], np.float64)
    return depth_filter_all(
        found, u, v, np.array(axes, np.float64), config=config, geometry=geometry
    )


def _metric(
    det: SpotDetection, axis_px: float, config: DetectorConfig, geometry: Geometry
) -> SpotDetection | None:
    if geometry.depth is None or geometry.camera_info is None:
        return det
    z = spot_depth_m(geometry.depth, det.u, det.v)
    return depth_filter(det, axis_px, config, geometry, z)
