"""The verification stage: physical cues of a laser spot, weighed by a small logistic model.

Every candidate that passed the pixel and blob stages is described by a few measurements of
the frame around it (a 25 x 25 px patch, float32, vectorised over all candidates):

- ``red_excess``: R - max(G, B) at the spot's 3 x 3 core minus the same over the surround
  ring (radius 7-12 px): a laser spot is far brighter than its surround in red than in the
  other channels, a white glint or a sunlit patch is not;
- ``value_contrast``: V at the core minus the ring's median (0..1);
- ``surround_red``: share of the ring's pixels that are themselves red (R > 1.25 max(G, B)
  and R > 60): a glint on a glossy red object or the robot's red parts sit inside a large
  uniform red region, a spot on a red-white rug edge touches red on one side only;
- ``surround_spread``: spread of V over the ring (interquartile, 0..1): a spot lies on a floor,
  an edge of a stripe is half bright, half dark;
- ``falloff``: V at radius 2-4 px relative to the core, and at 4-6 px: a spot's halo falls off
  radially, a uniform red object's does not;
- ``core_excess_g``, ``core_excess_b``: G and B at the core minus the ring (0..1), which rise
  only when the sensor saturates;
- ``log_area``, ``circularity`` of the blob; with depth, ``diameter_mm`` (0 without);
- ``halo_excess``, ``near_excess``: the red excess over radius 2-5 px (mean) and within 5 px
  (max) minus the ring's: the red rim around a white (clipped) core;
- ``core_clipped``: share of the core's pixels with a clipped channel.

The model (:data:`DEFAULT_VERIFIER_PATH`, plain arrays in ``verifier.json`` next to this module, no
pickle) is a logistic regression trained by ``tests/detection/corpus/train_verifier.py`` on the
tuning seeds of the second corpus; its score (0..1) ranks the candidates and a candidate below
``threshold`` is refused. Both detectors call :func:`verify` on the same candidates, so they
stay equal.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import SpotDetection
from virtual_borders.errors import ConfigError

__all__ = [
    "DEFAULT_VERIFIER_PATH",
    "FEATURES",
    "Verifier",
    "candidate_features",
    "default_verifier",
    "load_verifier",
    "n_terms",
    "quadratic_terms",
    "verify",
]

FEATURES = (
    "red_excess",
    "value_contrast",
    "surround_red",
    "surround_spread",
    "falloff_inner",
    "falloff_outer",
    "core_excess_g",
    "core_excess_b",
    "log_area",
    "circularity",
    "diameter_mm",
    "halo_excess",
    "near_excess",
    "core_clipped",
)
PATCH_RADIUS_PX = 12
RING_INNER_PX = 7.0

_OFF = np.arange(-PATCH_RADIUS_PX, PATCH_RADIUS_PX + 1)
_R = np.hypot(_OFF[None, :], _OFF[:, None])
_CORE = (_R <= 1.5).ravel()
_RING = ((_R >= RING_INNER_PX) & (_R <= PATCH_RADIUS_PX)).ravel()
_IN = ((_R >= 2.0) & (_R < 4.0)).ravel()
_MID = ((_R >= 4.0) & (_R < 6.0)).ravel()
_HALO = ((_R >= 2.0) & (_R <= 5.0)).ravel()
_NEAR = (_R <= 5.0).ravel()


@dataclass(frozen=True, eq=False)
class Verifier:
    """A logistic model over :data:`FEATURES`, quadratic in the standardised features
    z = (x - mean) / scale: score = sigmoid(w . q(z) + b), q(z) = (z, z_i z_j for i <= j).

    Attributes:
        weights: one value per term of q (n + n (n + 1) / 2 for n features).
        mean, scale: one value per feature (scale > 0).
        bias: the intercept.
        threshold: a candidate with score below this (0..1) is refused; 0 keeps every one.
    """

    weights: tuple[float, ...]
    mean: tuple[float, ...]
    scale: tuple[float, ...]
    bias: float
    threshold: float = 0.5

    def __post_init__(self) -> None:
        n = len(FEATURES)
        if not len(self.mean) == len(self.scale) == n or len(self.weights) != n_terms(n):
            raise ConfigError(
                f"a verifier needs {n_terms(n)} weights and {n} means and scales ({FEATURES})"
            )
        if not all(s > 0 and math.isfinite(s) for s in self.scale):
            raise ConfigError("verifier scales must be finite and > 0")
        if not 0.0 <= self.threshold <= 1.0:
            raise ConfigError("verifier threshold must be in [0, 1]")

    def scores(self, features: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """Score (0..1) of each row of ``features`` (N, len(FEATURES))."""
        z = (features - np.asarray(self.mean)) / np.asarray(self.scale)
        logit = quadratic_terms(z) @ np.asarray(self.weights) + self.bias
        out: npt.NDArray[np.float64] = 1.0 / (1.0 + np.exp(-np.clip(logit, -50, 50)))
        return out

    def to_dict(self) -> dict[str, object]:
        return {
            "features": list(FEATURES),
            "weights": list(self.weights),
            "mean": list(self.mean),
            "scale": list(self.scale),
            "bias": self.bias,
            "threshold": self.threshold,
        }

    @classmethod
    def from_dict(cls, data: object) -> Verifier:
        if not isinstance(data, dict):
            raise ConfigError("a verifier must be a mapping")
        if list(data.get("features", [])) != list(FEATURES):
            raise ConfigError(f"verifier features must be {list(FEATURES)}")
        try:
            return cls(
                tuple(float(x) for x in data["weights"]),
                tuple(float(x) for x in data["mean"]),
                tuple(float(x) for x in data["scale"]),
                float(data["bias"]),
                float(data.get("threshold", 0.5)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"bad verifier: {exc}") from None


def n_terms(n: int) -> int:
    """Terms of :func:`quadratic_terms` for ``n`` features."""
    return n + n * (n + 1) // 2


def quadratic_terms(z: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(N, n) -> (N, n + n (n + 1) / 2): the features, then every product z_i z_j, i <= j."""
    i, j = np.triu_indices(z.shape[1])
    out: npt.NDArray[np.float64] = np.hstack([z, z[:, i] * z[:, j]])
    return out


def load_verifier(path: Path | str) -> Verifier:
    """A :class:`Verifier` from a JSON file; ConfigError when it is not one."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: cannot read the verifier: {exc}") from None
    return Verifier.from_dict(data)


#: The shipped model's file.
DEFAULT_VERIFIER_PATH = Path(__file__).with_name("verifier.json")


@functools.cache
def _default() -> Verifier:
    return load_verifier(DEFAULT_VERIFIER_PATH)


def candidate_features(
    bgr: npt.NDArray[np.uint8], found: list[SpotDetection]
) -> npt.NDArray[np.float64]:
    """(N, len(FEATURES)) measurements of each candidate in the frame ``bgr``."""
    h, w = bgr.shape[:2]
    us = np.array([math.floor(d.u + 0.5) for d in found], np.int64)
    vs = np.array([math.floor(d.v + 0.5) for d in found], np.int64)
    cols = np.clip(us[:, None] + _OFF[None, :], 0, w - 1)
    rows = np.clip(vs[:, None] + _OFF[None, :], 0, h - 1)
    patch = bgr[rows[:, :, None], cols[:, None, :]].astype(np.float32) / np.float32(255.0)
    patch = patch.reshape(len(found), -1, 3)  # N, pixels, BGR
    b, g, r = patch[..., 0], patch[..., 1], patch[..., 2]
    value = patch.max(axis=-1)
    excess = r - np.maximum(g, b)
    ring_v = value[:, _RING]
    core_v = value[:, _CORE].mean(axis=1)
    ring_median = np.median(ring_v, axis=1)
    q75, q25 = np.percentile(ring_v, [75, 25], axis=1)
    ring_r, ring_gb = r[:, _RING], np.maximum(g, b)[:, _RING]
    surround_red = ((ring_r > 1.25 * ring_gb) & (ring_r > 60 / 255)).mean(axis=1)
    denom = np.maximum(core_v - ring_median, 1e-3)
    ring_excess = np.median(excess[:, _RING], axis=1)
    feats = np.stack(
        [
            excess[:, _CORE].mean(axis=1) - ring_excess,
            core_v - ring_median,
            surround_red,
            q75 - q25,
            (value[:, _IN].mean(axis=1) - ring_median) / denom,
            (value[:, _MID].mean(axis=1) - ring_median) / denom,
            g[:, _CORE].mean(axis=1) - np.median(g[:, _RING], axis=1),
            b[:, _CORE].mean(axis=1) - np.median(b[:, _RING], axis=1),
            np.log([max(d.area_px, 1.0) for d in found]),
            np.array([d.circularity for d in found]),
            np.array([1000.0 * d.diameter_m if d.diameter_m is not None else 0.0 for d in found]),
            excess[:, _HALO].mean(axis=1) - ring_excess,
            excess[:, _NEAR].max(axis=1) - ring_excess,
            (patch[:, _CORE].max(axis=-1) >= 250 / 255).mean(axis=1),
        ],
        axis=1,
    )
    return feats.astype(np.float64)


def verify(
    bgr: npt.NDArray[np.uint8], found: list[SpotDetection], verifier: Verifier | None
) -> list[SpotDetection]:
    """The candidates whose score reaches the threshold, with their score, best first (ties:
    brighter, larger, upper-left); without a verifier, ``found`` unchanged."""
    if verifier is None or not found:
        return found
    scores = verifier.scores(candidate_features(bgr, found))
    kept = [
        replace(d, score=float(s))
        for d, s in zip(found, scores.tolist(), strict=True)
        if s >= verifier.threshold
    ]
    return sorted(kept, key=lambda d: (-(d.score or 0.0), -d.value, -d.area_px, d.v, d.u))


def default_verifier() -> Verifier:
    """The shipped model (``verifier.json`` next to this module), read once."""
    return _default()
