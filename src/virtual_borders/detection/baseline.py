"""The authors' published pipeline (Sprute et al., IRC 2019), with the same OpenCV calls, as a
yardstick for speed (``benchmarks/bench_detection.py``) and for the corpus tables.

medianBlur 3; adaptiveThreshold (mean, block 15, C -15) of the grey image; dilate 5 x 5;
V >= 220 dilated 15 x 15; AND; close 15 x 15; external contours with area 60-250 px and
circularity 4 pi A / P^2 in 0.8-1.2; the centre (contour centroid) with the brightest V wins.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import numpy.typing as npt

__all__ = ["paper_detect"]

_K5 = np.ones((5, 5), np.uint8)
_K15 = np.ones((15, 15), np.uint8)


def paper_detect(bgr: npt.NDArray[np.uint8]) -> tuple[float, float] | None:
    """The spot (u, v) the published pipeline reports in a BGR frame, or None."""
    blurred = cv2.medianBlur(bgr, 3)
    grey = cv2.cvtColor(blurred, cv2.COLOR_BGR2GRAY)
    bright = cv2.adaptiveThreshold(
        grey, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY, 15, -15
    )
    bright = cv2.dilate(bright, _K5)
    value = cv2.cvtColor(blurred, cv2.COLOR_BGR2HSV)[..., 2]
    _, high = cv2.threshold(value, 219, 255, cv2.THRESH_BINARY)
    mask = cv2.bitwise_and(bright, cv2.dilate(high, _K15))
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _K15)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    best: tuple[int, float, float] | None = None
    h, w = value.shape
    for contour in contours:
        area = cv2.contourArea(contour)
        perimeter = cv2.arcLength(contour, True)
        if not 60 <= area <= 250 or perimeter <= 0:
            continue
        if not 0.8 <= 4 * math.pi * area / (perimeter * perimeter) <= 1.2:
            continue
        m = cv2.moments(contour)
        u, v = m["m10"] / m["m00"], m["m01"] / m["m00"]
        centre_v = int(value[min(h - 1, int(v + 0.5)), min(w - 1, int(u + 0.5))])
        if best is None or centre_v > best[0]:
            best = (centre_v, u, v)
    return None if best is None else (best[1], best[2])
