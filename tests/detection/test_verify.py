"""The verification stage: the model file, the features, the ranking, and the fast detector
still equal to the reference with it on (both call the same stage on the same candidates)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.detection.corpus.generate import make_frame
from virtual_borders.detection import (
    DetectorConfig,
    LaserSpotDetector,
    ReferenceDetector,
    SpotDetection,
)
from virtual_borders.detection.verify import (
    FEATURES,
    Verifier,
    candidate_features,
    default_verifier,
    load_verifier,
    n_terms,
    verify,
)
from virtual_borders.errors import ConfigError


def _flat_model(bias: float, weights: dict[int, float] | None = None) -> Verifier:
    n = len(FEATURES)
    w = [0.0] * n_terms(n)
    for i, value in (weights or {}).items():
        w[i] = value
    return Verifier(tuple(w), (0.0,) * n, (1.0,) * n, bias, 0.5)


def test_fast_equals_reference_with_the_verifier_on() -> None:
    config = DetectorConfig.verified()
    fast, ref = LaserSpotDetector(config), ReferenceDetector(config)
    assert fast.verifier is not None
    for seed in (0, 3, 9, 10, 12, 15):
        f = make_frame(seed)
        assert fast.candidates(f.bgr) == ref.candidates(f.bgr)
        got = fast.candidates(f.bgr, f.depth, f.camera, mount=f.mount)
        assert got == ref.candidates(f.bgr, f.depth, f.camera, mount=f.mount)
        assert all(d.score is not None and d.score >= fast.verifier.threshold for d in got)


def test_the_default_is_the_papers_rule_without_a_verifier() -> None:
    assert LaserSpotDetector().verifier is None
    assert default_verifier().threshold > 0.0


def test_red_excess_ranks_a_red_rimmed_spot_above_a_white_glint() -> None:
    img = np.full((120, 160, 3), 90, np.uint8)
    cv2.circle(img, (40, 60), 4, (40, 40, 250), -1)  # red spot
    cv2.circle(img, (120, 60), 4, (250, 250, 250), -1)  # white glint
    found = [SpotDetection(40.0, 60.0, 250, 50.0, 0.9), SpotDetection(120.0, 60.0, 250, 50.0, 0.9)]
    feats = candidate_features(img, found)
    assert feats.shape == (2, len(FEATURES))
    red = FEATURES.index("red_excess")
    assert feats[0, red] > 0.5 and abs(feats[1, red]) < 0.02
    model = _flat_model(-1.0, {red: 10.0})
    kept = verify(img, found, model)
    assert [d.u for d in kept] == [40.0]  # the glint: sigmoid(-1) = 0.27 < 0.5
    assert kept[0].score is not None and kept[0].score > 0.99


def test_model_files_are_checked(tmp_path: Path) -> None:
    path = tmp_path / "v.json"
    model = _flat_model(1.0)
    path.write_text(json.dumps(model.to_dict()), encoding="utf-8")
    assert load_verifier(path).bias == 1.0
    bad = model.to_dict() | {"features": ["x"]}
    path.write_text(json.dumps(bad), encoding="utf-8")
    with pytest.raises(ConfigError, match="features"):
        load_verifier(path)
    with pytest.raises(ConfigError, match="weights"):
        Verifier((1.0,), (0.0,) * len(FEATURES), (1.0,) * len(FEATURES), 0.0)
    with pytest.raises(ConfigError, match="cannot read"):
        load_verifier(tmp_path / "missing.json")
