"""An experiment (issue 19, session 8): a small convolutional network over each candidate's
patch, run with numpy, as a verifier beside or instead of the boosted trees.

Not shipped: on the validation fifth it did not beat the trees (README, "Detection on
material it was not tuned on"; :mod:`.train_patchnet` gives the figures). The network looks at
the candidate's patch itself (:func:`raw_patches`, :func:`network_input`: the centre 17 x 17
px of a 25 x 25 px patch): B, G, R and the red excess R - max(G, B), each minus the median of
the ring 8-12 px around the candidate (the floor the spot lies on) and over that ring's V, V
over the ring's V minus 1, and with depth and the camera mount the height above the floor
plane (in 5 cm, clipped to +-4; 0 where unknown) and where it is known. Optionally
(``cue_centre``, ``cue_scale``) the verifier's 42 cues, centred, scaled and clipped to +-5,
join the pooled features before the dense layers. Layers: 3 x 3 convolutions with ReLU (valid
padding), 2 x 2 max pooling after those in ``pool_after``, a global max and mean pool, two
dense layers. Trained with JAX/optax (the ``train`` extra); the network itself is numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import SpotDetection
from virtual_borders.detection.stages import Geometry
from virtual_borders.errors import ConfigError

__all__ = [
    "CHANNELS",
    "PATCH_RADIUS_PX",
    "PatchNet",
    "check_input",
    "network_input",
    "raw_patches",
    "scale_cues",
]

PATCH_RADIUS_PX = 12
SIDE = 2 * PATCH_RADIUS_PX + 1
#: the network sees the centre (2 INPUT_RADIUS_PX + 1)^2 of the patch (the rest is the ring
#: that normalises it)
INPUT_RADIUS_PX = 8
INPUT_SIDE = 2 * INPUT_RADIUS_PX + 1
CHANNELS = ("b", "g", "r", "red_excess", "value", "height", "depth_valid")
#: heights are fed in units of this (m), clipped to +-HEIGHT_CLIP
HEIGHT_SCALE_M = 0.05
HEIGHT_CLIP = 4.0
CUE_CLIP = 5.0

Floats32 = npt.NDArray[np.float32]
U8 = npt.NDArray[np.uint8]

_OFF = np.arange(-PATCH_RADIUS_PX, PATCH_RADIUS_PX + 1)
_R = np.hypot(_OFF[None, :], _OFF[:, None])
_RING = ((_R > 8.0) & (_R <= 12.0)).ravel()


def raw_patches(
    bgr: U8, found: Sequence[SpotDetection], geometry: Geometry | None = None
) -> tuple[U8, Floats32]:
    """(N, SIDE, SIDE, 3) B, G, R around each candidate's pixel (clipped to the frame) and
    (N, SIDE, SIDE) its height above the floor plane (m; NaN where depth is invalid or
    there is no depth or no mount)."""
    h, w = bgr.shape[:2]
    n = len(found)
    us = np.array([math.floor(d.u + 0.5) for d in found], np.int64)
    vs = np.array([math.floor(d.v + 0.5) for d in found], np.int64)
    cols = np.clip(us[:, None] + _OFF[None, :], 0, w - 1)
    rows = np.clip(vs[:, None] + _OFF[None, :], 0, h - 1)
    pixels: U8 = bgr[rows[:, :, None], cols[:, None, :]].reshape(n, SIDE, SIDE, 3)
    height = np.full((n, SIDE, SIDE), np.nan, np.float32)
    if geometry is None or geometry.depth is None or geometry.camera_info is None:
        return pixels, height
    mount, info = geometry.mount, geometry.camera_info
    if mount is None:
        return pixels, height
    depth = geometry.depth[rows[:, :, None], cols[:, None, :]]
    z = depth.astype(np.float32) * np.float32(0.001 if depth.dtype == np.uint16 else 1.0)
    with np.errstate(invalid="ignore"):
        valid = (z >= 0.1) & (z <= 10.0)
    r = mount.rotation_optical_to_base[2]
    du = (r[0] * (cols[:, None, :] - info.cx) / info.fx).astype(np.float32)
    dv = (r[1] * (rows[:, :, None] - info.cy) / info.fy + r[2]).astype(np.float32)
    with np.errstate(invalid="ignore"):
        lifted = z * (du + dv) + np.float32(mount.z_m)
    height[...] = np.where(valid, lifted, np.float32(np.nan))
    return pixels, height


def network_input(pixels: U8, height: Floats32) -> Floats32:
    """(N, len(CHANNELS), INPUT_SIDE, INPUT_SIDE) float32: what the network sees (see the
    module)."""
    n = pixels.shape[0]
    x = pixels.astype(np.float32) / np.float32(255.0)
    b, g, r = x[..., 0], x[..., 1], x[..., 2]
    value = np.maximum(np.maximum(b, g), r)
    excess = r - np.maximum(g, b)
    flat = np.stack([b, g, r, excess, value]).reshape(5, n, -1)
    ring = np.median(flat[:, :, _RING], axis=-1)  # (5, N)
    scale = np.maximum(ring[4], np.float32(0.05))[:, None, None]
    lo, hi = PATCH_RADIUS_PX - INPUT_RADIUS_PX, PATCH_RADIUS_PX + INPUT_RADIUS_PX + 1
    b, g, r, excess, value = (c[:, lo:hi, lo:hi] for c in (b, g, r, excess, value))
    height = height[:, lo:hi, lo:hi]
    out = np.empty((n, len(CHANNELS), INPUT_SIDE, INPUT_SIDE), np.float32)
    for k, img in enumerate((b, g, r, excess)):
        out[:, k] = (img - ring[k][:, None, None]) / scale
    out[:, 4] = value / scale - 1.0
    valid = np.isfinite(height)
    out[:, 5] = np.clip(
        np.where(valid, height, 0.0) / np.float32(HEIGHT_SCALE_M), -HEIGHT_CLIP, HEIGHT_CLIP
    )
    out[:, 6] = valid
    return out


Layer = tuple[Floats32, Floats32]


def scale_cues(
    cues: npt.NDArray[np.float64], centre: Sequence[float], scale: Sequence[float]
) -> Floats32:
    """(cues - centre) / scale, clipped to +-CUE_CLIP, as float32."""
    out: Floats32 = np.clip(
        (cues - np.asarray(centre)) / np.asarray(scale), -CUE_CLIP, CUE_CLIP
    ).astype(np.float32)
    return out


def check_input(seed: int, n: int) -> Floats32:
    """A fixed pseudo-random input (n candidates) to check a network's arithmetic with."""
    rng = np.random.default_rng(seed)
    out: Floats32 = rng.standard_normal((n, len(CHANNELS), INPUT_SIDE, INPUT_SIDE)).astype(
        np.float32
    )
    return out


def _conv3(x: Floats32, weight: Floats32, bias: Floats32) -> Floats32:
    """Valid 3 x 3 convolution of (N, C, H, W) with weight (O, C, 3, 3), then ReLU."""
    n, c, h, w = x.shape
    o = weight.shape[0]
    shifted = [x[:, :, i : i + h - 2, j : j + w - 2] for i in range(3) for j in range(3)]
    cols = np.stack(shifted, axis=-1).transpose(0, 2, 3, 1, 4).reshape(-1, c * 9)
    out = cols @ weight.reshape(o, c * 9).T + bias
    res: Floats32 = np.maximum(out, np.float32(0.0)).reshape(n, h - 2, w - 2, o)
    return np.ascontiguousarray(res.transpose(0, 3, 1, 2))


def _pool2(x: Floats32) -> Floats32:
    n, c, h, w = x.shape
    h2, w2 = h // 2, w // 2
    out: Floats32 = x[:, :, : 2 * h2, : 2 * w2].reshape(n, c, h2, 2, w2, 2).max(axis=(3, 5))
    return out


@dataclass(frozen=True, eq=False)
class PatchNet:
    """The network's weights: ``convs`` (each (O, C, 3, 3), (O,)) with a 2 x 2 max pool after
    those whose index is in ``pool_after``, then a global max and mean pool, then ``dense``
    ((in, out), (out,)) layers, ReLU between, the last giving one logit."""

    convs: tuple[Layer, ...]
    dense: tuple[Layer, ...]
    pool_after: tuple[int, ...] = (0,)
    #: (seed, logits): the training library's logits of :func:`check_input` (seed, n), kept
    #: with the weights so that the numpy network can be checked against it
    check: tuple[int, tuple[float, ...]] | None = None
    #: the cues' centre and scale (len(FEATURES) each) when the cues feed the dense layers
    cue_centre: tuple[float, ...] | None = None
    cue_scale: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        channels = len(CHANNELS)
        for i, (wt, bs) in enumerate(self.convs):
            if wt.ndim != 4 or wt.shape[1:] != (channels, 3, 3) or bs.shape != (wt.shape[0],):
                raise ConfigError(f"patchnet conv {i}: bad shape {wt.shape}")
            channels = wt.shape[0]
        width = 2 * channels + (0 if self.cue_centre is None else len(self.cue_centre))
        if (self.cue_centre is None) != (self.cue_scale is None) or (
            self.cue_centre is not None and len(self.cue_centre) != len(self.cue_scale or ())
        ):
            raise ConfigError("patchnet cue centre and scale must come together, equally long")
        for i, (wt, bs) in enumerate(self.dense):
            if wt.ndim != 2 or wt.shape[0] != width or bs.shape != (wt.shape[1],):
                raise ConfigError(f"patchnet dense {i}: bad shape {wt.shape}")
            width = wt.shape[1]
        if width != 1:
            raise ConfigError("patchnet must end in one logit")

    def cue_input(self, cues: npt.NDArray[np.float64]) -> Floats32:
        """The cues (N, len(FEATURES)) as the dense layers take them."""
        if self.cue_centre is None or self.cue_scale is None:
            return np.zeros((len(cues), 0), np.float32)
        return scale_cues(cues, self.cue_centre, self.cue_scale)

    def logits(
        self, x: Floats32, cues: npt.NDArray[np.float64] | None = None
    ) -> npt.NDArray[np.float64]:
        """One logit per row of ``x`` (N, len(CHANNELS), INPUT_SIDE, INPUT_SIDE); ``cues``
        (N, len(FEATURES)) when the network takes them."""
        h = np.ascontiguousarray(x, np.float32)
        for i, (wt, bs) in enumerate(self.convs):
            h = _conv3(h, wt, bs)
            if i in self.pool_after:
                h = _pool2(h)
        pooled = [h.max(axis=(2, 3)), h.mean(axis=(2, 3))]
        if self.cue_centre is not None:
            if cues is None:
                raise ConfigError("this patch network needs the candidates' cues")
            pooled.append(self.cue_input(cues))
        z = np.concatenate(pooled, axis=1)
        for i, (wt, bs) in enumerate(self.dense):
            z = z @ wt + bs
            if i < len(self.dense) - 1:
                z = np.maximum(z, 0.0)
        out: npt.NDArray[np.float64] = z[:, 0].astype(np.float64)
        return out

    def to_dict(self) -> dict[str, object]:
        """Plain lists (JSON): the layers' shapes and float32 values, row-major."""

        def layer(wt: Floats32, bs: Floats32) -> dict[str, object]:
            return {
                "shape": list(wt.shape),
                "weight": wt.ravel().tolist(),
                "bias": bs.tolist(),
            }

        check = {} if self.check is None else {"check": [self.check[0], list(self.check[1])]}
        cues = (
            {}
            if self.cue_centre is None
            else {"cue_centre": list(self.cue_centre), "cue_scale": list(self.cue_scale or ())}
        )
        return {
            **check,
            **cues,
            "channels": list(CHANNELS),
            "input_side": INPUT_SIDE,
            "pool_after": list(self.pool_after),
            "convs": [layer(*c) for c in self.convs],
            "dense": [layer(*d) for d in self.dense],
        }

    @classmethod
    def from_dict(cls, data: object) -> PatchNet:
        """The network :meth:`to_dict` wrote; ConfigError when it is not one."""
        if not isinstance(data, dict):
            raise ConfigError("a patch network must be a mapping")
        if list(data.get("channels", [])) != list(CHANNELS) or data.get("input_side") != INPUT_SIDE:
            raise ConfigError(f"a patch network must take {list(CHANNELS)}, {INPUT_SIDE} px")

        def layers(key: str) -> tuple[Layer, ...]:
            out = []
            for item in data[key]:
                shape = tuple(int(k) for k in item["shape"])
                wt = np.array(item["weight"], np.float32)
                if wt.size != math.prod(shape):
                    raise ConfigError(f"patch network {key}: {wt.size} weights for {shape}")
                out.append((wt.reshape(shape), np.array(item["bias"], np.float32)))
            return tuple(out)

        try:
            pool = tuple(int(k) for k in data.get("pool_after", []))
            raw = data.get("check")
            check = None if raw is None else (int(raw[0]), tuple(float(v) for v in raw[1]))
            centre, scale = data.get("cue_centre"), data.get("cue_scale")
            return cls(
                layers("convs"),
                layers("dense"),
                pool,
                check,
                None if centre is None else tuple(float(v) for v in centre),
                None if scale is None else tuple(float(v) for v in scale),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"bad patch network: {exc}") from None

    def frame_logits(
        self,
        bgr: U8,
        found: Sequence[SpotDetection],
        geometry: Geometry | None,
        cues: npt.NDArray[np.float64] | None = None,
    ) -> npt.NDArray[np.float64]:
        """The logit of each candidate in the frame ``bgr``."""
        pixels, height = raw_patches(bgr, found, geometry)
        return self.logits(network_input(pixels, height), cues)
