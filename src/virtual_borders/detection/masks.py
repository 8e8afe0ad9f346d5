"""The pixel stages of the fast detector over a rectangle of the searched image.

The same masks as :func:`~virtual_borders.detection.stages.compute_stages`, with fewer
operations: V comes from the pass that found the hot cells; the box mean of V is OpenCV's
(over the rectangle grown by half the box window, so that every pixel's mean is the one the
whole image gives); then one compiled pass (:func:`~.kernels.rect_stages`) tests contrast,
converts only the locally bright pixels to HSV (OpenCV's integer arithmetic) and tests their
colour with one look-up table per HSV channel (a pixel's three bit sets summed into one code,
the code's verdict from a second table), not five ``inRange`` calls. The AND mask comes out as
its pixels, all that the blob stages read.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.detection import kernels
from virtual_borders.detection.config import DetectorConfig
from virtual_borders.detection.regions import Rect
from virtual_borders.detection.stages import box_mean

__all__ = ["RectMasks", "colour_tables", "rect_masks"]

Mask = npt.NDArray[np.uint8]
# bits of the per-channel tables: hue (in a range, in a widened range, a valid 8-bit hue),
# saturation (>= min_saturation, < core_max_saturation), V (>= min_colour_value, >= core_min)
_NARROW, _WIDE, _HUE, _SATURATED, _PALE, _COLOUR_V, _CLIPPED = (1 << k for k in range(7))


@dataclass(frozen=True, eq=False)
class RectMasks:
    """The stages over one rectangle, in its own pixels: V, and the AND mask ((colour | core)
    & bright) as its pixels (``points``, (N, 2) x, y in raster order, as ``cv2.findNonZero``
    gives them) with each pixel's contrast (V minus its local mean) and true-colour verdict
    (0 / 255): all that the blob filters read."""

    value: Mask
    points: npt.NDArray[np.int32]
    contrast: Mask
    colour: Mask
    red: RectMasks | None = None  # the red path's pixels (its contrast: the red excess's)


@functools.lru_cache(maxsize=16)
def colour_tables(config: DetectorConfig) -> tuple[Mask, Mask]:
    """The (3, 256) per-channel bits (hue, saturation, V) and the (2, 256) verdicts (colour
    OR core, colour; 0 / 255) of a code, the sum (= OR: disjoint bits) of a pixel's bits."""
    hue, sat, val = (np.zeros(256, np.uint8) for _ in range(3))
    m = config.clipped_hue_margin
    for low, high in config.hue_ranges:
        hue[low : high + 1] |= _NARROW
        if m > 0:  # the clipped boxes: each range widened, for V >= core_min_value
            hue[max(0, low - m) : min(179, high + m) + 1] |= _WIDE
    hue[:180] |= _HUE
    sat[config.min_saturation :] |= _SATURATED
    sat[: config.core_max_saturation] |= _PALE
    val[config.min_colour_value :] |= _COLOUR_V
    val[config.core_min_value :] |= _CLIPPED
    code = np.arange(256)
    colour = ((code & _SATURATED) != 0) & (
        ((code & _NARROW) != 0) & ((code & _COLOUR_V) != 0)
        | ((code & _WIDE) != 0) & ((code & _CLIPPED) != 0)
    )
    core = (code & (_HUE | _PALE | _CLIPPED)) == (_HUE | _PALE | _CLIPPED)
    verdicts = np.stack([colour | core, colour]).astype(np.uint8) * np.uint8(255)
    return np.stack([hue, sat, val]), verdicts


def rect_masks(
    image: npt.NDArray[np.uint8], value: Mask, rect: Rect, config: DetectorConfig
) -> RectMasks:
    """The stages of ``rect`` (pixels of ``image``, C-contiguous BGR whose V is ``value``),
    computed over that rectangle only, exactly as over the whole image."""
    h, w = value.shape
    m = config.local_window_px // 2
    x0, y0, x1, y1 = rect
    cx0, cy0 = max(0, x0 - m), max(0, y0 - m)
    win = config.local_window_px
    crop = np.s_[cy0 : min(h, y1 + m), cx0 : min(w, x1 + m)]
    mean = box_mean(value[crop], win)
    bits, verdicts = colour_tables(config)
    if config.red_path:
        return _with_red_path(image, value, mean, (cx0, cy0), rect, config=config)
    points, contrast, colour = kernels.rect_stages(
        image.reshape(h, w * 3),
        value,
        mean,
        (cx0, cy0),
        rect,
        int(config.local_offset),
        bits,
        verdicts,
        kernels.SDIV,
        kernels.HDIV,
    )
    return RectMasks(value[y0:y1, x0:x1], points, contrast, colour)


def _with_red_path(
    image: npt.NDArray[np.uint8],
    value: Mask,
    mean: Mask,
    origin: tuple[int, int],
    rect: Rect,
    *,
    config: DetectorConfig,
) -> RectMasks:
    """:func:`rect_masks` with the red path (``config.red_path``)."""
    h, w = value.shape
    cx0, cy0 = origin
    x0, y0, x1, y1 = rect
    win = config.local_window_px
    flat = image.reshape(h, w * 3)
    red, grey = kernels.red_and_grey(flat, (cx0, cy0, cx0 + mean.shape[1], cy0 + mean.shape[0]))
    red_mean = box_mean(red, win) if config.red_excess_offset is not None else mean
    grey_mean = box_mean(grey, win) if config.grey_offset is not None else mean
    bits, verdicts = colour_tables(config)
    offsets = (
        int(config.local_offset),
        -1 if config.red_excess_offset is None else int(config.red_excess_offset),
        -1 if config.grey_offset is None else int(config.grey_offset),
    )
    points, contrast, colour, red_points, red_contrast, red_colour = kernels.rect_stages_red(
        flat,
        value,
        (mean, red_mean, grey_mean),
        origin,
        rect,
        offsets,
        bits,
        verdicts,
        kernels.SDIV,
        kernels.HDIV,
    )
    inner = value[y0:y1, x0:x1]
    red_path = RectMasks(inner, red_points, red_contrast, red_colour)
    return RectMasks(inner, points, contrast, colour, red_path)
