"""The fast detector's shortcuts against the straightforward stages they replace.

Every shortcut (V and hot cells in one pass, regions that grow, the whole-frame path for bright
frames, the colour look-up tables, the compiled HSV conversion, labelling, blob and depth
filters) must give exactly what the reference gives: generated frames with spots, blobs and
textures at random places (image edges included) and random configurations, compared
candidate by candidate (floats bit for bit), and each compiled kernel against the OpenCV or
numpy code it replaces.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from virtual_borders.detection import (
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    kernels,
    spot_depth_m,
)
from virtual_borders.detection.blobs import fast_params
from virtual_borders.detection.masks import colour_tables, rect_masks
from virtual_borders.detection.regions import (
    Rect,
    area_px,
    grown,
    seed_regions,
    value_and_hot_cells,
)
from virtual_borders.detection.stages import colour_masks, compute_stages
from virtual_borders.detection.verify import FEATURES, Verifier, default_verifier

from .laser_frames import CAMERA, MOUNT, clutter_frame, make_frame, render_spot

RED, GREEN = (30.0, 40.0, 250.0), (40.0, 250.0, 60.0)
DIM_RED = (20.0, 25.0, 170.0)  # below min_value: with a white core, the blob outgrows its cells
RIMS = (RED, RED, GREEN, DIM_RED)


@st.composite
def frames(draw: st.DrawFn) -> tuple[npt.NDArray[np.uint8], DetectorConfig]:
    """A small frame (textured floor, spots of any size and colour, some at the edges) and a
    configuration (pointer colour, clipped-hue margin, core, box window, dense threshold)."""
    h, w = draw(st.integers(24, 160)), draw(st.integers(24, 200))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    base = draw(st.integers(40, 235))
    img = np.clip(base + rng.normal(0, draw(st.integers(0, 25)), (h, w, 3)), 0, 255)
    frame = img.astype(np.uint8)
    for _ in range(draw(st.integers(0, 8))):
        render_spot(
            frame,
            float(rng.uniform(-3, w + 3)),
            float(rng.uniform(-3, h + 3)),
            float(rng.uniform(0.6, 16.0)),
            white_core=bool(rng.random() < 0.5),
            rim_bgr=RIMS[int(rng.integers(0, len(RIMS)))],
            aspect=float(rng.uniform(0.3, 1.0)),
            angle=float(rng.uniform(0, np.pi)),
        )
    config = DetectorConfig(
        hue_ranges=draw(st.sampled_from([((0, 8), (168, 179)), ((45, 85),), ((0, 179),)])),
        clipped_hue_margin=draw(st.sampled_from([0, 3, 12])),
        core_max_saturation=draw(st.sampled_from([0, 110, 255])),
        local_window_px=draw(st.sampled_from([3, 9, 41])),
        min_value=draw(st.sampled_from([120, 215])),
        max_area_px=draw(st.sampled_from([30.0, 900.0])),
        full_frame_fraction=draw(st.sampled_from([0.01, 0.5, 1.0])),
        red_excess_offset=draw(st.sampled_from([None, None, 0, 20])),
        grey_offset=draw(st.sampled_from([None, 0, 20])),
    )
    return frame, config


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames())
def test_fast_detector_equals_the_reference_on_random_frames(
    case: tuple[npt.NDArray[np.uint8], DetectorConfig],
) -> None:
    frame, config = case
    expected = ReferenceDetector(config).candidates(frame)
    assert LaserSpotDetector(config).candidates(frame) == expected


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames(), st.floats(-20, 220), st.floats(-20, 180))
def test_fast_detector_equals_the_reference_in_a_search_window(
    case: tuple[npt.NDArray[np.uint8], DetectorConfig], u: float, v: float
) -> None:
    frame, config = case
    expected = ReferenceDetector(config).candidates(frame, near=(u, v))
    assert LaserSpotDetector(config).candidates(frame, near=(u, v)) == expected


@pytest.mark.parametrize(
    "config",
    [
        DetectorConfig(),
        DetectorConfig.green(),
        DetectorConfig(clipped_hue_margin=0, core_max_saturation=0),
        DetectorConfig(hue_ranges=((0, 179),), min_saturation=0, min_colour_value=0),
        DetectorConfig(core_min_value=0, core_max_saturation=255, clipped_hue_margin=30),
    ],
)
def test_colour_tables_equal_the_hsv_boxes_on_every_boundary(config: DetectorConfig) -> None:
    # every hue with saturation and V on and around each threshold, plus random pixels
    levels = np.unique(
        np.clip(
            np.array(
                [0, 1, 254, 255]
                + [
                    t + d
                    for t in (
                        config.min_saturation,
                        config.core_max_saturation,
                        config.min_colour_value,
                        config.core_min_value,
                    )
                    for d in (-1, 0, 1)
                ]
            ),
            0,
            255,
        )
    )
    hue, sat, val = np.meshgrid(np.arange(180), levels, levels, indexing="ij")
    grid = np.stack([hue, sat, val], axis=-1).reshape(1, -1, 3)
    rng = np.random.default_rng(7)
    noise = rng.integers(0, 256, (1, 20_000, 3))
    noise[..., 0] %= 180
    hsv = np.concatenate([grid, noise], axis=1).astype(np.uint8)
    bits, verdicts = colour_tables(config)  # as the compiled colour test reads them
    code = bits[0, hsv[..., 0]] + bits[1, hsv[..., 1]] + bits[2, hsv[..., 2]]
    either, colour = verdicts[0, code], verdicts[1, code]
    want_colour, want_core = colour_masks(hsv, config)
    assert np.array_equal(colour, want_colour)
    assert np.array_equal(either, want_colour | want_core)


def test_value_is_the_hsv_v() -> None:
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    assert np.array_equal(value_and_hot_cells(img, 215)[0], hsv[..., 2])
    assert np.array_equal(value_and_hot_cells(img[5:30, 7:40], 215)[0], hsv[5:30, 7:40, 2])


def test_compiled_hsv_is_opencvs_for_every_colour() -> None:
    code = np.arange(1 << 24, dtype=np.uint32)
    bgr = np.stack([code >> 16, (code >> 8) & 255, code & 255], axis=-1).astype(np.uint8)
    want = cv2.cvtColor(bgr.reshape(4096, 4096, 3), cv2.COLOR_BGR2HSV).reshape(-1, 3)
    assert np.array_equal(kernels.bgr_to_hsv(bgr, kernels.SDIV, kernels.HDIV), want)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames(), st.data())
def test_rectangle_stages_are_the_whole_frame_stages_within_it(
    case: tuple[npt.NDArray[np.uint8], DetectorConfig], data: st.DataObject
) -> None:
    frame, config = case
    h, w = frame.shape[:2]
    x0, x1 = sorted(data.draw(st.lists(st.integers(0, w), min_size=2, max_size=2, unique=True)))
    y0, y1 = sorted(data.draw(st.lists(st.integers(0, h), min_size=2, max_size=2, unique=True)))
    _assert_rect_stages(frame, config, (x0, y0, x1, y1))


def test_rectangle_stages_when_half_the_pixels_are_spot_like() -> None:
    # a bright red / dark checkerboard: every other pixel is in the AND mask, far more than the
    # kernel's first guess of a sixteenth, so its buffers must grow
    frame = np.full((64, 96, 3), 30, np.uint8)
    frame[(np.indices((64, 96)).sum(axis=0) % 2) == 0] = (20, 20, 250)
    _assert_rect_stages(frame, DetectorConfig(), (0, 0, 96, 64))
    _assert_rect_stages(frame, DetectorConfig(), (5, 7, 60, 40))


def _assert_rect_stages(frame: npt.NDArray[np.uint8], config: DetectorConfig, rect: Rect) -> None:
    x0, y0, x1, y1 = rect
    value, _ = value_and_hot_cells(frame, config.min_value)
    masks = rect_masks(frame, value, rect, config)
    want = compute_stages(frame, config)
    inner = np.s_[y0:y1, x0:x1]
    found = cv2.findNonZero(want.combined[inner])
    points = np.zeros((0, 2), np.int32) if found is None else found.reshape(-1, 2)
    assert np.array_equal(masks.points, points)  # the AND mask, in raster order
    xs, ys = points[:, 0], points[:, 1]
    assert np.array_equal(masks.contrast, want.contrast[inner][ys, xs])
    assert np.array_equal(masks.colour, want.colour[inner][ys, xs])
    assert np.array_equal(masks.value, want.value[inner])


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 40), st.integers(1, 60), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_compiled_labelling_is_opencvs(h: int, w: int, density: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    mask = ((rng.random((h, w)) < density) * 255).astype(np.uint8)
    found = cv2.findNonZero(mask)
    points = np.zeros((0, 2), np.int32) if found is None else found.reshape(-1, 2)
    label, count = kernels.components(np.ascontiguousarray(points, dtype=np.int32))
    n, want = cv2.connectedComponents(mask, connectivity=8)
    assert count == n - 1
    # the same partition: OpenCV's labels and ours map one to one
    pairs = set(zip(want[points[:, 1], points[:, 0]].tolist(), label.tolist(), strict=True))
    assert len(pairs) == count


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from([np.uint16, np.float32, np.float64]),
    st.integers(1, 40),
    st.integers(1, 40),
    st.floats(0.0, 1.0),
    st.integers(0, 2**32 - 1),
)
def test_compiled_spot_depths_are_spot_depth_m(
    dtype: type, h: int, w: int, holes: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    if dtype is np.uint16:
        depth = rng.integers(0, 12_000, (h, w)).astype(np.uint16)
        depth[rng.random((h, w)) < holes] = 0
    else:
        depth = rng.uniform(-1.0, 12.0, (h, w)).astype(dtype)
        depth[rng.random((h, w)) < holes] = np.nan
        depth[rng.random((h, w)) < 0.05] = np.inf
    us, vs = rng.uniform(-20, w + 20, 6), rng.uniform(-20, h + 20, 6)
    us[0] = np.nan
    got = kernels.spot_depths(depth, dtype is np.uint16, us, vs, (3, 12, 3), (0.1, 10.0))
    for k in range(6):
        want = spot_depth_m(depth, float(us[k]), float(vs[k]))
        assert (want is None and np.isnan(got[k])) or want == got[k]


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 30), st.integers(1, 40), st.floats(0.0, 0.3), st.integers(0, 2**32 - 1))
def test_cell_groups_are_opencvs_components_of_the_dilated_grid(
    h: int, w: int, density: float, seed: int
) -> None:
    cells = np.random.default_rng(seed).random((h, w)) < density
    framed = np.zeros((h + 2, w + 2), np.uint8)
    framed[1:-1, 1:-1] = cells
    dilated = cv2.dilate(framed, np.ones((3, 3), np.uint8))
    n, _, stats, _ = cv2.connectedComponentsWithStats(dilated, connectivity=8)
    # OpenCV's dilated boxes (framed cells), shrunk by the dilation: the hot cells' boxes
    want = sorted((x, y, x + bw - 3, y + bh - 3) for x, y, bw, bh, _ in stats[1:n].tolist())
    assert sorted(map(tuple, kernels.cell_groups(cells).tolist())) == want


def test_hot_cells_and_their_regions() -> None:
    img = np.zeros((50, 70, 3), np.uint8)
    img[0, 0, 2] = 215  # cell (0, 0): the top-left pixel's red byte
    img[49, 69, 0] = 230  # cell (3, 4): the bottom-right pixel's blue byte (partial cells)
    img[20, 40, 1] = 214  # below the threshold
    cells = value_and_hot_cells(img, 215)[1]
    assert cells.shape == (4, 5)
    assert sorted(zip(*np.nonzero(cells), strict=True)) == [(0, 0), (3, 4)]
    # each group padded by 8 px and clipped to the image
    assert sorted(seed_regions(cells, 50, 70)) == [(0, 0, 24, 24), (56, 40, 70, 50)]
    # cells one cell apart share a region
    img[49, 69, 0] = 0
    img[0, 35, 2] = 255  # cell (0, 2)
    assert seed_regions(value_and_hot_cells(img, 215)[1], 50, 70) == [(0, 0, 56, 24)]


def test_a_blob_beyond_its_hot_cells_grows_its_region(monkeypatch: pytest.MonkeyPatch) -> None:
    # a dim red disc (V 180 < min_value 215, about 16 px in radius) around a small white core
    # that lies in one 16 x 16 cell: the disc reaches past the 8 px pad of that cell's region
    img = np.full((200, 260, 3), 30, np.uint8)
    render_spot(img, 120.0, 88.0, 15.4, white_core=False, rim_bgr=(20.0, 25.0, 180.0))
    render_spot(img, 120.0, 88.0, 3.0, white_core=True, rim_bgr=(255.0, 255.0, 255.0))
    calls: list[Rect] = []

    def counted(rect: Rect, w: int, h: int) -> Rect:
        calls.append(rect)
        return grown(rect, w, h)

    monkeypatch.setattr("virtual_borders.detection.detector.grown", counted)
    found = LaserSpotDetector().candidates(img)
    assert calls, "the region never grew"
    assert found == ReferenceDetector().candidates(img)
    assert len(found) == 1 and found[0].area_px > 650
    assert abs(found[0].u - 120.0) < 0.5 and abs(found[0].v - 88.0) < 0.5


def test_compiled_red_excess_and_grey_level_are_the_stages() -> None:
    from virtual_borders.detection.stages import grey_level, red_excess

    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    img[0, :3] = [[0, 0, 255], [255, 255, 255], [255, 0, 0]]  # the extremes
    red, grey = kernels.red_and_grey(img.reshape(37, 53 * 3), (4, 2, 50, 30))
    assert np.array_equal(red, red_excess(img)[2:30, 4:50])
    assert np.array_equal(grey, grey_level(img)[2:30, 4:50])
    whole_red, whole_grey = kernels.red_and_grey(img.reshape(37, 53 * 3), (0, 0, 53, 37))
    assert np.array_equal(whole_red, red_excess(img)) and np.array_equal(
        whole_grey, grey_level(img)
    )


def _seed_cells_by_the_stages(
    frame: npt.NDArray[np.uint8], config: DetectorConfig
) -> npt.NDArray[np.bool_]:
    """The cells (16 x 16) holding a pixel with V >= min_value in the colour or core mask."""
    stages = compute_stages(frame, config)
    seed = (stages.value >= config.min_value) & ((stages.colour | stages.core) > 0)
    h, w = seed.shape
    gh, gw = -(-h // 16), -(-w // 16)
    padded = np.zeros((gh * 16, gw * 16), np.bool_)
    padded[:h, :w] = seed
    return np.asarray(padded.reshape(gh, 16, gw, 16).any(axis=(1, 3)), dtype=np.bool_)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames())
def test_seed_cells_are_the_cells_of_bright_colour_or_core_pixels(
    case: tuple[npt.NDArray[np.uint8], DetectorConfig],
) -> None:
    frame, config = case
    h, w = frame.shape[:2]
    params = fast_params(config)
    cells, count = kernels.seed_cells(
        frame.reshape(h, w * 3), w, 16, params.seed_limits, params.seed_tables
    )
    assert np.array_equal(cells, _seed_cells_by_the_stages(frame, config))
    assert count == cells.sum()


def test_seed_cells_on_every_colour_near_the_thresholds() -> None:
    # one pixel per cell, each of the colours whose V and V - min lie around the limits
    config = DetectorConfig()
    levels = [0, 1, 40, 41, 42, 43, 120, 214, 215, 216, 249, 250, 251, 254, 255]
    colours = [(b, g, r) for b in levels for g in levels for r in levels]
    side = int(np.ceil(np.sqrt(len(colours))))
    frame = np.zeros((16 * side, 16 * side, 3), np.uint8)
    for k, colour in enumerate(colours):
        frame[16 * (k // side) + k % 7, 16 * (k % side) + k % 5] = colour
    params = fast_params(config)
    h, w = frame.shape[:2]
    cells, count = kernels.seed_cells(
        frame.reshape(h, w * 3), w, 16, params.seed_limits, params.seed_tables
    )
    assert np.array_equal(cells, _seed_cells_by_the_stages(frame, config))
    assert count == cells.sum()
    assert 0 < cells.sum() < len(colours)


def test_seed_limits_are_implied_by_opencvs_saturation() -> None:
    # every (V, V - min) with V >= min_value and a saturation >= min_saturation passes the
    # kernels' necessary test V - min >= the third limit
    v = np.arange(256)[:, None]
    d = np.arange(256)[None, :]
    sat = (d * kernels.SDIV[v] + (1 << (kernels.HSV_SHIFT - 1))) >> kernels.HSV_SHIFT
    for min_value in (1, 100, 200, 215, 255):
        for min_saturation in (0, 1, 2, 50, 51, 128, 255):
            least = kernels.seed_limits(min_value, 250, min_saturation)[2]
            kept = (v >= min_value) & (d <= v) & (sat >= min_saturation)
            assert not (kept & (d < least)).any()


@pytest.mark.parametrize("win", [1, 3, 9, 41, 101])
def test_box_mean_rounding_is_cv2_blur_for_every_sum(win: int) -> None:
    # rect_stages_box rounds sum / win^2 through a float: equal to cv2.blur's rounding
    # (an exact integer round half up, with no sum half-way for an odd window) for every sum
    area = win * win
    sums = np.arange(0, 255 * area + 1, dtype=np.int64)
    assert np.array_equal((sums * (1.0 / area) + 0.5).astype(np.int64), (sums + area // 2) // area)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames(), st.data())
def test_box_stages_of_a_rectangle_are_the_whole_frame_stages_within_it(
    case: tuple[npt.NDArray[np.uint8], DetectorConfig], data: st.DataObject
) -> None:
    frame, config = case
    h, w = frame.shape[:2]
    x0, x1 = sorted(data.draw(st.lists(st.integers(0, w), min_size=2, max_size=2, unique=True)))
    y0, y1 = sorted(data.draw(st.lists(st.integers(0, h), min_size=2, max_size=2, unique=True)))
    _assert_box_stages(frame, config, (x0, y0, x1, y1))


@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (5, 1), (3, 3), (20, 2), (64, 96)])
def test_box_stages_on_tiny_frames_mirror_as_opencv(shape: tuple[int, int]) -> None:
    # frames narrower than the box: the margin mirrors more than once (BORDER_REFLECT_101)
    rng = np.random.default_rng(shape[0] * 100 + shape[1])
    frame = rng.integers(0, 256, (*shape, 3), dtype=np.uint8)
    frame[rng.random(shape) < 0.3] = (20, 20, 250)
    for config in (DetectorConfig(), DetectorConfig(local_window_px=9, local_offset=5)):
        _assert_box_stages(frame, config, (0, 0, shape[1], shape[0]))


def _assert_box_stages(frame: npt.NDArray[np.uint8], config: DetectorConfig, rect: Rect) -> None:
    x0, y0, x1, y1 = rect
    h, w = frame.shape[:2]
    params = fast_params(config)
    value, points, contrast, colour = kernels.rect_stages_box(
        np.ascontiguousarray(frame).reshape(h, w * 3), rect, *params.stages
    )
    want = compute_stages(frame, config)
    inner = np.s_[y0:y1, x0:x1]
    found = cv2.findNonZero(want.combined[inner])
    expected = np.zeros((0, 2), np.int32) if found is None else found.reshape(-1, 2)
    assert np.array_equal(points, expected)  # the AND mask, in raster order
    xs, ys = expected[:, 0], expected[:, 1]
    assert np.array_equal(contrast, want.contrast[inner][ys, xs])
    assert np.array_equal(colour, want.colour[inner][ys, xs])
    assert np.array_equal(value, want.value[inner])


def test_seed_cells_on_a_bright_floor_where_few_pixels_are_seeds() -> None:
    # a bright orange-wood texture: almost every pixel passes the necessary byte test
    # (V >= min_value, V - min large) but is no seed (hue outside the red range), with a few
    # true seeds (red, and clipped pale pixels) scattered over it: the row-by-row verdicts
    rng = np.random.default_rng(11)
    h, w = 96, 160
    frame = np.empty((h, w, 3), np.uint8)
    frame[:, :, 0] = rng.integers(60, 90, (h, w))
    frame[:, :, 1] = rng.integers(170, 200, (h, w))  # hue >= 12: not red
    frame[:, :, 2] = rng.integers(215, 250, (h, w))
    for k in range(12):
        y, x = int(rng.integers(0, h)), int(rng.integers(0, w))
        frame[y, x] = (30, 30, 240) if k % 2 else (240, 250, 255)
    frame[h - 1, w - 1] = (30, 30, 240)  # the last pixel of the frame (the row's last bytes)
    config = DetectorConfig()
    params = fast_params(config)
    cells, count = kernels.seed_cells(
        frame.reshape(h, w * 3), w, 16, params.seed_limits, params.seed_tables
    )
    want = _seed_cells_by_the_stages(frame, config)
    assert np.array_equal(cells, want)
    assert count == cells.sum() and 0 < count < want.size


def _frame_spots_by_regions(
    frame: npt.NDArray[np.uint8], config: DetectorConfig
) -> tuple[list[tuple[float, ...]], list[Rect]]:
    """What kernels.frame_spots does, step by step from Python: seed cells, seed_regions,
    the whole-frame rule (area_px of the regions without the box margins), region_spots
    per region; each row once."""
    h, w = frame.shape[:2]
    flat = frame.reshape(h, w * 3)
    params = fast_params(config)
    cells, count = kernels.seed_cells(flat, w, 16, params.seed_limits, params.seed_tables)
    if count == 0:
        return [], []
    rects = seed_regions(cells, h, w)
    if area_px(rects, 0, w, h) > config.full_frame_fraction * h * w:
        rects = [(0, 0, w, h)]
    rows: list[tuple[float, ...]] = []
    open_ended: list[Rect] = []
    for x0, y0, x1, y1 in rects:
        found, more = kernels.region_spots(
            flat,
            (x0, y0, x1, y1),
            params.stages,
            (x0 > 0, y0 > 0, x1 < w, y1 < h),
            params.area_limits,
            params.limits,
            (0, 0),
        )
        if more:
            open_ended.append((x0, y0, x1, y1))
        rows.extend(r for r in map(tuple, found.tolist()) if r not in rows)
    return rows, open_ended


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames())
def test_frame_spots_is_the_regions_one_by_one(
    case: tuple[npt.NDArray[np.uint8], DetectorConfig],
) -> None:
    frame, config = case
    h, w = frame.shape[:2]
    p = fast_params(config)
    rows, open_ended = kernels.frame_spots(
        frame.reshape(h, w * 3), w, p.frame_ints, p.frame_floats, p.frame_tables,
        p.frame_divisors, 0, 0,
    )  # fmt: skip
    want_rows, want_open = _frame_spots_by_regions(frame, config)
    assert list(map(tuple, rows.tolist())) == want_rows
    assert list(map(tuple, open_ended.tolist())) == want_open


def test_frame_spots_hands_back_a_region_its_blob_outgrows() -> None:
    # the dim red disc around a white core of test_a_blob_beyond_its_hot_cells_grows_its_region
    img = np.full((200, 260, 3), 30, np.uint8)
    render_spot(img, 120.0, 88.0, 15.4, white_core=False, rim_bgr=(20.0, 25.0, 180.0))
    render_spot(img, 120.0, 88.0, 3.0, white_core=True, rim_bgr=(255.0, 255.0, 255.0))
    p = fast_params(DetectorConfig())
    rows, open_ended = kernels.frame_spots(
        img.reshape(200, 260 * 3), 260, p.frame_ints, p.frame_floats, p.frame_tables,
        p.frame_divisors, 0, 0,
    )  # fmt: skip
    assert len(rows) == 0 and len(open_ended) == 1
    assert _frame_spots_by_regions(img, DetectorConfig()) == ([], [tuple(open_ended[0])])


def _numpy_scores(verifier: Verifier, features: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The verifier's scores by the numpy walk it used before the compiled one: every
    candidate through every tree, one fancy-indexing step per level."""
    feat, split, left, right, value = verifier._arrays
    n = features.shape[0]
    trees = np.arange(feat.shape[0])[None, :]
    node = np.zeros((n, feat.shape[0]), np.int64)
    rows = np.arange(n)[:, None]
    for _ in range(verifier._depth):
        f = feat[trees, node]
        x = features[rows, np.maximum(f, 0)]
        node = np.where(x <= split[trees, node], left[trees, node], right[trees, node])
    logit = verifier.bias + value[trees, node].sum(axis=1)
    out: npt.NDArray[np.float64] = 1.0 / (1.0 + np.exp(-np.clip(logit, -50, 50)))
    return out


def test_compiled_forest_scores_are_the_numpy_walk_bit_for_bit() -> None:
    verifier = default_verifier()
    rng = np.random.default_rng(3)
    splits = verifier._arrays[1]
    features = rng.normal(0, 3, (300, len(FEATURES)))
    # features exactly on a split (<= goes left), and NaN (goes right)
    features[:100] = rng.choice(splits.ravel(), (100, len(FEATURES)))
    features[100:120, rng.integers(0, len(FEATURES), 20)] = np.nan
    assert np.array_equal(verifier.scores(features), _numpy_scores(verifier, features))
    assert verifier.scores(features[:0]).shape == (0,)


def test_verified_detections_with_the_compiled_forest_are_the_numpy_ones(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    config = DetectorConfig.verified()
    detector = LaserSpotDetector(config)
    shots = [make_frame(seed) for seed in range(20_000, 20_012)] + [clutter_frame(1)]
    compiled = [detector.candidates(f.bgr, f.depth, CAMERA, mount=MOUNT) for f in shots]
    monkeypatch.setattr(Verifier, "scores", _numpy_scores)
    walked = [detector.candidates(f.bgr, f.depth, CAMERA, mount=MOUNT) for f in shots]
    assert compiled == walked
    assert sum(len(c) for c in compiled) > 0  # some candidates were scored and kept


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 40), st.integers(1, 60), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_compiled_labelling_numbers_components_by_their_first_pixel(
    h: int, w: int, density: float, seed: int
) -> None:
    # runs of pixels joined by union-find: the partition is OpenCV's (above) and the numbers
    # follow the first pixel of each component in raster order
    rng = np.random.default_rng(seed)
    mask = ((rng.random((h, w)) < density) * 255).astype(np.uint8)
    found = cv2.findNonZero(mask)
    points = np.zeros((0, 2), np.int32) if found is None else found.reshape(-1, 2)
    label, count = kernels.components(np.ascontiguousarray(points, dtype=np.int32))
    _, first = np.unique(label, return_index=True)
    assert np.array_equal(label[np.sort(first)], np.arange(count))


def test_compiled_labelling_joins_runs_through_diagonals_and_u_shapes() -> None:
    mask = np.zeros((6, 12), np.uint8)
    mask[0, 0:3] = mask[1, 3:5] = 255  # runs that touch only diagonally: one blob
    mask[0, 7] = mask[0, 10] = 255  # a U: two arms (first pixels 7 and 10) that a run joins
    mask[1, 7:11] = 255
    mask[3, 0:2] = 255  # a row apart: a blob of its own
    mask[4, 3] = 255  # two columns from the run above: another one
    mask[5, 5:12] = 255  # two columns from (4, 3) too: a fifth
    points = cv2.findNonZero(mask).reshape(-1, 2)
    label, count = kernels.components(np.ascontiguousarray(points, dtype=np.int32))
    n, want = cv2.connectedComponents(mask, connectivity=8)
    assert count == n - 1 == 5
    pairs = zip(want[points[:, 1], points[:, 0]].tolist(), label.tolist(), strict=True)
    assert len(set(pairs)) == 5
    assert label.tolist()[:5] == [0, 0, 0, 1, 1]  # row 0: (0..2), then both arms of the U
    assert label[points[:, 0].tolist().index(10)] == label[points[:, 0].tolist().index(7)]


@pytest.mark.parametrize("geometry", ["mount", "no mount", "distorted"])
def test_fast_depth_filter_equals_the_reference_on_generated_frames(geometry: str) -> None:
    # kernels.depth_rows (the spot's depth and the metric filters in one call, parameters from
    # a cache found by identity) or, with a distorted camera and a mount, the reference's
    # per-spot path; uint16 millimetres and float32 metres, holes at the spots
    camera = CAMERA
    if geometry == "distorted":
        camera = dataclasses.replace(CAMERA, D=(0.02, 0.0, 0.0, 0.0, 0.0))
    mount = None if geometry == "no mount" else MOUNT
    fast, ref = LaserSpotDetector(), ReferenceDetector()
    kept = 0
    for seed in range(30_000, 30_024):
        f = make_frame(seed)
        assert f.depth is not None
        for depth in (f.depth, (f.depth * 0.001).astype(np.float32)):
            want = ref.candidates(f.bgr, depth, camera, mount=mount)
            assert fast.candidates(f.bgr, depth, camera, mount=mount) == want
            kept += sum(d.depth_m is not None for d in want)
    assert kept > 0  # some spots had depth and passed the metric filters
