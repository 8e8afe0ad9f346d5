"""The pixel stages of the fast detector over a rectangle of the searched image.

The same masks as :func:`~virtual_borders.detection.stages.compute_stages`, with fewer
operations: the colour boxes are bits of one look-up table per HSV channel (a pixel's three
bit sets summed into one code, the code's verdict from a second table), not five ``inRange``
calls. Two sources compute them: :class:`RegionStages` per rectangle (V and its box mean over
the rectangle grown by half the box window, so that every pixel's mean is the one the whole
image gives) and :class:`WholeStages` once for the whole image, for frames where the
rectangles would cover most of it: V and its box mean over the image, then the colour tests
only on the locally bright pixels (from a few hundred to a fifth of the frame); rectangles
are then slices.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import DetectorConfig
from virtual_borders.detection.regions import CELL_PX, Rect

__all__ = ["RectMasks", "RegionStages", "WholeStages", "colour_codes", "value_channel"]

Mask = npt.NDArray[np.uint8]
_ROW3 = np.ones((1, 3), dtype=np.uint8)
_SUM3 = np.ones((1, 3), dtype=np.float32)
# bits of the per-channel tables: hue (in a range, in a widened range, a valid 8-bit hue),
# saturation (>= min_saturation, < core_max_saturation), V (>= min_colour_value, >= core_min)
_NARROW, _WIDE, _HUE, _SATURATED, _PALE, _COLOUR_V, _CLIPPED = (1 << k for k in range(7))


@dataclass(frozen=True, eq=False)
class RectMasks:
    """The stages over one rectangle, in its own pixels: V, contrast (V minus its local mean,
    saturated at 0), the true colour mask and the AND mask ((colour | core) & bright), the
    masks 0 / 255. From :class:`WholeStages` the colour mask is set only within the AND mask,
    which is all the blob filters read, and ``points`` holds the AND mask's pixels ((N, 2) x, y
    in raster order, as ``cv2.findNonZero`` gives them), already known there."""

    value: Mask
    contrast: Mask
    colour: Mask
    combined: Mask
    points: npt.NDArray[np.int32] | None = None

    def inside(self, rect: Rect) -> RectMasks:
        """The part within ``rect`` (in these masks' pixels)."""
        x0, y0, x1, y1 = rect
        window = np.s_[y0:y1, x0:x1]
        points = self.points
        if points is not None and (x0, y0, x1, y1) != (0, 0, *self.combined.shape[::-1]):
            xs, ys = points[:, 0], points[:, 1]
            points = points[(xs >= x0) & (xs < x1) & (ys >= y0) & (ys < y1)] - np.array(
                [x0, y0], dtype=np.int32
            )
        return RectMasks(
            self.value[window],
            self.contrast[window],
            self.colour[window],
            self.combined[window],
            points,
        )


def value_channel(bgr: npt.NDArray[np.uint8]) -> Mask:
    """V = max(B, G, R) of every pixel (equal to OpenCV's HSV V), without the HSV conversion:
    a 1 x 3 dilation of the interleaved bytes, then every third byte."""
    h, w = bgr.shape[:2]
    flat = np.ascontiguousarray(bgr).reshape(h, w * 3)
    spread = cv2.dilate(flat, _ROW3, anchor=(0, 0), borderType=cv2.BORDER_REPLICATE)
    return np.asarray(cv2.extractChannel(spread.reshape(h, w, 3), 0), dtype=np.uint8)


@functools.lru_cache(maxsize=16)
def _tables(config: DetectorConfig) -> tuple[Mask, Mask, Mask]:
    """The (1, 256, 3) per-channel bit table and the (256,) verdicts (colour OR core, colour)
    of a code, the sum (= OR: disjoint bits) of a pixel's three bit sets."""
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
    bits = np.stack([hue, sat, val], axis=-1).reshape(1, 256, 3)
    return bits, ((colour | core) * 255).astype(np.uint8), (colour * 255).astype(np.uint8)


def colour_codes(hsv: Mask, config: DetectorConfig) -> tuple[Mask, Mask]:
    """(colour OR core, colour) masks, 0 / 255, of an OpenCV 8-bit HSV image of any shape
    (..., 3): the inclusive boxes of :func:`~virtual_borders.detection.stages.colour_boxes` and
    :func:`~virtual_borders.detection.stages.core_box`, as table look-ups."""
    bits, either, colour = _tables(config)
    code = cv2.transform(cv2.LUT(hsv, bits), _SUM3)
    return np.asarray(cv2.LUT(code, either), np.uint8), np.asarray(cv2.LUT(code, colour), np.uint8)


def _box_mean(value: Mask, config: DetectorConfig) -> Mask:
    win = config.local_window_px
    return np.asarray(cv2.blur(value, (win, win), borderType=cv2.BORDER_REFLECT_101), np.uint8)


def _bright(value: Mask, mean: Mask, config: DetectorConfig) -> tuple[Mask, Mask]:
    """(contrast, locally bright mask)."""
    contrast = np.asarray(cv2.subtract(value, mean), np.uint8)
    _, bright = cv2.threshold(contrast, config.local_offset, 255, cv2.THRESH_BINARY)
    return contrast, np.asarray(bright, np.uint8)


class RegionStages:
    """The stages of any rectangle of ``image``, computed over that rectangle only."""

    def __init__(self, image: npt.NDArray[np.uint8], config: DetectorConfig) -> None:
        self.image = image
        self.config = config

    def masks(self, rect: Rect) -> RectMasks:
        """The stages of ``rect`` (image pixels), exactly as over the whole image."""
        h, w = self.image.shape[:2]
        m = self.config.local_window_px // 2
        x0, y0, x1, y1 = rect
        cx0, cy0 = max(0, x0 - m), max(0, y0 - m)
        hsv = np.asarray(
            cv2.cvtColor(self.image[cy0 : min(h, y1 + m), cx0 : min(w, x1 + m)], cv2.COLOR_BGR2HSV),
            np.uint8,
        )
        value = np.asarray(cv2.extractChannel(hsv, 2), np.uint8)
        inner = np.s_[y0 - cy0 : y1 - cy0, x0 - cx0 : x1 - cx0]
        contrast, bright = _bright(value[inner], _box_mean(value, self.config)[inner], self.config)
        either, colour = colour_codes(hsv[inner], self.config)
        combined = np.asarray(cv2.bitwise_and(either, bright), np.uint8)
        return RectMasks(value[inner], contrast, colour, combined)


class WholeStages:
    """The stages of the whole ``image``, computed once (the colour tests only on locally
    bright pixels); rectangles are slices."""

    def __init__(self, image: npt.NDArray[np.uint8], config: DetectorConfig) -> None:
        self.config = config
        value = value_channel(image)
        contrast, bright = _bright(value, _box_mean(value, config), config)
        # calloc'd: the pages that stay zero are never written
        colour = np.zeros(value.shape, np.uint8)
        combined = np.zeros(value.shape, np.uint8)
        found = np.zeros((0, 2), np.int32)  # the AND mask's pixels
        points = cv2.findNonZero(bright)
        if points is not None:
            xy = np.asarray(points, dtype=np.int32).reshape(-1, 2)
            xs, ys = xy[:, 0], xy[:, 1]
            pixels = _pixels_at(image, xs, ys).reshape(1, -1, 3)
            either, true_colour = colour_codes(
                np.asarray(cv2.cvtColor(pixels, cv2.COLOR_BGR2HSV), np.uint8), config
            )
            keep = np.flatnonzero(either.reshape(-1))
            xs, ys = xs[keep], ys[keep]
            combined[ys, xs] = 255
            colour[ys, xs] = true_colour.reshape(-1)[keep]
            found = xy[keep]
        self.whole = RectMasks(value, contrast, colour, combined, found)

    def masks(self, rect: Rect) -> RectMasks:
        """The stages of ``rect`` (image pixels)."""
        return self.whole.inside(rect)

    def seed_cells(self) -> npt.NDArray[np.bool_]:
        """The 16 x 16 cells holding a pixel of the AND mask with V >= ``min_value`` (only a
        blob holding one can pass the V threshold at its centre)."""
        h, w = self.whole.value.shape
        cells = np.zeros((-(-h // CELL_PX), -(-w // CELL_PX)), dtype=bool)
        points = self.whole.points
        assert points is not None  # always set for the whole image
        xs, ys = points[:, 0], points[:, 1]
        strong = self.whole.value[ys, xs] >= self.config.min_value
        cells[ys[strong] // CELL_PX, xs[strong] // CELL_PX] = True
        return cells


def _pixels_at(
    bgr: npt.NDArray[np.uint8], xs: npt.NDArray[np.int32], ys: npt.NDArray[np.int32]
) -> npt.NDArray[np.uint8]:
    """(N, 3) BGR pixels of ``bgr`` at (xs, ys): for a contiguous image one ``take`` of
    3-byte items (several times faster than numpy's two-index gather)."""
    if not bgr.flags.c_contiguous:
        return np.asarray(bgr[ys, xs], dtype=np.uint8)
    items = bgr.reshape(-1).view("V3")
    index = ys.astype(np.intp) * bgr.shape[1] + xs
    return np.asarray(np.take(items, index).view(np.uint8).reshape(-1, 3), dtype=np.uint8)
