"""A learned ranking of the peak proposals (issue 19, session 10).

The peak proposal (:mod:`.peaks`) finds 1,000-13,000 local maxima of the ring contrast in a
textured frame and keeps the strongest ``max_peaks``; session 9 ranked them by how far a
rise stands out of the rises around it (``peak_texture_px``), which still put the spot of
many a lost frame at rank 20 to 3,700. This module ranks them by a logistic score over cues
that cost a lookup in arrays the proposal has already made (:class:`PeakMaps`): for the
channel the peak came from and for each of the three (red excess R - max(G, B), R, V) the
rise (3 x 3 mean over the ring) and how it stands out of the rises within
``peak_texture_px`` (session 9's score); the share of R's rise that is red excess (a laser
spot lifts R far more than G and B; a glint or a texture grain lifts all three); V at the
peak and in its ring (clipping, a bright floor); how much brighter the peak's own pixel is
than its 3 x 3 box (a 1-2 px spot against a broad rise); the texture level; and the channel.

The model is plain numbers in ``peak_rank.json`` next to this module (feature names, the
centre and scale each feature is standardised by, the weights and the bias), fitted by
``python -m tests.detection.corpus.peak_rank`` on the corpus' tuning seeds (see
``docs/detection/unseen-floors.md``). Both detectors compute the score with the same numpy
operations on the same arrays, so their proposals stay equal bit for bit.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.errors import ConfigError

__all__ = [
    "DEFAULT_PEAK_RANKER_PATH",
    "PEAK_FEATURES",
    "Learned",
    "PeakMaps",
    "PeakRanker",
    "default_peak_ranker",
    "learned_ranking",
    "load_peak_ranker",
    "peak_features",
    "peak_maps",
]

Floats = npt.NDArray[np.float64]
_Index = npt.NDArray[np.int32] | npt.NDArray[np.int64]
_FLOOR_DN = 1.0  # added to a standard deviation or a rise that divides: a flat floor has none

#: the cues of one peak, in the order of :func:`peak_features`' columns
PEAK_FEATURES = (
    "z_own",  # (rise - mean) / (sd + 1) of the rises around it, in its own channel
    "z_red_excess",
    "z_r",
    "z_v",
    "rise_red_excess",  # DN, the 3 x 3 mean over the ring
    "rise_r",
    "rise_v",
    "red_share",  # rise of the red excess / (rise of R + 1)
    "value",  # V at the peak / 255
    "ring_value",  # V's ring mean / 255
    "clipped",  # V at the peak >= 250
    "sharpness",  # log((pixel - ring + 1) / (rise + 1)) in its own channel
    "log_sd_own",  # log(1 + sd of the rises around it), its own channel
    "is_red_excess",
    "is_r",
)


@dataclass(frozen=True, eq=False)
class PeakMaps:
    """The (H, W, 3) arrays of one searched image that the cues are read from: the three
    channels (red excess, R, V; uint8), their ring contrast and ring mean (uint8), and the
    mean and standard deviation of the contrast around each pixel (float32)."""

    channels: npt.NDArray[np.uint8]
    contrast: npt.NDArray[np.uint8]
    rings: npt.NDArray[np.uint8]
    mean: npt.NDArray[np.float32]
    sd: npt.NDArray[np.float32]


def peak_maps(
    channels: npt.NDArray[np.uint8],
    contrast: npt.NDArray[np.uint8],
    rings: npt.NDArray[np.uint8],
    texture: tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]],
) -> PeakMaps:
    """The :class:`PeakMaps` of one image from the proposal's own arrays (all (H, W, 3))."""
    mean, sd = texture
    return PeakMaps(channels, contrast.reshape(channels.shape), rings, mean, sd)


def peak_features(maps: PeakMaps, rows: _Index, cols: _Index, k: int) -> Floats:
    """(N, len(PEAK_FEATURES)) float64 cues of the peaks at (``rows``, ``cols``) of
    channel ``k``."""
    rise = maps.contrast[rows, cols].astype(np.float64)  # (N, 3)
    mean = maps.mean[rows, cols].astype(np.float64)
    sd = maps.sd[rows, cols].astype(np.float64)
    z = (rise - mean) / (sd + _FLOOR_DN)
    level = maps.channels[rows, cols].astype(np.float64)
    ring = maps.rings[rows, cols].astype(np.float64)
    n = len(rows)
    own = np.full(n, k)
    idx = np.arange(n)
    pixel_rise = np.maximum(level[idx, own] - ring[idx, own], 0.0)
    out = np.empty((n, len(PEAK_FEATURES)))
    out[:, 0] = z[idx, own]
    out[:, 1:4] = z
    out[:, 4:7] = rise
    out[:, 7] = rise[:, 0] / (rise[:, 1] + _FLOOR_DN)
    out[:, 8] = level[:, 2] / 255.0
    out[:, 9] = ring[:, 2] / 255.0
    out[:, 10] = level[:, 2] >= 250.0
    out[:, 11] = np.log((pixel_rise + _FLOOR_DN) / (rise[idx, own] + _FLOOR_DN))
    out[:, 12] = np.log1p(sd[idx, own])
    out[:, 13] = float(k == 0)
    out[:, 14] = float(k == 1)
    return out


@dataclass(frozen=True, eq=False)
class PeakRanker:
    """A logistic score over :data:`PEAK_FEATURES`: bias + sum of weight x (feature -
    centre) / scale (its logit; only the order matters).

    Attributes:
        weights, centre, scale: one per feature (scale > 0).
        bias: the logit at the centre.
    """

    weights: tuple[float, ...]
    centre: tuple[float, ...]
    scale: tuple[float, ...]
    bias: float

    def __post_init__(self) -> None:
        n = len(PEAK_FEATURES)
        if not len(self.weights) == len(self.centre) == len(self.scale) == n:
            raise ConfigError(f"a peak ranker needs {n} weights, centres and scales")
        values = (*self.weights, *self.centre, *self.scale, self.bias)
        if not all(math.isfinite(x) for x in values) or min(self.scale) <= 0.0:
            raise ConfigError("a peak ranker's numbers must be finite, its scales > 0")

    def scores(self, features: Floats) -> Floats:
        """The logit of each row of ``features`` (N, len(PEAK_FEATURES))."""
        x = (features - np.asarray(self.centre)) / np.asarray(self.scale)
        out: Floats = x @ np.asarray(self.weights) + self.bias
        return out

    def to_dict(self) -> dict[str, object]:
        return {
            "features": list(PEAK_FEATURES),
            "weights": list(self.weights),
            "centre": list(self.centre),
            "scale": list(self.scale),
            "bias": self.bias,
        }

    @classmethod
    def from_dict(cls, data: object) -> PeakRanker:
        if not isinstance(data, dict) or data.get("features") != list(PEAK_FEATURES):
            raise ConfigError(f"a peak ranker must be a mapping with features {PEAK_FEATURES}")
        try:
            return cls(
                tuple(float(x) for x in data["weights"]),
                tuple(float(x) for x in data["centre"]),
                tuple(float(x) for x in data["scale"]),
                float(data["bias"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"bad peak ranker: {exc}") from None


def load_peak_ranker(path: Path | str) -> PeakRanker:
    """A :class:`PeakRanker` from a JSON file; ConfigError when it is not one."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: cannot read the peak ranker: {exc}") from None
    return PeakRanker.from_dict(data)


#: The shipped ranking's file.
DEFAULT_PEAK_RANKER_PATH = Path(__file__).with_name("peak_rank.json")


@functools.cache
def default_peak_ranker() -> PeakRanker:
    """The shipped ranking (``peak_rank.json`` next to this module), read once."""
    return load_peak_ranker(DEFAULT_PEAK_RANKER_PATH)


#: the arrays the learned ranking reads its cues from, and its model
Learned = tuple[PeakMaps, PeakRanker]


def learned_ranking(
    enabled: bool,
    channels: npt.NDArray[np.uint8],
    contrast: npt.NDArray[np.uint8],
    rings: npt.NDArray[np.uint8],
    texture: tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]] | None,
) -> Learned | None:
    """The arrays and the shipped model of the learned ranking when ``enabled``
    (``DetectorConfig.learned_peak_rank``, which needs the texture: its cues use it), else
    None (the peaks ranked as before)."""
    if not enabled or texture is None:
        return None
    return peak_maps(channels, contrast, rings, texture), default_peak_ranker()
