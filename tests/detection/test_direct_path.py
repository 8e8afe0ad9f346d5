"""The default detector's direct path (one compiled call a frame: ``kernels.frame_detections``)
against the step-by-step path it short-cuts (``LaserSpotDetector._find``, then the ranking of
``stages.rank`` over ``dict.fromkeys``), detection by detection and float by float (``repr``):
with and without depth, uint16 and float32 depth, with and without a mount, a distorted
camera, a blob that outgrows its region, more detections than the output has room for, and
the ranking's ties and duplicates."""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from virtual_borders.detection import (
    CameraInfo,
    CameraMount,
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    SpotDetection,
)
from virtual_borders.detection import detector as detector_module
from virtual_borders.detection.kernels import frame as frame_kernels
from virtual_borders.detection.stages import Geometry, rank

from .laser_frames import CAMERA, MOUNT, clutter_frame, make_frame, render_spot


def _stepwise(
    det: LaserSpotDetector,
    bgr: npt.NDArray[np.uint8],
    depth: npt.NDArray[np.generic[object]] | None,
    info: CameraInfo | None,
    mount: CameraMount | None,
) -> list[SpotDetection]:
    """What ``candidates`` gave before the direct path: ``_find``, each once, ranked."""
    found = det._find(bgr, 0, 0, Geometry(depth, info, mount))
    return rank(list(dict.fromkeys(found)))


def _same(a: list[SpotDetection], b: list[SpotDetection]) -> bool:
    """Equal lists, every float bit for bit (repr round-trips a float)."""
    return a == b and [repr(d) for d in a] == [repr(d) for d in b]


DISTORTED = dataclasses.replace(CAMERA, D=(0.02, 0.0, 0.0, 0.0, 0.0))
GEOMETRIES = {
    "depth and mount": (CAMERA, MOUNT, "mm"),
    "float depth": (CAMERA, MOUNT, "m"),
    "no mount": (CAMERA, None, "mm"),
    "no depth": (CAMERA, MOUNT, None),
    "depth, no camera": (None, None, "mm"),
    "distorted": (DISTORTED, MOUNT, "mm"),
}


@pytest.mark.parametrize("geometry", list(GEOMETRIES))
def test_direct_path_is_the_stepwise_path_on_generated_frames(geometry: str) -> None:
    info, mount, unit = GEOMETRIES[geometry]
    det = LaserSpotDetector(DetectorConfig())
    spots = with_depth = 0
    for f in [*(make_frame(seed) for seed in range(40_000, 40_040)), clutter_frame(0)]:
        depth: npt.NDArray[np.generic[object]] | None = f.depth
        if unit is None:
            depth = None
        elif unit == "m" and f.depth is not None:
            depth = (f.depth * 0.001).astype(np.float32)
        found = det.candidates(f.bgr, depth, info, mount=mount)
        assert _same(found, _stepwise(det, f.bgr, depth, info, mount))
        spots += len(found)
        with_depth += sum(d.depth_m is not None for d in found)
    assert spots > 0
    assert (with_depth > 0) == (unit is not None and info is not None)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.integers(0, 12), st.sampled_from([3, 9, 41]))
def test_direct_path_is_the_stepwise_path_on_random_spots(
    seed: int, spots: int, window: int
) -> None:
    # many spots of one size and colour on a flat floor: equal keys (value, area) are common,
    # so the order of the ties (v, then u) and the stable sort are exercised
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(24, 200)), int(rng.integers(24, 240))
    frame = np.full((h, w, 3), int(rng.integers(30, 120)), np.uint8)
    radius = float(rng.choice([1.5, 3.0, 6.0]))
    for _ in range(spots):
        render_spot(
            frame,
            float(np.round(rng.uniform(-3, w + 3))),
            float(np.round(rng.uniform(-3, h + 3))),
            radius,
            white_core=bool(rng.random() < 0.5),
        )
    det = LaserSpotDetector(DetectorConfig(local_window_px=window))
    found = det.candidates(frame)
    assert _same(found, _stepwise(det, frame, None, None, None))
    assert found == ReferenceDetector(det.config).candidates(frame)


def test_a_blob_that_outgrows_its_region_on_the_direct_path() -> None:
    # a dim red disc (V 180 < min_value) around a small white core: the core's region is too
    # small, the kernel hands it back and the detector grows it; a second spot stays direct
    img = np.full((200, 260, 3), 30, np.uint8)
    render_spot(img, 120.0, 88.0, 15.4, white_core=False, rim_bgr=(20.0, 25.0, 180.0))
    render_spot(img, 120.0, 88.0, 3.0, white_core=True, rim_bgr=(255.0, 255.0, 255.0))
    render_spot(img, 40.0, 160.0, 3.0, white_core=True)
    det = LaserSpotDetector()
    flat = img.reshape(200, 260 * 3)
    p = det._params()
    floats, _ = det._floats(None, None)
    out = np.empty((8, 7))
    n, n_open = frame_kernels.frame_detections(
        flat,
        np.zeros((1, 1), np.uint16),
        frame_kernels.NO_DEPTH,
        p.frame_ints,
        floats,
        p.frame_tables,
        p.frame_divisors,
        out,
    )
    assert (n, n_open) == (1, 1)  # the small spot, and the region to grow
    found = det.candidates(img)
    assert len(found) == 2 and found[0].area_px > 650
    assert _same(found, _stepwise(det, img, None, None, None))
    assert found == ReferenceDetector().candidates(img)


def test_more_detections_than_the_output_holds(monkeypatch: pytest.MonkeyPatch) -> None:
    f = clutter_frame(1)
    det = LaserSpotDetector()
    want = det.candidates(f.bgr, f.depth, CAMERA, mount=MOUNT)
    assert len(want) > 2
    monkeypatch.setattr(detector_module, "_ROWS", 2)  # the first call cannot hold them
    found = det.candidates(f.bgr, f.depth, CAMERA, mount=MOUNT)
    assert _same(found, want)
    assert _same(found, _stepwise(det, f.bgr, f.depth, CAMERA, MOUNT))


def test_the_kernel_says_how_many_rows_it_needs() -> None:
    f = clutter_frame(1)
    det = LaserSpotDetector()
    p = det._params()
    floats, _ = det._floats(CAMERA, MOUNT)
    args = (f.bgr.reshape(480, 640 * 3), f.depth, frame_kernels.DEPTH_MM, p.frame_ints, floats)
    out = np.empty((256, 7))
    n, n_open = frame_kernels.frame_detections(*args, p.frame_tables, p.frame_divisors, out)
    assert n > 2
    small = np.empty((2, 7))
    assert frame_kernels.frame_detections(*args, p.frame_tables, p.frame_divisors, small) == (
        -1,
        n + n_open,
    )


def _ranked_by_python(rows: list[tuple[float, ...]]) -> list[int]:
    """The indices ``stages.rank(list(dict.fromkeys(...)))`` keeps, in its order."""
    dets = [
        SpotDetection(
            r[0],
            r[1],
            int(r[2]),
            r[3],
            r[4],
            None if np.isnan(r[5]) else r[5],
            None if np.isnan(r[6]) else r[6],
        )
        for r in rows
    ]
    first = {d: i for i, d in reversed(list(enumerate(dets)))}
    return [first[d] for d in rank(list(dict.fromkeys(dets)))]


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.sampled_from([0.0, 1.0, 2.5]),
            st.sampled_from([0.0, 1.0, 2.5]),
            st.sampled_from([215.0, 230.0]),
            st.sampled_from([3.0, 4.0]),
            st.sampled_from([0.5, 0.9]),
            st.sampled_from([float("nan"), 0.01]),
            st.sampled_from([float("nan"), 1.5]),
        ),
        max_size=14,
    )
)
def test_kernel_ranking_is_rank_of_dict_fromkeys(rows: list[tuple[float, ...]]) -> None:
    table = np.array(rows, np.float64).reshape(len(rows), 7)
    keep = np.ones(len(rows), np.bool_)
    order = frame_kernels._ranked(
        np.ascontiguousarray(table[:, :6]), keep, table[:, 5].copy(), table[:, 6].copy()
    )
    assert order.tolist() == _ranked_by_python(rows)
