"""The experimental patch network (tests/detection/corpus/patchnet.py) run with numpy: its
convolution against plain loops, its input on known patches (a uniform floor, a red pixel,
the height of a floor seen with depth), the cues it may take, and its file format."""

from __future__ import annotations

import json

import numpy as np
import numpy.typing as npt
import pytest

from tests.detection import laser_frames as lf
from tests.detection.corpus.patchnet import (
    CHANNELS,
    INPUT_SIDE,
    SIDE,
    PatchNet,
    check_input,
    network_input,
    raw_patches,
)
from virtual_borders.detection import SpotDetection
from virtual_borders.detection.stages import Geometry
from virtual_borders.detection.verify import FEATURES
from virtual_borders.errors import ConfigError

F32 = npt.NDArray[np.float32]


def _net(seed: int = 0, convs: tuple[int, ...] = (3, 4), hidden: int = 5) -> PatchNet:
    rng = np.random.default_rng(seed)
    layers = []
    c = len(CHANNELS)
    for o in convs:
        layers.append(
            (
                rng.standard_normal((o, c, 3, 3)).astype(np.float32),
                rng.standard_normal(o).astype(np.float32),
            )
        )
        c = o
    dense = (
        (rng.standard_normal((2 * c, hidden)).astype(np.float32), np.zeros(hidden, np.float32)),
        (rng.standard_normal((hidden, 1)).astype(np.float32), np.ones(1, np.float32)),
    )
    return PatchNet(tuple(layers), dense, (0,))


def _loop_logits(net: PatchNet, x: F32) -> list[float]:
    """The same network written as plain loops (the specification)."""
    out = []
    for sample in x.astype(np.float64):
        h = sample
        for i, (wt, bs) in enumerate(net.convs):
            o = wt.shape[0]
            rows, cols = h.shape[1] - 2, h.shape[2] - 2
            nxt = np.zeros((o, rows, cols))
            for k in range(o):
                for r in range(rows):
                    for q in range(cols):
                        nxt[k, r, q] = max(
                            0.0, float((h[:, r : r + 3, q : q + 3] * wt[k]).sum() + bs[k])
                        )
            h = nxt
            if i in net.pool_after:
                hh, ww = h.shape[1] // 2, h.shape[2] // 2
                h = np.array(
                    [
                        [
                            [h[k, 2 * r : 2 * r + 2, 2 * q : 2 * q + 2].max() for q in range(ww)]
                            for r in range(hh)
                        ]
                        for k in range(h.shape[0])
                    ]
                )
        z = np.concatenate([h.max(axis=(1, 2)), h.mean(axis=(1, 2))])
        (w0, b0), (w1, b1) = net.dense
        z = np.maximum(z @ w0 + b0, 0.0)
        out.append(float((z @ w1 + b1)[0]))
    return out


def test_the_numpy_network_equals_plain_loops() -> None:
    net = _net()
    x = np.random.default_rng(1).standard_normal((3, len(CHANNELS), 9, 9)).astype(np.float32)
    assert net.logits(x) == pytest.approx(_loop_logits(net, x), rel=1e-4, abs=1e-4)


def test_a_uniform_floor_is_all_zero_but_for_the_validity_of_depth() -> None:
    img = np.full((60, 80, 3), (90, 110, 130), np.uint8)
    found = [SpotDetection(40.0, 30.0, 130, 9.0, 0.9), SpotDetection(1.0, 2.0, 130, 9.0, 0.9)]
    pixels, height = raw_patches(img, found)
    assert pixels.shape == (2, SIDE, SIDE, 3) and np.isnan(height).all()
    x = network_input(pixels, height)
    assert x.shape == (2, len(CHANNELS), INPUT_SIDE, INPUT_SIDE)
    assert np.abs(x).max() == pytest.approx(0.0, abs=1e-6)  # no depth: height 0, invalid


def test_a_red_spot_stands_out_in_the_red_channels_only() -> None:
    img = np.full((60, 80, 3), 100, np.uint8)
    img[30, 40] = (100, 100, 250)
    x = network_input(*raw_patches(img, [SpotDetection(40.0, 30.0, 250, 1.0, 1.0)]))
    centre = INPUT_SIDE // 2
    b, g, r, excess, value = (x[0, k, centre, centre] for k in range(5))
    assert b == pytest.approx(0.0) and g == pytest.approx(0.0)
    assert r == pytest.approx(1.5, abs=1e-5) and excess == pytest.approx(1.5, abs=1e-5)
    assert value == pytest.approx(1.5, abs=1e-5)


def test_the_floor_seen_with_depth_has_no_height() -> None:
    img = np.full((480, 640, 3), 100, np.uint8)
    depth = lf.floor_depth_m()
    depth[395:400, 315:320] -= 0.1  # a box 10 cm nearer than the floor
    found = [SpotDetection(320.0, 400.0, 100, 9.0, 0.9)]
    pixels, height = raw_patches(img, found, Geometry(depth, lf.CAMERA, lf.MOUNT))
    floor = np.ones((SIDE, SIDE), bool)
    floor[7:12, 7:12] = False
    assert np.abs(height[0][floor]).max() < 0.003
    assert height[0][~floor].min() > 0.03
    x = network_input(pixels, height)
    assert x[0, CHANNELS.index("depth_valid")].min() == 1.0
    _, colour_only = raw_patches(img, found, Geometry(depth, lf.CAMERA, None))
    assert np.isnan(colour_only).all()  # no mount, no floor plane


def test_network_files_round_trip_and_are_checked() -> None:
    net = _net(3)
    x = (
        np.random.default_rng(2)
        .standard_normal((4, len(CHANNELS), INPUT_SIDE, INPUT_SIDE))
        .astype(np.float32)
    )
    again = PatchNet.from_dict(json.loads(json.dumps(net.to_dict())))
    assert np.array_equal(again.logits(x), net.logits(x))
    bad = net.to_dict()
    bad["channels"] = ["b", "g", "r"]
    with pytest.raises(ConfigError, match="must take"):
        PatchNet.from_dict(bad)
    bad = net.to_dict()
    bad["convs"][0]["weight"] = bad["convs"][0]["weight"][:-1]  # type: ignore[index]
    with pytest.raises(ConfigError, match="weights for"):
        PatchNet.from_dict(bad)
    with pytest.raises(ConfigError, match="bad shape"):
        PatchNet(net.convs[1:], net.dense, (0,))
    with pytest.raises(ConfigError, match="one logit"):
        PatchNet(net.convs, net.dense[:1], (0,))


def test_the_cues_join_the_pooled_features_scaled_and_clipped() -> None:
    base = _net(5)
    (w0, b0), last = base.dense
    extra = np.random.default_rng(6).standard_normal((len(FEATURES), w0.shape[1]))
    dense = ((np.vstack([w0, extra.astype(np.float32)]), b0), last)
    centre, scale = (0.5,) * len(FEATURES), (2.0,) * len(FEATURES)
    net = PatchNet(base.convs, dense, (0,), None, centre, scale)
    cues = np.zeros((2, len(FEATURES)))
    cues[0, 0], cues[1, 0] = 2.5, 100.0  # 1.0 and clipped to 5.0
    scaled = net.cue_input(cues)
    assert scaled[:, 0] == pytest.approx([1.0, 5.0]) and scaled[:, 1] == pytest.approx(-0.25)
    x = np.zeros((2, len(CHANNELS), INPUT_SIDE, INPUT_SIDE), np.float32)
    assert net.logits(x, cues).shape == (2,)
    with pytest.raises(ConfigError, match="needs the candidates' cues"):
        net.logits(x)
    again = PatchNet.from_dict(json.loads(json.dumps(net.to_dict())))
    assert np.array_equal(again.logits(x, cues), net.logits(x, cues))
    with pytest.raises(ConfigError, match="come together"):
        PatchNet(base.convs, dense, (0,), None, centre, None)


def test_a_check_of_the_arithmetic_travels_with_the_weights() -> None:
    net = _net(7)
    probe = check_input(19, 4)
    stamped = PatchNet(net.convs, net.dense, (0,), (19, tuple(net.logits(probe).tolist())))
    again = PatchNet.from_dict(json.loads(json.dumps(stamped.to_dict())))
    assert again.check is not None and again.check[0] == 19
    assert again.logits(check_input(*[again.check[0], 4])) == pytest.approx(again.check[1])
    assert not np.array_equal(check_input(19, 4), check_input(20, 4))
