"""The straightforward detector: every stage over the whole frame (or the whole search window).

It is the yardstick of the fast :class:`~virtual_borders.detection.LaserSpotDetector`: tests
check that both give the same detections and ``benchmarks/bench_detection.py`` measures the
speed-up. It is also what ``debug_masks`` shows.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.base import WindowedDetector, check_frame, search_window
from virtual_borders.detection.config import DetectorConfig, SpotDetection
from virtual_borders.detection.peaks import reference_peak_candidates
from virtual_borders.detection.stages import (
    Geometry,
    StageMasks,
    compute_stages,
    evaluate_blob,
)

# WindowedDetector, check_frame and search_window live in .base (imported here for old callers)
__all__ = [
    "ReferenceDetector",
    "WindowedDetector",
    "check_frame",
    "search_window",
    "whole_frame_candidates",
]


def whole_frame_candidates(
    bgr: npt.NDArray[np.uint8],
    crop_x: int,
    crop_y: int,
    config: DetectorConfig,
    geometry: Geometry,
) -> tuple[StageMasks, list[SpotDetection]]:
    """All stages over ``bgr`` (which starts at (crop_x, crop_y) of the frame); unranked.

    Straightforward: every blob within the area limits goes through every filter.
    """
    stages = compute_stages(bgr, config)
    found = _mask_candidates(stages.combined, stages, (crop_x, crop_y), config, geometry)
    if config.red_path:  # the red path: its own blobs, weighted by its contrast
        red = replace(stages, contrast=stages.red_contrast)
        found += _mask_candidates(stages.red, red, (crop_x, crop_y), config, geometry)
    return stages, found


def _mask_candidates(
    mask: npt.NDArray[np.uint8],
    stages: StageMasks,
    crop_xy: tuple[int, int],
    config: DetectorConfig,
    geometry: Geometry,
) -> list[SpotDetection]:
    """The blobs of ``mask`` that pass the blob filters, in label order."""
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    areas = stats[:, cv2.CC_STAT_AREA]
    ok = (areas >= config.min_area_px) & (areas <= config.max_area_px)
    ok[0] = False
    found: list[SpotDetection] = []
    for label in np.flatnonzero(ok):
        x, y, w, h = (int(s) for s in stats[label, :4])
        blob = (labels[y : y + h, x : x + w] == label).astype(np.uint8)
        det = evaluate_blob(blob, stages, (x, y), crop_xy, config=config, geometry=geometry)
        if det is not None:
            found.append(det)
    return found


class ReferenceDetector(WindowedDetector):
    """Same interface and results as the fast detector, with every stage on every pixel."""

    def _find(
        self, image: npt.NDArray[np.uint8], ox: int, oy: int, geometry: Geometry
    ) -> list[SpotDetection]:
        _, found = whole_frame_candidates(image, ox, oy, self.config, geometry)
        return found

    def _peaks(
        self,
        image: npt.NDArray[np.uint8],
        origin: tuple[int, int],
        config: DetectorConfig,
        geometry: Geometry,
    ) -> list[SpotDetection]:
        """The peak proposal in numpy and OpenCV alone (``reference_peak_candidates``), so
        that comparing the fast detector with this one checks the compiled proposal too."""
        return reference_peak_candidates(image, origin, config, geometry)
