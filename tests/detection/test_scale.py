"""Resolution independence: frames wider than ``working_width_px`` are detected on a reduced
copy and the spot mapped back (:mod:`virtual_borders.detection.scale`)."""

from __future__ import annotations

from typing import TypeVar

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from tests.detection.laser_frames import CAMERA, MOUNT, make_frame
from virtual_borders.detection import DetectorConfig, LaserSpotDetector, kinect_camera_info
from virtual_borders.detection.reference import ReferenceDetector
from virtual_borders.detection.scale import to_working, working_size
from virtual_borders.errors import ConfigError

DETECTOR = LaserSpotDetector()
SEEDS = range(12)

S = TypeVar("S", np.uint8, np.uint16, np.float32)
Depth = npt.NDArray[np.uint16] | npt.NDArray[np.float32]


def _spot_frames() -> list[int]:
    """Seeds whose frame at 640 x 480 gives a detection within 1 px of the true spot."""
    out = []
    for seed in SEEDS:
        f = make_frame(seed)
        det = DETECTOR.detect(f.bgr)
        ok = f.spot is not None and det is not None
        if ok and np.hypot(det.u - f.spot[0], det.v - f.spot[1]) <= 1.0:  # type: ignore[union-attr,index]
            out.append(seed)
    return out


def _up(img: npt.NDArray[S], k: int, interpolation: int) -> npt.NDArray[S]:
    big = cv2.resize(img, None, fx=k, fy=k, interpolation=interpolation)
    return np.asarray(big, dtype=img.dtype)


def _up_depth(depth: Depth, k: int) -> Depth:
    """``depth`` k times larger by whole pixels (what cv2.INTER_NEAREST does for integer k)."""
    return depth.repeat(k, axis=0).repeat(k, axis=1)


def test_working_size_keeps_aspect_and_small_frames() -> None:
    assert working_size(640, 480, 640) == (640, 480)
    assert working_size(320, 240, 640) == (320, 240)
    assert working_size(4000, 3000, 640) == (640, 480)
    assert working_size(1920, 1080, 640) == (640, 360)
    assert working_size(4000, 3000, None) == (4000, 3000)


def test_working_width_must_be_sane() -> None:
    with pytest.raises(ConfigError, match="working_width_px"):
        DetectorConfig(working_width_px=10)


@pytest.mark.parametrize("k", [2, 4, 6])
def test_nearest_upscaled_frames_give_the_same_spot(k: int) -> None:
    """A frame enlarged k x k (each pixel a k x k block) reduces back to itself exactly, so the
    spot is the 640 x 480 one at (u + 0.5) k - 0.5, its area k^2 times."""
    seeds = _spot_frames()
    assert len(seeds) >= 6
    for seed in seeds:
        f = make_frame(seed)
        small = DETECTOR.detect(f.bgr)
        big = DETECTOR.detect(_up(f.bgr, k, cv2.INTER_NEAREST))
        assert small is not None and big is not None
        assert big.u == pytest.approx((small.u + 0.5) * k - 0.5, abs=1e-9)
        assert big.v == pytest.approx((small.v + 0.5) * k - 0.5, abs=1e-9)
        assert big.area_px == pytest.approx(small.area_px * k * k)
        assert big.value == small.value


@pytest.mark.parametrize("k", [2, 4, 6])
def test_smoothly_upscaled_frames_find_the_spot_within_one_original_px(k: int) -> None:
    """Bilinear enlargement (not an exact inverse of the reduction): the spot found within
    one original-image pixel of its true position times k."""
    for seed in _spot_frames():
        f = make_frame(seed)
        assert f.spot is not None
        det = DETECTOR.detect(_up(f.bgr, k, cv2.INTER_LINEAR))
        assert det is not None, seed
        tu, tv = (f.spot[0] + 0.5) * k - 0.5, (f.spot[1] + 0.5) * k - 0.5
        assert np.hypot(det.u - tu, det.v - tv) <= 1.0 * k, seed


def test_working_width_none_uses_the_frame_as_it_is() -> None:
    """working_width_px=None: the 1280 px frame is searched at 1280 (the spot's area is the
    enlarged one, not the reduced one)."""
    f = make_frame(_spot_frames()[0])
    big = _up(f.bgr, 2, cv2.INTER_NEAREST)
    small = DETECTOR.detect(f.bgr)
    raw = LaserSpotDetector(DetectorConfig(working_width_px=None)).detect(big)
    assert small is not None and raw is not None
    assert raw.area_px > small.area_px


def test_depth_and_intrinsics_scale_with_the_frame() -> None:
    """With depth and intrinsics enlarged 4 x, the metric filters see what they see at 640:
    the same diameter and depth, the spot at the mapped pixel."""
    k = 4
    for seed in _spot_frames()[:4]:
        f = make_frame(seed)
        small = DETECTOR.detect(f.bgr, f.depth, CAMERA, mount=MOUNT)
        if small is None or small.depth_m is None:
            continue
        info = kinect_camera_info(640 * k, 480 * k)
        depth = _up_depth(f.depth, k)
        big = DETECTOR.detect(
            _up(f.bgr, k, cv2.INTER_NEAREST),
            depth,
            info,
            mount=MOUNT,
        )
        assert big is not None and big.depth_m is not None
        assert big.u == pytest.approx((small.u + 0.5) * k - 0.5, abs=1e-6)
        assert big.depth_m == pytest.approx(small.depth_m, rel=1e-6)
        assert big.diameter_m == pytest.approx(small.diameter_m, rel=1e-6)
        w = to_working(f.bgr.repeat(k, 0).repeat(k, 1), None, info, None, 640)
        assert w.camera_info is not None
        assert w.camera_info.fx == pytest.approx(CAMERA.fx)
        assert w.camera_info.cx == pytest.approx(CAMERA.cx)


def test_a_16_by_9_frame() -> None:
    """A 1920 x 1080 frame (3 x, rows 60..420 of the 640 x 480 one): the spot of that crop."""
    for seed in _spot_frames():
        f = make_frame(seed)
        if f.spot is None or not 100 <= f.spot[1] <= 380:
            continue
        crop = np.ascontiguousarray(f.bgr[60:420])
        small = DETECTOR.detect(crop)
        wide = _up(crop, 3, cv2.INTER_NEAREST)
        assert wide.shape[:2] == (1080, 1920)
        big = DETECTOR.detect(wide)
        assert small is not None and big is not None
        assert big.u == pytest.approx((small.u + 0.5) * 3 - 0.5, abs=1e-9)
        assert big.v == pytest.approx((small.v + 0.5) * 3 - 0.5, abs=1e-9)


def test_reference_and_fast_agree_on_a_big_frame() -> None:
    f = make_frame(_spot_frames()[0])
    big = _up(f.bgr, 4, cv2.INTER_LINEAR)
    assert LaserSpotDetector().candidates(big) == ReferenceDetector().candidates(big)


def test_debug_masks_have_the_frame_size() -> None:
    f = make_frame(_spot_frames()[0])
    big = _up(f.bgr, 3, cv2.INTER_NEAREST)
    masks = DETECTOR.debug_masks(big)
    assert all(m.shape == big.shape[:2] for m in masks.values())
    assert masks["accepted"].any()
