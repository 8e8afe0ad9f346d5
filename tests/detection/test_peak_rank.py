"""The learned ranking of the peak proposals (detection/peak_rank.py): the cues of a scripted
peak, the score's arithmetic, the model file's checks, and what the shipped ranking does that
session 9's texture score does not (a red point above a grey grain of the same rise)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from virtual_borders.detection import DetectorConfig
from virtual_borders.detection.peak_rank import (
    PEAK_FEATURES,
    PeakMaps,
    PeakRanker,
    default_peak_ranker,
    load_peak_ranker,
    peak_features,
    peak_maps,
)
from virtual_borders.detection.peaks import _channels, peak_candidates, peak_contrast, standing
from virtual_borders.detection.stages import Geometry
from virtual_borders.errors import ConfigError

N = len(PEAK_FEATURES)


def _maps(bgr: npt.NDArray[np.uint8]) -> PeakMaps:
    channels = _channels(bgr)
    contrast, rings = peak_contrast(channels, 2, 5)
    texture = standing(contrast, 10)
    assert texture is not None
    return peak_maps(channels, contrast, rings.reshape(channels.shape), texture)


def test_the_cues_of_a_one_pixel_red_spot_on_a_plain_floor() -> None:
    img = np.full((41, 41, 3), 90, np.uint8)
    img[20, 20] = (90, 90, 225)  # R +135: 15 in the 3 x 3 mean; red excess 135 over 0
    maps = _maps(img)
    x = peak_features(maps, np.array([20]), np.array([20]), 1)
    cue = dict(zip(PEAK_FEATURES, x[0].tolist(), strict=True))
    assert cue["rise_red_excess"] == 15.0 and cue["rise_r"] == 15.0 and cue["rise_v"] == 15.0
    assert cue["red_share"] == pytest.approx(15.0 / 16.0)
    assert cue["value"] == pytest.approx(225 / 255) and cue["ring_value"] == pytest.approx(90 / 255)
    assert cue["clipped"] == 0.0
    assert cue["sharpness"] == pytest.approx(math.log(136.0 / 16.0))  # a 1 px point: 9 x
    assert (cue["is_red_excess"], cue["is_r"]) == (0.0, 1.0)
    # the rises around it are its own 3 x 3 box (15, 15 .. and the ring's 0): z well above 0
    assert cue["z_own"] == cue["z_r"] > 2.0
    x0 = peak_features(maps, np.array([20]), np.array([20]), 0)
    assert x0[0, 13] == 1.0 and x0[0, 0] == x0[0, 1]


def test_the_score_is_the_standardised_linear_logit() -> None:
    weights = tuple(float(i + 1) for i in range(N))
    ranker = PeakRanker(weights, (1.0,) * N, (2.0,) * N, -0.5)
    x = np.full((2, N), 3.0)
    x[1, 0] = 5.0
    assert ranker.scores(x).tolist() == [-0.5 + sum(weights), -0.5 + sum(weights) + 1.0]


def test_model_files_are_checked(tmp_path: Path) -> None:
    good = PeakRanker((1.0,) * N, (0.0,) * N, (1.0,) * N, 0.0).to_dict()
    path = tmp_path / "r.json"
    path.write_text(json.dumps(good), encoding="utf-8")
    assert load_peak_ranker(path).weights == (1.0,) * N
    bad: object
    for bad in (
        {**good, "features": ["z_own"]},
        {**good, "weights": [1.0]},
        {**good, "scale": [0.0] * N},
        {**good, "bias": "x"},
        [],
    ):
        path.write_text(json.dumps(bad), encoding="utf-8")
        with pytest.raises(ConfigError):
            load_peak_ranker(path)
    with pytest.raises(ConfigError, match="cannot read"):
        load_peak_ranker(tmp_path / "missing.json")


def test_the_shipped_ranking_loads() -> None:
    ranker = default_peak_ranker()
    assert len(ranker.weights) == N and all(math.isfinite(w) for w in ranker.weights)


def test_a_red_point_outranks_a_grey_grain_of_the_same_rise() -> None:
    # two 1 px rises of 135 in R and V on a plain floor, 40 px apart: one red (G, B flat),
    # one grey (G and B rise as much); by the texture score both stand out alike, and the
    # grey one, upper-left, wins the tie; the learned ranking prefers the red point
    img = np.full((60, 100, 3), 90, np.uint8)
    img[30, 20] = (225, 225, 225)
    img[30, 60] = (90, 90, 225)
    texture = DetectorConfig(peak_offset=8.0, max_peaks=1, peak_texture_px=10)
    (grain,) = peak_candidates(img, (0, 0), texture, Geometry())
    assert (grain.u, grain.v) == (20.0, 30.0)
    learned = DetectorConfig(
        peak_offset=8.0, max_peaks=1, peak_texture_px=10, learned_peak_rank=True
    )
    (spot,) = peak_candidates(img, (0, 0), learned, Geometry())
    assert (spot.u, spot.v) == (60.0, 30.0)
