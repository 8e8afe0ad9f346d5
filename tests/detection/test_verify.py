"""The verification stage: the model file, the trees' arithmetic, the features on degenerate
patches, the shipped model on scripted frames (a glint on a red object, an LED on a device with
depth, the first generator's spot), and the fast detector still equal to the reference with it
on (both call the same stage on the same candidates)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from tests.detection import laser_frames as lf
from tests.detection.corpus.generate import make_frame
from tests.detection.corpus.scripted import FLAT_GLINTS, glint_report
from virtual_borders.detection import (
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    SpotDetection,
    kinect_camera_info,
)
from virtual_borders.detection.peaks import BLOB, PAPER, PEAK
from virtual_borders.detection.stages import Geometry
from virtual_borders.detection.verify import (
    DEFAULT_VERIFIER_PATH,
    FEATURES,
    Verifier,
    candidate_features,
    default_verifier,
    load_verifier,
    verify,
)
from virtual_borders.errors import ConfigError

RED = FEATURES.index("red_excess")


def _stump(feature: int, split: float, low: float, high: float, bias: float = 0.0) -> Verifier:
    """One tree: feature <= split -> ``low``, else ``high`` (logits)."""
    tree = ((feature, -1, -1), (split, 0.0, 0.0), (1, 0, 0), (2, 0, 0), (0.0, low, high))
    return Verifier((tree,), bias, 0.5)


def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


def test_a_stump_scores_by_its_leaves() -> None:
    model = _stump(RED, 0.3, -2.0, 3.0, bias=0.5)
    x = np.zeros((3, len(FEATURES)))
    x[:, RED] = [0.1, 0.3, 0.31]  # <= split goes left
    assert model.scores(x) == pytest.approx([_sigmoid(-1.5), _sigmoid(-1.5), _sigmoid(3.5)])


def test_two_level_trees_add_up() -> None:
    f0, f1 = 0, 1
    deep = (
        (f0, f1, -1, -1, -1),
        (0.5, 0.2, 0.0, 0.0, 0.0),
        (1, 3, 0, 0, 0),
        (2, 4, 0, 0, 0),
        (0.0, 0.0, 1.0, -1.0, 2.0),
    )
    model = Verifier((deep, _stump(f1, 0.0, 0.0, 0.25).trees[0]), 0.0, 0.5)
    x = np.zeros((3, len(FEATURES)))
    x[0] = 0.0  # f0 <= 0.5, f1 <= 0.2: leaf -1; stump: f1 <= 0 -> 0
    x[1, [f0, f1]] = [0.0, 0.5]  # leaf 2.0; stump 0.25
    x[2, f0] = 0.9  # right of the root: leaf 1.0
    assert model.scores(x) == pytest.approx([_sigmoid(-1.0), _sigmoid(2.25), _sigmoid(1.0)])


def test_model_files_are_checked(tmp_path: Path) -> None:
    path = tmp_path / "v.json"
    model = _stump(RED, 0.3, -2.0, 3.0)
    path.write_text(json.dumps(model.to_dict()), encoding="utf-8")
    back = load_verifier(path)
    x = np.random.default_rng(0).random((5, len(FEATURES)))
    assert np.array_equal(back.scores(x), model.scores(x))
    for change, match in (
        ({"features": ["x"]}, "features"),
        ({"kind": "logistic"}, "kind"),
        ({"threshold": 2.0}, "threshold"),
    ):
        path.write_text(json.dumps(model.to_dict() | change), encoding="utf-8")
        with pytest.raises(ConfigError, match=match):
            load_verifier(path)
    tree = model.to_dict()["trees"][0]  # type: ignore[index]
    tree_changes: tuple[tuple[dict[str, list[int] | list[float]], str], ...] = (
        ({"left": [5, 0, 0]}, "range"),
        ({"feature": [len(FEATURES), -1, -1]}, "feature"),
        ({"left": [0, 0, 0]}, "cycle"),
        ({"value": [0.0, 1.0]}, "lengths"),
    )
    for tree_change, match in tree_changes:
        bad = model.to_dict() | {"trees": [tree | tree_change]}
        path.write_text(json.dumps(bad), encoding="utf-8")
        with pytest.raises(ConfigError, match=match):
            load_verifier(path)
    with pytest.raises(ConfigError, match="cannot read"):
        load_verifier(tmp_path / "missing.json")


def test_the_shipped_model_loads_and_is_small() -> None:
    model = default_verifier()
    assert 0.0 < model.threshold < 1.0
    assert 10 <= len(model.trees) <= 400
    assert DEFAULT_VERIFIER_PATH.stat().st_size < 300_000
    assert LaserSpotDetector().verifier is None  # the default stays the paper's rule


def test_the_shipped_model_scores_a_known_patch() -> None:
    """A white-core red spot on a grey floor scores above the threshold, the bare floor and
    a white glint of the same size below it (with depth, on the floor plane)."""
    img, depth = _floor(4)
    lf.render_spot(img, 320.0, 300.0, 3.0, white_core=True)
    lf.render_spot(img, 200.0, 330.0, 3.0, white_core=True, rim_bgr=(255, 255, 255))
    z = [float(depth[300, 320]), float(depth[330, 200]), float(depth[350, 440])]
    found = [
        SpotDetection(320.0, 300.0, 255, 28.0, 0.9, 0.008, z[0]),
        SpotDetection(200.0, 330.0, 255, 28.0, 0.9, 0.008, z[1]),
        SpotDetection(440.0, 350.0, 120, 28.0, 0.9, 0.008, z[2]),
    ]
    model = default_verifier()
    geometry = Geometry(depth, lf.CAMERA, lf.MOUNT)
    spot, glint, floor = model.scores(candidate_features(img, found, geometry, [BLOB] * 3))
    assert spot >= model.threshold > max(glint, floor)


def _candidate(
    u: float, v: float, area: float = 9.0, depth_m: float | None = None
) -> SpotDetection:
    diameter = None if depth_m is None else 0.005
    return SpotDetection(u, v, 250, area, 0.9, diameter, depth_m)


def test_features_are_finite_on_degenerate_patches() -> None:
    img = np.full((40, 50, 3), 80, np.uint8)
    img[0, 0] = (255, 255, 255)  # a 1-px spot in the corner
    img[39, 49] = (30, 30, 255)
    found = [_candidate(0.0, 0.0, 1.0), _candidate(49.0, 39.0, 1.0), _candidate(25.0, 20.0)]
    no_depth = candidate_features(img, found)
    assert no_depth.shape == (3, len(FEATURES)) and np.isfinite(no_depth).all()
    assert (no_depth[:, FEATURES.index("height_mm")] == -1.0).all()
    holes = np.full((40, 50), np.nan, np.float32)  # depth image without one valid pixel
    feats = candidate_features(img, found, Geometry(holes, kinect_camera_info(50, 40), lf.MOUNT))
    assert np.isfinite(feats).all()
    assert (feats[:, FEATURES.index("off_floor_share")] == -1.0).all()
    tiny = np.zeros((1, 1, 3), np.uint8)
    assert np.isfinite(candidate_features(tiny, [_candidate(0.0, 0.0, 1.0)])).all()


def test_height_and_off_floor_cues_from_depth() -> None:
    depth = lf.floor_depth_m().copy()
    img = np.full((lf.H, lf.W, 3), 90, np.uint8)
    u, v = 320, 300
    on_floor = _candidate(u, v, depth_m=float(depth[v, u]))
    raised = _candidate(u, v, depth_m=0.8 * float(depth[v, u]))
    geometry = Geometry(depth, lf.CAMERA, lf.MOUNT)
    feats = candidate_features(img, [on_floor, raised], geometry)
    height = feats[:, FEATURES.index("height_mm")]
    assert height[0] < 5.0 and height[1] > 50.0
    assert feats[0, FEATURES.index("off_floor_share")] < 0.05
    box = depth.copy()
    box[v - 20 : v + 20, u - 20 : u + 20] *= 0.8  # a device in front of the floor
    boxed = candidate_features(img, [on_floor], Geometry(box, lf.CAMERA, lf.MOUNT))
    assert boxed[0, FEATURES.index("off_floor_share")] > 0.9


# -- the shipped model on scripted frames --------------------------------------------------
def _floor(seed: int = 3) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32]]:
    frame = lf.make_frame(seed, spot=False)
    depth = np.asarray(frame.depth, np.float32)
    if frame.depth.dtype == np.uint16:
        depth = depth * np.float32(0.001)
    return frame.bgr.copy(), depth


def _near(found: list[SpotDetection], u: float, v: float, px: float = 4.0) -> bool:
    return any(math.hypot(d.u - u, d.v - v) <= px for d in found)


def test_the_verified_detector_accepts_the_first_generators_spots() -> None:
    detector = LaserSpotDetector(DetectorConfig.verified())
    hits = 0
    seeds = [s for s in range(60_000, 60_040) if lf.make_frame(s).spot is not None][:20]
    for seed in seeds:
        frame = lf.make_frame(seed)
        assert frame.spot is not None
        det = detector.detect(frame.bgr, frame.depth, lf.CAMERA, mount=lf.MOUNT)
        hits += det is not None and math.hypot(det.u - frame.spot[0], det.v - frame.spot[1]) <= 3
    assert hits >= 0.9 * len(seeds)


def test_a_glint_on_a_red_object_is_refused() -> None:
    """Session 8's scripted glints on a flat red object lying on the floor (its depth the
    floor's): refused by the shipped model, by its depth model when it has one."""
    rows = glint_report(default_verifier())
    assert [row["refused"] for row in rows] == [True] * len(FLAT_GLINTS)


def test_an_led_on_a_device_with_depth_is_refused_but_its_twin_on_the_floor_is_not() -> None:
    img, depth = _floor(5)
    u, v = 300, 250
    z_led = 0.75 * float(depth[v, u])  # a device in front of the floor, well above it
    cv2.rectangle(img, (u - 40, v - 15), (u + 40, v + 15), (30, 32, 35), -1)
    device = depth.copy()
    device[v - 15 : v + 16, u - 40 : u + 41] = z_led
    lf.render_spot(img, u, v, 1.8, white_core=True)
    geometry = Geometry(device, lf.CAMERA, lf.MOUNT)
    led = [_candidate(u, v, area=12.0, depth_m=z_led)]
    assert verify(img, led, default_verifier(), geometry) == []
    detector = LaserSpotDetector(DetectorConfig.verified())
    assert not _near(detector.candidates(img, device, lf.CAMERA, mount=lf.MOUNT), u, v)


def test_fast_equals_reference_with_the_verifier_on() -> None:
    config = DetectorConfig.verified()
    fast, ref = LaserSpotDetector(config), ReferenceDetector(config)
    assert fast.verifier is not None
    for seed in (0, 3, 9, 10):
        f = make_frame(seed)
        assert fast.candidates(f.bgr) == ref.candidates(f.bgr)
        got = fast.candidates(f.bgr, f.depth, f.camera, mount=f.mount)
        assert got == ref.candidates(f.bgr, f.depth, f.camera, mount=f.mount)
        assert all(d.score is not None and d.score >= fast.verifier.threshold for d in got)


def test_verify_ranks_by_score_and_drops_the_rest() -> None:
    img = np.full((120, 160, 3), 90, np.uint8)
    cv2.circle(img, (40, 60), 4, (40, 40, 250), -1)  # red spot
    cv2.circle(img, (120, 60), 4, (250, 250, 250), -1)  # white glint
    found = [_candidate(120.0, 60.0, 50.0), _candidate(40.0, 60.0, 50.0)]
    feats = candidate_features(img, found)
    assert feats[1, RED] > 0.5 and abs(feats[0, RED]) < 0.02
    kept = verify(img, found, _stump(RED, 0.25, -1.0, 5.0))
    assert [d.u for d in kept] == [40.0]
    assert kept[0].score == pytest.approx(_sigmoid(5.0))
    assert verify(img, found, None) == found


def test_training_is_reproducible() -> None:
    pytest.importorskip("sklearn")
    from tests.detection.corpus.train_verifier import fit

    rng = np.random.default_rng(7)
    x = rng.random((600, len(FEATURES)))
    y = x[:, RED] + 0.3 * rng.random(600) > 0.9
    first, second = fit(x, y, trees=8), fit(x, y, trees=8)
    assert json.dumps(first.to_dict()) == json.dumps(second.to_dict())
    assert (first.scores(x[y]).mean()) > first.scores(x[~y]).mean() + 0.2


def test_the_papers_own_detection_has_its_own_threshold(tmp_path: Path) -> None:
    stump = _stump(RED, 0.3, -1.0, 1.0)  # scores sigmoid(-1) = 0.27 or sigmoid(1) = 0.73
    model = Verifier(stump.trees, 0.0, 0.5, paper_threshold=0.2)
    assert model.limits(3, [BLOB, PAPER, PEAK]) == [0.5, 0.2, 0.5]
    assert model.limits(2, None) == [0.5, 0.5]
    img = np.full((60, 80, 3), 90, np.uint8)
    found = [_candidate(20.0, 30.0), _candidate(60.0, 30.0)]  # both flat: score 0.27
    assert [d.u for d in verify(img, found, model, None, [BLOB, PAPER])] == [60.0]
    assert verify(img, found, model, None, [BLOB, BLOB]) == []
    path = tmp_path / "v.json"
    path.write_text(json.dumps(model.to_dict()), encoding="utf-8")
    assert load_verifier(path).paper_threshold == 0.2
    with pytest.raises(ConfigError, match="paper_threshold"):
        Verifier(stump.trees, 0.0, 0.5, paper_threshold=1.5)


def test_the_default_configuration_proposes_no_peaks_and_no_second_run() -> None:
    config = DetectorConfig()
    assert config.peak_offset is None and not config.keep_default_detection
    assert config.max_candidates is None and not config.verify
    verified = DetectorConfig.verified()
    assert verified.peak_offset is not None and verified.keep_default_detection


def test_only_the_hit_nearest_the_centre_is_trained_as_the_spot() -> None:
    """Frame 0: hits 3.2 px and 0.4 px off (the flank fragment becomes a negative), a far
    candidate; frame 1: one hit 2.5 px off (the best there is: the spot); frame 2: no hit."""
    from tests.detection.corpus.train_verifier import Samples, training_labels

    y = np.array([True, True, False, True, False])
    err = np.array([3.2, 0.4, 40.0, 2.5, math.inf])
    index = np.array([0, 0, 0, 1, 2])
    n = 5
    data = Samples(
        np.zeros((n, len(FEATURES))),
        y,
        err,
        index,
        np.array([True, True, False]),
        np.arange(3),
        np.ones(3, bool),
    )
    labels, weight = training_labels(data, fragment_weight=0.5)
    assert labels.tolist() == [False, True, False, True, False]
    assert weight.tolist() == [0.5, 1.0, 1.0, 1.0, 1.0]
    assert training_labels(data, fragment_weight=0.0)[1][0] == 0.0


def test_context_cues_tell_a_device_face_from_the_floor() -> None:
    """A red dot in a dark housing on a smooth grey box standing on a textured floor, and the
    same dot on the floor: the housing makes the ring darker than the surround, and the box's
    face is smooth and of another colour than the floor 20-32 px away."""
    rng = np.random.default_rng(3)
    img = np.clip(rng.normal(120.0, 12.0, (200, 300, 3)), 0, 255).astype(np.uint8)
    cv2.rectangle(img, (62, 86), (98, 114), (40, 40, 45), -1)  # the device, 36 x 28 px
    cv2.ellipse(img, (80, 100), (5, 4), 0, 0, 360, (10, 10, 10), -1)  # its housing
    for u in (80, 220):
        cv2.circle(img, (u, 100), 1, (40, 40, 255), -1)
    feats = candidate_features(img, [_candidate(80.0, 100.0), _candidate(220.0, 100.0)])
    led, spot = feats[:, FEATURES.index("dark_ring")]
    assert led < -0.05 < spot + 0.05
    ratio = feats[:, FEATURES.index("texture_ratio")]
    assert ratio[0] < ratio[1] - 0.5  # the face is smoother than the floor far off
    step = feats[:, FEATURES.index("far_colour_step")]
    assert step[0] > 0.3 > step[1]


def test_frames_with_depth_are_judged_by_the_depth_model() -> None:
    colour = _stump(RED, 0.3, -2.0, 3.0)
    depth_model = _stump(RED, 0.3, 4.0, -4.0)  # the opposite decision
    model = Verifier(colour.trees, 0.0, 0.5, None, depth_model)
    img, depth = _floor(4)
    found = [_candidate(320.0, 300.0, depth_m=float(depth[300, 320]))]
    x = candidate_features(img, found)
    expected_colour = colour.scores(x)[0] >= 0.5
    assert bool(verify(img, found, model)) == expected_colour
    assert bool(verify(img, found, model, Geometry(None, lf.CAMERA, lf.MOUNT))) == expected_colour
    with_depth = Geometry(depth, lf.CAMERA, lf.MOUNT)
    assert model.for_geometry(with_depth) is depth_model
    assert bool(verify(img, found, model, with_depth)) == (not expected_colour)
    again = Verifier.from_dict(json.loads(json.dumps(model.to_dict())))
    assert again.depth_model is not None
    assert again.depth_model.to_dict() == depth_model.to_dict()
    nested = model.to_dict()
    nested["depth_model"] = model.to_dict()
    with pytest.raises(ConfigError, match="cannot have a depth model"):
        Verifier.from_dict(nested)
