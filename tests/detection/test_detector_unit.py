"""Known answers of the laser-spot detector on small hand-made frames."""

from __future__ import annotations

from typing import Protocol

import numpy as np
import numpy.typing as npt
import pytest

from virtual_borders.detection import (
    CameraMount,
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    kinect_camera_info,
)
from virtual_borders.errors import ConfigError, DetectionError

from .laser_frames import render_spot


class Kernel(Protocol):
    """A compiled kernel, as the warm-up calls it."""

    def __call__(self, *args: object) -> object: ...


def floor(value: int = 90, seed: int = 0) -> npt.NDArray[np.uint8]:
    rng = np.random.default_rng(seed)
    img = np.full((480, 640, 3), value, np.int16) + rng.integers(-4, 5, (480, 640, 3))
    return img.astype(np.uint8)


def test_symmetric_spot_centroid_is_exact() -> None:
    img = floor()
    render_spot(img, 300.0, 200.0, 4.0, white_core=True)
    det = LaserSpotDetector().detect(img)
    assert det is not None
    assert det.u == pytest.approx(300.0, abs=0.05)
    assert det.v == pytest.approx(200.0, abs=0.05)
    assert det.value == 255
    assert 30 <= det.area_px <= 80
    assert det.circularity > 0.9
    assert det.diameter_m is None


@pytest.mark.parametrize("white_core", [True, False])
def test_white_core_and_pure_red_spots_are_found_at_sub_pixel_positions(white_core: bool) -> None:
    img = floor()
    render_spot(img, 123.3, 321.7, 3.0, white_core=white_core)
    det = LaserSpotDetector().detect(img)
    assert det is not None
    assert abs(det.u - 123.3) < 0.3 and abs(det.v - 321.7) < 0.3


def test_white_highlight_and_empty_floor_give_nothing() -> None:
    img = floor()
    assert LaserSpotDetector().detect(img) is None
    render_spot(img, 200.0, 200.0, 4.0, white_core=True, rim_bgr=(250.0, 250.0, 250.0))
    assert LaserSpotDetector().candidates(img) == []


def test_large_red_object_is_refused_by_area_and_a_dim_spot_by_the_v_threshold() -> None:
    img = floor()
    render_spot(img, 320.0, 240.0, 40.0, white_core=False)  # 80 px across: 5000 px^2
    render_spot(img, 100.0, 100.0, 3.0, white_core=False, rim_bgr=(30.0, 30.0, 180.0))
    assert LaserSpotDetector().candidates(img) == []


def test_brightest_survivor_wins_and_candidates_are_ordered() -> None:
    img = floor()
    render_spot(img, 100.0, 100.0, 3.0, white_core=False, rim_bgr=(40.0, 30.0, 232.0))
    render_spot(img, 500.0, 400.0, 3.0, white_core=True)
    found = LaserSpotDetector().candidates(img)
    assert [round(d.u) for d in found] == [500, 100]
    assert found[0].value == 255 and found[1].value < 255


def test_search_window_sees_only_around_near() -> None:
    img = floor()
    render_spot(img, 100.0, 100.0, 3.0, white_core=True)
    render_spot(img, 500.0, 400.0, 3.0, white_core=True)
    det = LaserSpotDetector().detect(img, near=(110.0, 95.0))
    assert det is not None and round(det.u) == 100
    assert LaserSpotDetector().detect(img, near=(320.0, 240.0)) is None
    no_window = LaserSpotDetector(DetectorConfig(search_window_px=None))
    assert len(no_window.candidates(img, near=(320.0, 240.0))) == 2


def test_green_pointer_by_configuration_alone() -> None:
    img = floor()
    render_spot(img, 200.0, 150.0, 3.0, white_core=True, rim_bgr=(60.0, 250.0, 90.0))
    render_spot(img, 400.0, 300.0, 3.0, white_core=True)  # red
    green = LaserSpotDetector(DetectorConfig.for_colour("green")).candidates(img)
    red = LaserSpotDetector(DetectorConfig.red()).candidates(img)
    assert [round(d.u) for d in green] == [200]
    assert [round(d.u) for d in red] == [400]
    assert DetectorConfig.green() == DetectorConfig.for_colour("GREEN")


def test_metric_size_filter_with_depth() -> None:
    info = kinect_camera_info()
    img = floor()
    render_spot(img, 300.0, 200.0, 8.0, white_core=True)  # its blob is 17.5 px across
    depth_near = np.full((480, 640), 0.6, np.float32)  # 17.5 px * 0.6 m / 525 px = 20 mm
    depth_far = np.full((480, 640), 3000, np.uint16)  # 3 m: 10 cm, not a laser spot
    det = LaserSpotDetector().detect(img, depth_near, info)
    assert det is not None and det.diameter_m == pytest.approx(0.020, abs=0.002)
    assert det.depth_m == pytest.approx(0.6)
    assert LaserSpotDetector().detect(img, depth_far, info) is None
    holes = np.zeros((480, 640), np.uint16)  # no depth at all: pixel filters only
    assert LaserSpotDetector().detect(img, holes, info) is not None


def test_floor_height_filter_with_mount() -> None:
    info = kinect_camera_info()
    mount = CameraMount(z_m=0.5, pitch_rad=0.0)  # looking straight ahead, 0.5 m up
    img = floor()
    render_spot(img, 319.5, 239.5, 3.0, white_core=True)  # on the optical axis
    depth = np.full((480, 640), 1.0, np.float32)  # 1 m ahead, 0.5 m above the floor
    detector = LaserSpotDetector()
    assert detector.detect(img, depth, info) is not None
    assert detector.detect(img, depth, info, mount=mount) is None
    tilted = CameraMount(z_m=0.5, pitch_rad=np.arctan2(0.5, 1.0))  # the axis meets the floor
    assert detector.detect(img, depth * np.float32(np.hypot(1.0, 0.5)), info, mount=tilted)


def test_spot_across_region_edges_and_image_corner() -> None:
    img = floor()
    render_spot(img, 0.0, 0.0, 5.0, white_core=True)  # a quarter spot in the corner
    render_spot(img, 47.5, 300.5, 12.0, white_core=False)  # spans several 16 px cells
    fast, ref = LaserSpotDetector(), ReferenceDetector()
    assert fast.candidates(img) == ref.candidates(img)
    assert any(abs(d.u - 47.5) < 0.3 for d in fast.candidates(img))


def test_debug_masks_are_the_stages() -> None:
    img = floor()
    render_spot(img, 300.0, 200.0, 4.0, white_core=True)
    masks = LaserSpotDetector().debug_masks(img)
    assert list(masks) == ["colour", "bright", "combined", "accepted"]
    for mask in masks.values():
        assert mask.shape == (480, 640) and mask.dtype == np.uint8
    assert masks["accepted"][200, 300] == 255 and masks["accepted"][10, 10] == 0
    assert np.all(masks["combined"] == (masks["colour"] & masks["bright"]))
    window = LaserSpotDetector().debug_masks(img, near=(300.0, 200.0))
    assert window["combined"].shape == (160, 160)


def sunlit_red_spot(u0: float = 321.3, v0: float = 200.6) -> npt.NDArray[np.uint8]:
    """A white floor in the sun (every channel near clipping) with a red spot on it: the spot
    raises no channel (R is clipped already) but takes G and B down, so V has no contrast."""
    img = floor(250).astype(np.float64)
    yy, xx = np.mgrid[0:480, 0:640]
    dip = 110.0 * np.exp(-((xx - u0) ** 2 + (yy - v0) ** 2) / (2 * 2.0**2))
    img[..., 0] -= dip
    img[..., 1] -= dip
    img[..., 2] = 255.0
    return np.clip(img, 0, 255).astype(np.uint8)


def test_the_red_path_proposes_a_red_spot_without_local_contrast() -> None:
    img = sunlit_red_spot()
    assert LaserSpotDetector().candidates(img) == []  # not locally bright: the paper's mask
    config = DetectorConfig(red_excess_offset=20)
    found = LaserSpotDetector(config).candidates(img)
    assert found == ReferenceDetector(config).candidates(img)
    assert len(found) == 1
    assert found[0].u == pytest.approx(321.3, abs=0.3) and found[0].v == pytest.approx(
        200.6, abs=0.3
    )
    masks = LaserSpotDetector(config).debug_masks(img)
    assert list(masks) == ["colour", "bright", "combined", "red", "accepted"]
    assert masks["red"][201, 321] == 255 and masks["accepted"][201, 321] == 255
    assert not masks["combined"][201, 321] and not masks["accepted"][10, 10]


def test_the_grey_test_proposes_a_clipped_spot_on_a_sun_patch() -> None:
    img = floor(200)
    img[..., 2] = 255  # a warm sun patch: red clipped everywhere
    yy, xx = np.mgrid[0:480, 0:640]
    lift = 60.0 * np.exp(-((xx - 200.0) ** 2 + (yy - 300.0) ** 2) / (2 * 2.5**2))
    img[..., :2] = np.clip(img[..., :2] + lift[..., None], 0, 255).astype(np.uint8)  # blooming
    red_only = DetectorConfig(red_excess_offset=20, min_colour_fraction=0.0)  # a white blob
    assert LaserSpotDetector().candidates(img) == []
    assert LaserSpotDetector(red_only).candidates(img) == []  # V and the red excess: no rise
    config = DetectorConfig(red_excess_offset=20, grey_offset=20, min_colour_fraction=0.0)
    found = LaserSpotDetector(config).candidates(img)
    assert found == ReferenceDetector(config).candidates(img)
    assert len(found) == 1
    assert found[0].u == pytest.approx(200.0, abs=0.3) and found[0].v == pytest.approx(
        300.0, abs=0.3
    )


def test_max_candidates_keeps_the_first_of_the_ranking() -> None:
    img = floor()
    for k, red in enumerate((250.0, 240.0, 230.0, 220.0)):
        render_spot(img, 100.0 + 120 * k, 240.0, 3.0, white_core=False, rim_bgr=(40.0, 30.0, red))
    every = LaserSpotDetector().candidates(img)
    assert [round(d.u) for d in every] == [100, 220, 340, 460]
    capped = DetectorConfig(max_candidates=2)
    assert LaserSpotDetector(capped).candidates(img) == every[:2]
    assert ReferenceDetector(capped).candidates(img) == every[:2]


def test_bad_frames_are_refused() -> None:
    detector = LaserSpotDetector()
    with pytest.raises(DetectionError):
        detector.detect(np.zeros((480, 640), np.uint8))
    with pytest.raises(DetectionError):
        detector.detect(np.zeros((480, 640, 3), np.float32))
    img = floor()
    with pytest.raises(DetectionError, match="depth"):
        detector.detect(img, np.zeros((240, 320), np.uint16))
    with pytest.raises(DetectionError, match="uint16"):
        detector.detect(img, np.zeros((480, 640), np.int32))
    with pytest.raises(DetectionError, match="camera info"):
        detector.detect(img, None, kinect_camera_info(320, 240))
    with pytest.raises(DetectionError):
        detector.detect(img, near=(float("nan"), 3.0))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"hue_ranges": ()},
        {"hue_ranges": ((10, 5),)},
        {"hue_ranges": ((0, 200),)},
        {"local_window_px": 40},
        {"min_area_px": 0.0},
        {"min_area_px": 10.0, "max_area_px": 5.0},
        {"min_circularity": 1.5},
        {"min_value": 300},
        {"min_diameter_m": 0.03},
        {"search_window_px": 2},
        {"max_height_m": -1.0},
        {"min_colour_fraction": 2.0},
        {"red_excess_offset": 256},
        {"red_excess_offset": -1},
        {"max_candidates": 0},
        {"grey_offset": 300},
    ],
)
def test_bad_config_is_refused(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        DetectorConfig(**kwargs)  # type: ignore[arg-type]


def test_unknown_colour_is_refused() -> None:
    with pytest.raises(ConfigError, match="purple"):
        DetectorConfig.for_colour("purple")


def test_warm_up_runs_every_kernel_for_both_depth_types(monkeypatch: pytest.MonkeyPatch) -> None:
    from virtual_borders.detection import kernels

    called: dict[str, list[str]] = {}
    names = (
        "frame_spots",
        "leaf_values",
        "region_spots",
        "value_and_cells",
        "blob_rows",
        "spot_depths",
        "depth_rows",
    )
    for name in names:
        kernel = getattr(kernels, name)

        def recording(*args: object, _name: str = name, _kernel: Kernel = kernel) -> object:
            called.setdefault(_name, []).append(str(np.asarray(args[0]).dtype))
            return _kernel(*args)

        monkeypatch.setattr(kernels, name, recording)
    LaserSpotDetector().warm_up()
    assert set(called) == set(names)
    assert set(called["spot_depths"]) == set(called["depth_rows"]) == {"uint16", "float32"}


def test_the_direct_path_of_candidates_is_the_general_one() -> None:
    # LaserSpotDetector.candidates skips the window, working copy, merge and verifier steps
    # when none of them changes anything: the same lists as the general path
    from virtual_borders.detection.base import WindowedDetector

    from .laser_frames import CAMERA, MOUNT, clutter_frame, make_frame

    for config in (DetectorConfig(), DetectorConfig(max_candidates=2)):
        detector = LaserSpotDetector(config)
        found = 0
        for frame in [make_frame(seed) for seed in range(10_000, 10_012)] + [clutter_frame(0)]:
            for args in ((frame.bgr,), (frame.bgr, frame.depth, CAMERA)):
                direct = detector.candidates(*args, mount=MOUNT)
                general = WindowedDetector.candidates(detector, *args, mount=MOUNT)
                assert direct == general
                found += len(direct)
        assert found > 10
    with pytest.raises(DetectionError):  # the input checks stay
        LaserSpotDetector().candidates(np.zeros((4, 4), np.uint8))
