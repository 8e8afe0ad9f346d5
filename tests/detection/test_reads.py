"""WindowedDetector.reads: the pixels a windowed search reads (the read contract that lets the
simulator render only them; tests/sim/test_region_teaching.py proves it on whole runs)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from virtual_borders.detection import DetectorConfig, LaserSpotDetector
from virtual_borders.detection.depth import MAX_RADIUS_PX

M = MAX_RADIUS_PX


@pytest.mark.parametrize(
    ("near", "expected"),
    [
        ((320.0, 240.0), (240 - M, 160 - M, 400 + M, 320 + M)),
        ((3.0, 2.0), (-M, -M, 83 + M, 82 + M)),  # clipped window, the margin beyond the frame
        ((639.4, 479.6), (559 - M, 400 - M, 640 + M, 480 + M)),
    ],
)
def test_the_default_reads_its_window_and_the_depth_margin(
    near: tuple[float, float], expected: tuple[int, int, int, int]
) -> None:
    assert LaserSpotDetector().reads((480, 640), near) == expected


@pytest.mark.parametrize(
    "config",
    [
        DetectorConfig.verified(),
        replace(DetectorConfig(), search_window_px=None),
        replace(DetectorConfig(), peak_offset=8.0),
        replace(DetectorConfig(), keep_default_detection=True),
        replace(DetectorConfig(), red_excess_offset=20),
        replace(DetectorConfig(), working_width_px=320),
    ],
)
def test_a_detector_that_may_read_anywhere_says_so(config: DetectorConfig) -> None:
    assert LaserSpotDetector(config).reads((480, 640), (320.0, 240.0)) is None


def test_a_frame_no_wider_than_the_working_width_keeps_its_window() -> None:
    detector = LaserSpotDetector(replace(DetectorConfig(), working_width_px=640))
    assert detector.reads((480, 640), (320.0, 240.0)) == (228, 148, 412, 332)


def test_what_is_read_outside_the_window_cannot_change_the_candidates() -> None:
    """Pixels beyond ``reads`` are garbage to the detector: poison there changes nothing."""
    rng = np.random.default_rng(3)
    bgr = rng.integers(20, 60, (480, 640, 3), dtype=np.uint8)
    bgr[238:243, 318:323] = (40, 60, 255)  # a spot inside the window
    bgr[239:242, 319:322] = 255
    depth = np.full((480, 640), 1500, np.uint16)
    detector = LaserSpotDetector()
    x0, y0, x1, y1 = detector.reads((480, 640), (320.0, 240.0)) or (0, 0, 0, 0)
    poisoned, poisoned_depth = bgr.copy(), depth.copy()
    outside = np.ones((480, 640), bool)
    outside[max(y0, 0) : y1, max(x0, 0) : x1] = False
    poisoned[outside] = (255, 255, 255)
    poisoned[outside & (np.indices((480, 640)).sum(axis=0) % 24 < 6)] = (30, 30, 255)
    poisoned_depth[outside] = 0
    plain = detector.candidates(bgr, depth, near=(320.0, 240.0))
    assert plain and abs(plain[0].u - 320.0) < 1.0 and abs(plain[0].v - 240.0) < 1.0
    assert detector.candidates(poisoned, poisoned_depth, near=(320.0, 240.0)) == plain
