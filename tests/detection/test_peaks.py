"""The peak proposal of the verified path (detection/peaks.py): known answers on scripted
frames (a flat floor proposes nothing; 1-2 px spots are proposed where they are), the ring
contrast's arithmetic, the merge order, and both detectors giving the same candidates."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.detection import laser_frames as lf
from virtual_borders.detection import (
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    SpotDetection,
)
from virtual_borders.detection.kernels.peaks import pairwise_sum
from virtual_borders.detection.peaks import (
    BLOB,
    PAPER,
    PEAK,
    Proposals,
    merged,
    peak_candidates,
    peak_contrast,
    reference_peak_candidates,
)
from virtual_borders.detection.stages import Geometry
from virtual_borders.errors import ConfigError

CONFIG = DetectorConfig(peak_offset=8.0)


def _floor(level: int = 90, size: tuple[int, int] = (60, 80)) -> npt.NDArray[np.uint8]:
    return np.full((*size, 3), level, np.uint8)


def test_a_flat_floor_proposes_nothing() -> None:
    assert peak_candidates(_floor(), (0, 0), CONFIG, Geometry()) == []
    noisy = _floor().astype(np.int16) + np.random.default_rng(1).integers(-3, 4, (60, 80, 3))
    assert peak_candidates(noisy.astype(np.uint8), (0, 0), CONFIG, Geometry()) == []


def test_the_ring_contrast_of_one_bright_pixel() -> None:
    img = np.full((21, 21), 40, np.uint8)
    img[10, 10] = 130
    contrast, ring = peak_contrast(img, 2, 5)
    # 3 x 3 mean 40 + 90 / 9 = 50; the ring (between the 5 x 5 and 11 x 11 boxes) is all 40
    assert (int(contrast[10, 10]), int(ring[10, 10])) == (10, 40)
    assert int(contrast[10, 13]) == 0  # the pixel lies in this one's ring: a dip, saturated
    assert int(contrast[0, 0]) == 0


def test_a_one_pixel_red_spot_is_proposed_at_its_pixel() -> None:
    img = _floor()
    img[31, 47] = (90, 90, 200)  # R rises 110, the red excess 110: 12.2 in the 3 x 3 mean
    found = peak_candidates(img, (100, 200), CONFIG, Geometry())
    assert len(found) == 1
    assert (found[0].u, found[0].v) == pytest.approx((147.0, 231.0))
    assert found[0].value == 200 and found[0].area_px == 1.0


def test_a_two_by_two_spot_is_centred_between_its_pixels() -> None:
    img = _floor()
    img[20:22, 30:32] = (80, 80, 160)
    (spot,) = peak_candidates(img, (0, 0), CONFIG, Geometry())
    assert (spot.u, spot.v) == pytest.approx((30.5, 20.5))
    assert spot.area_px == 4.0 and spot.circularity == pytest.approx(1.0)


def test_a_faint_spot_below_the_offset_and_the_limit_on_peaks() -> None:
    img = _floor()
    img[30, 40] = (90, 90, 150)  # 60 / 9 = 6.7 < 8
    assert peak_candidates(img, (0, 0), CONFIG, Geometry()) == []
    for k in range(4):
        img[10 + 12 * k, 10] = (90, 90, 250 - 10 * k)
    strongest = peak_candidates(
        img, (0, 0), DetectorConfig(peak_offset=8.0, max_peaks=2), Geometry()
    )
    assert [round(d.v) for d in strongest] == [10, 22]


def test_ranked_by_texture_a_faint_spot_on_a_plain_floor_beats_a_carpets_grains() -> None:
    img = _floor(size=(60, 120))
    rng = np.random.default_rng(4)
    carpet = img[:, :60].astype(np.int16) + rng.integers(-25, 26, (60, 60, 1))
    img[:, :60] = np.clip(carpet, 0, 255).astype(np.uint8)  # grey grains: V and R rise
    img[30, 90] = (90, 90, 200)  # a 1 px spot on the plain half: 110 / 9 = 12.2 in R and V
    by_rise = peak_candidates(img, (0, 0), DetectorConfig(peak_offset=8.0, max_peaks=1), Geometry())
    assert by_rise and by_rise[0].u < 60  # the carpet's strongest grain
    config = DetectorConfig(peak_offset=8.0, max_peaks=1, peak_texture_px=10)
    (spot,) = peak_candidates(img, (0, 0), config, Geometry())
    assert (spot.u, spot.v) == pytest.approx((90.0, 30.0))
    assert reference_peak_candidates(img, (0, 0), config, Geometry()) == [spot]


def test_a_peak_off_the_floor_plane_is_refused_with_depth() -> None:
    depth = lf.floor_depth_m().copy()
    img = np.full((lf.H, lf.W, 3), 90, np.uint8)
    img[300:302, 320:322] = (90, 90, 220)  # 2 x 2 px: 1 px at 1 m is below min_diameter_m
    img[200:202, 200:202] = (90, 90, 220)
    depth[190:210, 190:210] *= 0.8  # a device 20 % nearer than the floor
    found = peak_candidates(img, (0, 0), CONFIG, Geometry(depth, lf.CAMERA, lf.MOUNT))
    assert [(d.u, d.v) for d in found] == [(320.5, 300.5)]
    assert found[0].depth_m == pytest.approx(float(depth[300, 320]), rel=0.01)


def _det(u: float, v: float) -> SpotDetection:
    return SpotDetection(u, v, 250, 9.0, 0.9)


def test_merge_puts_the_paper_first_alternates_and_drops_duplicates() -> None:
    paper = [_det(10.0, 10.0)]
    blobs = [_det(12.0, 11.0), _det(50.0, 50.0), _det(80.0, 80.0)]
    peaks = [_det(50.5, 49.0), _det(30.0, 30.0)]
    found, sources = merged(Proposals(blobs, peaks, paper), None)
    # queue: paper, blob 0 (the paper's spot: dropped), peak 0, blob 1 (peak 0's), peak 1, blob 2
    assert [(d.u, d.v) for d in found] == [(10.0, 10.0), (50.5, 49.0), (30.0, 30.0), (80.0, 80.0)]
    assert sources == [PAPER, PEAK, PEAK, BLOB]
    assert merged(Proposals(blobs, peaks, paper), 2)[1] == [PAPER, PEAK]


def test_peak_knobs_are_checked() -> None:
    with pytest.raises(ConfigError, match="peak_offset"):
        DetectorConfig(peak_offset=300.0)
    with pytest.raises(ConfigError, match="peak_inner_px"):
        DetectorConfig(peak_inner_px=5, peak_outer_px=5)
    with pytest.raises(ConfigError, match="max_peaks"):
        DetectorConfig(max_peaks=0)
    with pytest.raises(ConfigError, match="peak_texture_px"):
        DetectorConfig(peak_texture_px=0)
    with pytest.raises(ConfigError, match="learned_peak_rank needs peak_texture_px"):
        DetectorConfig(learned_peak_rank=True)


@pytest.mark.parametrize("learned", [False, True])
def test_both_detectors_propose_the_same_candidates_with_peaks(learned: bool) -> None:
    # the proposals, whatever the model
    config = DetectorConfig.verified(verify=False, learned_peak_rank=learned)
    for seed in (3, 11):
        frame = lf.make_frame(seed)
        args = (frame.bgr, frame.depth, lf.CAMERA)
        fast = LaserSpotDetector(config).candidates(*args, mount=lf.MOUNT)
        ref = ReferenceDetector(config).candidates(*args, mount=lf.MOUNT)
        assert fast == ref


# -- the compiled proposal against the reference (numpy and OpenCV) ---------------------------


def _same_peaks(
    bgr: npt.NDArray[np.uint8],
    config: DetectorConfig,
    geometry: Geometry,
    origin: tuple[int, int] = (0, 0),
) -> int:
    """Asserts both implementations propose the same list (every float bit for bit: the
    dataclasses compare their fields with ==, and no field is NaN); returns its length."""
    fast = peak_candidates(bgr, origin, config, geometry)
    ref = reference_peak_candidates(bgr, origin, config, geometry)
    assert fast == ref
    return len(ref)


@pytest.mark.parametrize("learned", [False, True])
def test_compiled_peaks_are_the_reference_on_generated_frames(learned: bool) -> None:
    config = DetectorConfig.verified(learned_peak_rank=learned)
    proposed = 0
    for seed in (*range(10_000, 10_012), *range(0, 60, 7)):
        frame = lf.make_frame(seed)
        proposed += _same_peaks(frame.bgr, config, Geometry(frame.depth, lf.CAMERA, lf.MOUNT))
        proposed += _same_peaks(frame.bgr, config, Geometry())  # no depth: no metric filter
    frame = lf.clutter_frame(1)
    proposed += _same_peaks(frame.bgr, config, Geometry(frame.depth, lf.CAMERA, lf.MOUNT))
    assert proposed > 200  # the frames do propose: the comparison is not of empty lists


@pytest.mark.parametrize("learned", [False, True])
def test_compiled_peaks_are_the_reference_on_corpus_and_plain_frames(learned: bool) -> None:
    from tests.detection.corpus.generate import TUNING_SEEDS, make_frame
    from tests.detection.corpus.plain import PLAIN_SEEDS, make_plain_frame

    config = DetectorConfig.verified(learned_peak_rank=learned)
    proposed = 0
    for frame in [make_frame(TUNING_SEEDS[i]) for i in range(0, 400, 50)] + [
        make_plain_frame(PLAIN_SEEDS[i]) for i in range(0, 40, 5)
    ]:
        geometry = Geometry(frame.depth, frame.camera, frame.mount)
        proposed += _same_peaks(frame.bgr, config, geometry)
    assert proposed > 50


@pytest.mark.slow  # building the scenes' renderers takes most of a minute
def test_compiled_peaks_are_the_reference_on_simulator_frames() -> None:
    from virtual_borders.frames import Pose2D
    from virtual_borders.sim import RgbdRenderer, load_scenario

    config = DetectorConfig.verified()
    rng = np.random.default_rng(0)
    proposed = 0
    for name in ("lab-10", "carpet"):
        renderer = RgbdRenderer(load_scenario(name))
        pose = renderer.world.scenario.start_poses[0]
        for k in range(3):
            ahead = Pose2D(pose.x, pose.y, pose.yaw + 0.3 * k)
            spot = (pose.x + math.cos(ahead.yaw), pose.y + math.sin(ahead.yaw))
            bgr, depth = renderer.render(ahead, spot if k < 2 else None, rng)
            proposed += _same_peaks(bgr, config, Geometry(depth, renderer.info, renderer.mount))
    assert proposed > 0


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.integers(3, 40), st.integers(3, 40)),
    st.integers(0, 2**32 - 1),
    st.sampled_from([0.0, 3.0, 8.0, 8.5, 40.0, 254.0, 255.0]),
    st.sampled_from([(1, 2), (2, 5), (1, 6)]),
    st.tuples(st.booleans(), st.sampled_from([None, 1, 10, "learned"])),
)
def test_compiled_peaks_are_the_reference_on_small_random_images(
    size: tuple[int, int],
    seed: int,
    offset: float,
    boxes: tuple[int, int],
    levels_texture: tuple[bool, int | str | None],
) -> None:
    levels, rank = levels_texture  # the peaks ranked by how they stand out, or learned
    texture = 10 if rank == "learned" else rank
    assert texture is None or isinstance(texture, int)
    # few grey levels make plateaus: ties of contrast and of value in a 5 x 5 box, the
    # maxima's hardest case; images smaller than the boxes mirror more than once
    h, w = size
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
    if levels:
        img = (img // 128 * 120).astype(np.uint8)
    config = DetectorConfig(
        peak_offset=offset,
        peak_inner_px=boxes[0],
        peak_outer_px=boxes[1],
        max_peaks=3,
        peak_texture_px=texture,
        learned_peak_rank=rank == "learned",
    )
    _same_peaks(img, config, Geometry(), origin=(7, 11))


@pytest.mark.parametrize(("texture", "learned"), [(None, False), (10, False), (10, True)])
def test_compiled_peaks_are_the_reference_in_search_windows(
    texture: int | None, learned: bool
) -> None:
    # the limit on each channel's peaks binds
    config = DetectorConfig.verified(
        max_peaks=40, peak_texture_px=texture, learned_peak_rank=learned
    )
    frame = lf.make_frame(10_004)
    geometry = Geometry(frame.depth, lf.CAMERA, lf.MOUNT)
    for x0, y0, x1, y1 in ((0, 0, 97, 61), (301, 203, 640, 480), (100, 50, 103, 53)):
        window = frame.bgr[y0:y1, x0:x1]  # a view, as the detector passes it
        _same_peaks(window, config, geometry, origin=(x0, y0))


def test_pairwise_sum_is_numpys_sum() -> None:
    rng = np.random.default_rng(5)
    for n in range(1, 26):
        for _ in range(20):
            values = rng.standard_normal(n) * 10.0 ** rng.integers(-3, 4, n)
            assert pairwise_sum(values, n) == float(values.sum())
