"""Spots drawn as simply as anybody would draw them: a Gaussian red irradiance peak (its core
clipped to white when bright) on a plain noisy floor, and a red disc with a white centre.
They check that what was learned from the corpus does not refuse the plainest spot: the
default detector and the verified path must both find every one, within a pixel. Since
session 6 the verifier is also trained on a plain family (``tests/detection/corpus/plain.py``,
random sizes, floors and noise, other seeds), shaped while this test was being run: these
exact cases are not in it, but the test is no longer material the model never saw. Until
session 7 one case (sd 2.5 px, peak 1500, colour only) failed: a fragment of the spot's flank
3.2 px from its centre outranked the centre, because the trainer labelled every candidate
within max(3 px, 2 sd) of the spot as the spot; since then only the candidate nearest the
true centre is (``train_verifier.training_labels``)."""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from virtual_borders.detection import DetectorConfig, LaserSpotDetector, kinect_camera_info

CENTRE = (300.3, 200.6)  # (u, v) px
DEFAULT = LaserSpotDetector(DetectorConfig())
VERIFIED = LaserSpotDetector(DetectorConfig.verified())


def gaussian_spot(sigma_px: float, peak: float, floor: int = 90) -> npt.NDArray[np.uint8]:
    """A grey floor (noise sd 2) with a spot: R rises by ``peak`` x the Gaussian, G and B by a
    third of it squared (crosstalk in the core), clipped at 255."""
    rng = np.random.default_rng(round(100 * sigma_px + peak))
    img = np.full((480, 640, 3), float(floor), np.float32) + rng.normal(0.0, 2.0, (480, 640, 3))
    yy, xx = np.mgrid[0:480, 0:640]
    g = np.exp(-((xx - CENTRE[0]) ** 2 + (yy - CENTRE[1]) ** 2) / (2.0 * sigma_px**2))
    img[..., 2] += peak * g
    img[..., 1] += 0.35 * peak * g**2
    img[..., 0] += 0.3 * peak * g**2
    return np.clip(img, 0, 255).astype(np.uint8)


def disc_spot() -> npt.NDArray[np.uint8]:
    """A red disc of radius 5 px with a white centre of radius 2 px on a flat grey floor."""
    img = np.full((480, 640, 3), 90, np.uint8)
    cv2.circle(img, (300, 200), 5, (40, 30, 250), -1)
    cv2.circle(img, (300, 200), 2, (255, 255, 255), -1)
    return img


CASES = [(s, p) for s in (1.0, 1.5, 2.5, 4.0) for p in (150.0, 400.0, 1500.0)]
#: the spot's Gaussian sd on the floor (m): with depth, the floor lies where sigma_px is this
#: (FWHM 8 mm: a pointer's spot with the camera's blur), 1.8 m for 1 px to 0.46 m for 4 px
SPOT_SIGMA_M = 0.0035


@pytest.mark.parametrize("detector", [DEFAULT, VERIFIED], ids=["default", "verified"])
@pytest.mark.parametrize("with_depth", [False, True], ids=["colour", "depth"])
@pytest.mark.parametrize(("sigma_px", "peak"), CASES)
def test_a_gaussian_spot_is_found(
    detector: LaserSpotDetector, with_depth: bool, sigma_px: float, peak: float
) -> None:
    frame = gaussian_spot(sigma_px, peak)
    cam = kinect_camera_info() if with_depth else None
    depth_mm = round(1000.0 * SPOT_SIGMA_M * 525.0 / sigma_px)  # fx = 525 px
    depth = np.full((480, 640), depth_mm, np.uint16) if with_depth else None
    found = detector.detect(frame, depth, cam)
    assert found is not None
    assert abs(found.u - CENTRE[0]) <= 1.0 and abs(found.v - CENTRE[1]) <= 1.0


@pytest.mark.parametrize("detector", [DEFAULT, VERIFIED], ids=["default", "verified"])
def test_a_drawn_disc_is_found(detector: LaserSpotDetector) -> None:
    found = detector.detect(disc_spot())
    assert found is not None and (found.u, found.v) == (300.0, 200.0)


@pytest.mark.parametrize("detector", [DEFAULT, VERIFIED], ids=["default", "verified"])
def test_a_plain_floor_has_no_spot(detector: LaserSpotDetector) -> None:
    frame = gaussian_spot(2.0, 0.0)
    assert detector.detect(frame) is None
