"""The verification stage: physical cues of a laser spot, weighed by small boosted trees.

Every candidate that passed the pixel and blob stages is described by measurements of the
frame around it (a 33 x 33 px patch, float32, vectorised over all candidates; radii in px from
the candidate's pixel: core <= 1.5, rings 1.5-3, 3-5, 5-8, the surround 8-12, the outer ring
12-16):

- red excess R - max(G, B): at the core, in each ring and at most within 5 px, each minus the
  surround's median: a laser spot is far brighter than its surround in red than in the other
  channels, its red halo is a few millimetres wide and falls off radially; a white glint or
  a sunlit patch has no red excess, a uniform red object has no falloff;
- V (max of B, G, R) at the core and in each ring relative to the surround (the radial
  falloff), its contrast and the surround's spread (interquartile);
- how red the surround and the outer ring are (the share of pixels with R > 1.25 max(G, B)
  and R > 60/255): a glint on a glossy red object or the robot's red parts sit inside a
  large uniform red region; a spot on a red-white rug edge touches red on one side only;
- the core's and the surround's B, G, R and the core's chroma, the share of clipped core
  pixels, G and B at the core over the surround (they rise only when the sensor saturates);
- texture: the mean absolute difference of neighbouring pixels in V and in red excess over
  the surround (carpet, terrazzo, JPEG blocks);
- the red and the bright areas of the patch, how uneven V is between its four quadrants
  (a spot on a material edge or a stripe);
- the blob's log area, circularity and V; with depth its metric diameter (mm); with depth and
  the camera mount its height above the floor plane (mm) and the share of the patch whose
  depth is more than 3 cm off the floor plane (a glint on an object, an LED on a device);
  the depth's spread over the patch. A cue that cannot be measured (no depth, no mount) is
  -1, and ``has_depth`` says whether there was depth at the spot;
- where the candidate came from (:mod:`.peaks`): a peak proposal (its area and circularity
  are those of a 5 x 5 box, not of a blob), and whether it is the default pipeline's own
  detection (on this project's own frames that one is nearly always the spot);
- what the spot sits on, measurable without depth (session 7, against standby LEDs in plain
  photos): how much darker than the surround the ring 2-6 px is at its darkest tenth (an LED
  sits in a dark housing or bezel; a spot's halo only adds light), and a far ring 20-32 px
  out (every second pixel) against the surround 8-12 px: its texture, the ratio of the
  surround's texture to it, and the steps in median colour and V between the two (an LED is
  on a device face, smooth and of another colour than the floor around the device; a spot
  lies on one floor, the same texture near and far, unless it is on a material edge).

The model (:data:`DEFAULT_VERIFIER_PATH`, plain arrays in ``verifier.json`` next to this
module, no pickle, no scikit-learn at run time) is an ensemble of shallow gradient-boosted
decision trees trained by ``tests/detection/corpus/train_verifier.py``; its score (0..1) ranks
the candidates and a candidate below ``threshold`` is refused. A model file may carry a second
ensemble for frames with depth (:attr:`Verifier.depth_model`, with thresholds of its own;
frames without depth are then judged by the first); the shipped one has none. Both detectors call
:func:`verify` on the same candidates, so they stay equal.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import SpotDetection
from virtual_borders.detection.peaks import PAPER, PEAK
from virtual_borders.detection.stages import Geometry
from virtual_borders.errors import ConfigError

__all__ = [
    "DEFAULT_VERIFIER_PATH",
    "FEATURES",
    "Verifier",
    "candidate_features",
    "default_verifier",
    "load_verifier",
    "verify",
]

FEATURES = (
    "red_excess",
    "excess_1",
    "excess_2",
    "excess_3",
    "near_excess",
    "value_contrast",
    "falloff_1",
    "falloff_2",
    "falloff_3",
    "surround_spread",
    "surround_red",
    "outer_red",
    "core_b",
    "core_g",
    "core_r",
    "ring_b",
    "ring_g",
    "ring_r",
    "core_chroma",
    "core_clipped",
    "core_excess_g",
    "core_excess_b",
    "texture_value",
    "texture_excess",
    "red_area",
    "bright_area",
    "quadrant_spread",
    "log_area",
    "circularity",
    "value",
    "has_depth",
    "diameter_mm",
    "height_mm",
    "off_floor_share",
    "depth_spread",
    "from_peak",
    "paper_pick",
    "dark_ring",
    "far_texture",
    "texture_ratio",
    "far_colour_step",
    "far_value_step",
)
MODEL_KIND = "gradient_boosted_trees"
PATCH_RADIUS_PX = 16
#: a patch pixel whose depth puts it more than this far (m) off the floor plane is "off floor"
OFF_FLOOR_M = 0.03
UNKNOWN = -1.0

_OFF = np.arange(-PATCH_RADIUS_PX, PATCH_RADIUS_PX + 1)
_R = np.hypot(_OFF[None, :], _OFF[:, None])
_DU = np.broadcast_to(_OFF[None, :], _R.shape).ravel()
_DV = np.broadcast_to(_OFF[:, None], _R.shape).ravel()
_CORE = (_R <= 1.5).ravel()


def _annulus(inner_px: float, outer_px: float) -> npt.NDArray[np.bool_]:
    out: npt.NDArray[np.bool_] = (np.greater(_R, inner_px) & np.less_equal(_R, outer_px)).ravel()
    return out


_RINGS = (_annulus(1.5, 3.0), _annulus(3.0, 5.0), _annulus(5.0, 8.0))
_RING = _annulus(8.0, 12.0)
_OUTER = _annulus(12.0, PATCH_RADIUS_PX)
_NEAR = (_R <= 5.0).ravel()
_HOUSING = _annulus(2.0, 6.0)
#: the far ring 20-32 px out, every second pixel, and the right and lower neighbour of each
FAR_INNER_PX, FAR_OUTER_PX = 20.0, 32.0
_FAR_OFF = np.arange(-int(FAR_OUTER_PX), int(FAR_OUTER_PX) + 1, 2)
_FAR_R = np.hypot(_FAR_OFF[None, :], _FAR_OFF[:, None])
_FAR_SEL = (_FAR_R > FAR_INNER_PX) & (_FAR_R <= FAR_OUTER_PX)
_FAR_DU = np.broadcast_to(_FAR_OFF[None, :], _FAR_R.shape)[_FAR_SEL]
_FAR_DV = np.broadcast_to(_FAR_OFF[:, None], _FAR_R.shape)[_FAR_SEL]
_QUADRANTS = tuple(
    (((_R > 3.0) & (_R <= 8.0)).ravel() & q)
    for q in (
        (_DU > 0) & (_DV >= 0),
        (_DU <= 0) & (_DV > 0),
        (_DU < 0) & (_DV <= 0),
        (_DU >= 0) & (_DV < 0),
    )
)
Floats = npt.NDArray[np.float64]
Ints = npt.NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class Verifier:
    """Boosted decision trees over :data:`FEATURES`: score = sigmoid(bias + the sum over the
    trees of the value of the leaf each candidate reaches).

    Each tree is a list of nodes: ``feature[k]`` (index into FEATURES, -1 for a leaf),
    ``split[k]`` (go to ``left[k]`` when the feature is <= split, else ``right[k]``) and
    ``value[k]`` (a leaf's contribution to the logit).

    Attributes:
        trees: one (feature, split, left, right, value) tuple of node lists per tree.
        bias: the logit before any tree.
        threshold: a candidate with score below this (0..1) is refused; 0 keeps every one.
        paper_threshold: the default pipeline's own detection (source :data:`.peaks.PAPER`)
            is refused only below this (0..1; None: ``threshold``, as every other): the
            paper's pipeline is rarely wrong on the floors it was made for.
        depth_model: the trees (and thresholds) for frames with depth, fitted on those alone
            (None: these trees for every frame); these are then the colour-only model.
    """

    trees: tuple[
        tuple[
            tuple[int, ...], tuple[float, ...], tuple[int, ...], tuple[int, ...], tuple[float, ...]
        ],
        ...,
    ]
    bias: float
    threshold: float = 0.5
    paper_threshold: float | None = None
    depth_model: Verifier | None = None
    _arrays: tuple[Ints, Floats, Ints, Ints, Floats] = field(init=False, repr=False)
    _depth: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0 or not math.isfinite(self.bias):
            raise ConfigError("verifier threshold must be in [0, 1] and its bias finite")
        if self.paper_threshold is not None and not 0.0 <= self.paper_threshold <= 1.0:
            raise ConfigError("verifier paper_threshold must be in [0, 1]")
        width = max((len(t[0]) for t in self.trees), default=1)
        n = len(self.trees)
        feat = np.full((n, width), -1, np.int64)
        split = np.zeros((n, width))
        left = np.zeros((n, width), np.int64)
        right = np.zeros((n, width), np.int64)
        value = np.zeros((n, width))
        for i, (f, s, lo, hi, v) in enumerate(self.trees):
            m = len(f)
            if not m or not len(s) == len(lo) == len(hi) == len(v) == m:
                raise ConfigError(f"verifier tree {i}: node lists of different lengths")
            feat[i, :m], split[i, :m], value[i, :m] = f, s, v
            left[i, :m], right[i, :m] = lo, hi
        inner = feat >= 0
        if (feat >= len(FEATURES)).any():
            raise ConfigError(f"verifier trees must use feature indices < {len(FEATURES)}")
        if ((left < 0) | (left >= width) | (right < 0) | (right >= width))[inner].any():
            raise ConfigError("verifier tree children out of range")
        left[~inner] = np.broadcast_to(np.arange(width), (n, width))[~inner]
        right[~inner] = left[~inner]  # a leaf stays where it is
        if not (np.isfinite(split).all() and np.isfinite(value).all()):
            raise ConfigError("verifier splits and values must be finite")
        object.__setattr__(self, "_arrays", (feat, split, left, right, value))
        object.__setattr__(self, "_depth", _tree_depth(feat, left, right))

    def scores(self, features: Floats) -> Floats:
        """Score (0..1) of each row of ``features`` (N, len(FEATURES))."""
        from virtual_borders.detection import kernels  # numba: imported when first needed

        x = np.ascontiguousarray(features, dtype=np.float64)
        leaves = kernels.leaf_values(x, *self._arrays)  # compiled walk of every tree
        logit = self.bias + leaves.sum(axis=1)  # numpy's sum, as before: the same bits
        out: Floats = 1.0 / (1.0 + np.exp(-np.clip(logit, -50, 50)))
        return out

    def for_geometry(self, geometry: Geometry | None) -> Verifier:
        """The model for a frame of ``geometry``: :attr:`depth_model` when the frame has
        depth and there is one, else these trees."""
        if self.depth_model is not None and geometry is not None and geometry.depth is not None:
            return self.depth_model
        return self

    def limits(self, n: int, sources: Sequence[int] | None) -> list[float]:
        """The score each of ``n`` candidates (of ``sources``, None: all blobs) must reach."""
        if sources is None or self.paper_threshold is None:
            return [self.threshold] * n
        paper = min(self.threshold, self.paper_threshold)
        return [paper if s == PAPER else self.threshold for s in sources]

    def to_dict(self) -> dict[str, object]:
        return {
            "kind": MODEL_KIND,
            "features": list(FEATURES),
            "bias": self.bias,
            "threshold": self.threshold,
            **({} if self.paper_threshold is None else {"paper_threshold": self.paper_threshold}),
            **({} if self.depth_model is None else {"depth_model": self.depth_model.to_dict()}),
            "trees": [
                {
                    "feature": list(f),
                    "split": list(s),
                    "left": list(lo),
                    "right": list(hi),
                    "value": list(v),
                }
                for f, s, lo, hi, v in self.trees
            ],
        }

    @classmethod
    def from_dict(cls, data: object) -> Verifier:
        if not isinstance(data, dict):
            raise ConfigError("a verifier must be a mapping")
        if data.get("kind") != MODEL_KIND:
            raise ConfigError(f"a verifier must be of kind {MODEL_KIND!r}")
        if list(data.get("features", [])) != list(FEATURES):
            raise ConfigError(f"verifier features must be {list(FEATURES)}")
        try:
            trees = tuple(
                (
                    tuple(int(x) for x in t["feature"]),
                    tuple(float(x) for x in t["split"]),
                    tuple(int(x) for x in t["left"]),
                    tuple(int(x) for x in t["right"]),
                    tuple(float(x) for x in t["value"]),
                )
                for t in data["trees"]
            )
            paper = data.get("paper_threshold")
            depth = data.get("depth_model")
            if isinstance(depth, dict) and "depth_model" in depth:
                raise ConfigError("a verifier's depth model cannot have a depth model")
            return cls(
                trees,
                float(data["bias"]),
                float(data.get("threshold", 0.5)),
                None if paper is None else float(paper),
                None if depth is None else cls.from_dict(depth),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"bad verifier: {exc}") from None


def _tree_depth(feat: Ints, left: Ints, right: Ints) -> int:
    """The longest root-to-leaf path over all trees (ConfigError for a cycle)."""
    deepest = 0
    for f, lo, hi in zip(feat.tolist(), left.tolist(), right.tolist(), strict=True):
        stack = [(0, 0)]
        while stack:
            node, depth = stack.pop()
            if depth > len(f):
                raise ConfigError("a verifier tree has a cycle")
            if f[node] < 0:
                deepest = max(deepest, depth)
            else:
                stack += [(lo[node], depth + 1), (hi[node], depth + 1)]
    return deepest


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
    bgr: npt.NDArray[np.uint8],
    found: list[SpotDetection],
    geometry: Geometry | None = None,
    sources: Sequence[int] | None = None,
) -> Floats:
    """(N, len(FEATURES)) measurements of each candidate in the frame ``bgr``; every value
    finite (a cue that cannot be measured is -1). ``sources``: where each candidate came
    from (:data:`.peaks.BLOB`, ``PEAK`` or ``PAPER``; None: all blobs)."""
    h, w = bgr.shape[:2]
    us = np.array([math.floor(d.u + 0.5) for d in found], np.int64)
    vs = np.array([math.floor(d.v + 0.5) for d in found], np.int64)
    cols = np.clip(us[:, None] + _OFF[None, :], 0, w - 1)
    rows = np.clip(vs[:, None] + _OFF[None, :], 0, h - 1)
    pixels = bgr[rows[:, :, None], cols[:, None, :]].reshape(len(found), -1, 3)
    # channel-major (3, N, pixels), contiguous: B, G, R of each candidate's patch
    bgr_patch = np.ascontiguousarray(np.moveaxis(pixels, -1, 0), np.float32) / np.float32(255.0)
    source = np.zeros(len(found)) if sources is None else np.asarray(sources, np.float64)
    colour, value, ring_v = _colour_cues(bgr_patch)
    feats = np.concatenate(
        [
            colour,
            _blob_cues(found),
            _depth_cues(found, rows, cols, geometry),
            np.stack([source == PEAK, source == PAPER], axis=1).astype(np.float64),
            _context_cues(bgr, us, vs, colour, value=value, ring_v=ring_v),
        ],
        axis=1,
    ).astype(np.float64)
    out: Floats = np.nan_to_num(feats, nan=UNKNOWN, posinf=1e6, neginf=-1e6)
    return out


def _colour_cues(
    patch: npt.NDArray[np.float32],
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """The colour cues of each candidate's patch, with the patch's V and the surround's
    median V (which :func:`_context_cues` reads too)."""
    b, g, r = patch[0], patch[1], patch[2]
    gb = np.maximum(g, b)
    value = np.maximum(gb, r)
    excess = r - gb
    ring_stack = np.stack(
        [value[:, _RING], excess[:, _RING], b[:, _RING], g[:, _RING], r[:, _RING]]
    )
    ring_median_v, ring_excess, ring_b, ring_g, ring_r = np.median(ring_stack, axis=-1)
    q75, q25 = np.percentile(ring_stack[0], [75, 25], axis=-1)
    core_v = value[:, _CORE].mean(axis=1)
    core_excess = excess[:, _CORE].mean(axis=1) - ring_excess
    denom = np.maximum(core_v - ring_median_v, 1e-3)
    red = (r > 1.25 * gb) & (r > 60 / 255)
    core_bgr = np.stack([b[:, _CORE].mean(axis=1), g[:, _CORE].mean(axis=1), core_v * 0], axis=1)
    core_bgr[:, 2] = r[:, _CORE].mean(axis=1)
    top, bottom = core_bgr.max(axis=1), core_bgr.min(axis=1)
    side = 2 * PATCH_RADIUS_PX + 1
    quads = np.stack([value[:, q].mean(axis=1) for q in _QUADRANTS], axis=1)
    half = ring_excess + 0.5 * np.maximum(core_excess, 0.02)
    cues = [
        core_excess,
        *(excess[:, ring].mean(axis=1) - ring_excess for ring in _RINGS),
        excess[:, _NEAR].max(axis=1) - ring_excess,
        core_v - ring_median_v,
        *((value[:, ring].mean(axis=1) - ring_median_v) / denom for ring in _RINGS),
        q75 - q25,
        red[:, _RING].mean(axis=1),
        red[:, _OUTER].mean(axis=1),
        core_bgr[:, 0],
        core_bgr[:, 1],
        core_bgr[:, 2],
        ring_b,
        ring_g,
        ring_r,
        (top - bottom) / np.maximum(top, 1e-3),
        (value[:, _CORE] >= 250 / 255).mean(axis=1),
        core_bgr[:, 1] - ring_g,
        core_bgr[:, 0] - ring_b,
        _texture(value.reshape(-1, side, side)),
        _texture(excess.reshape(-1, side, side)),
        (excess > half[:, None]).mean(axis=1),
        (value >= core_v[:, None] - 0.1).mean(axis=1),
        quads.max(axis=1) - quads.min(axis=1),
    ]
    return np.stack(cues, axis=1).astype(np.float32), value, ring_median_v


_SIDE = 2 * PATCH_RADIUS_PX + 1
_RING2 = _RING.reshape(_SIDE, _SIDE)
_RING_DX = (_RING2[:, 1:] & _RING2[:, :-1]).ravel()
_RING_DY = (_RING2[1:, :] & _RING2[:-1, :]).ravel()


def _texture(img: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
    """Mean absolute difference of horizontal and vertical neighbours over the surround."""
    n = img.shape[0]
    dx = np.abs(img[:, :, 1:] - img[:, :, :-1]).reshape(n, -1)[:, _RING_DX]
    dy = np.abs(img[:, 1:, :] - img[:, :-1, :]).reshape(n, -1)[:, _RING_DY]
    out: npt.NDArray[np.float32] = 0.5 * (dx.mean(axis=1) + dy.mean(axis=1))
    return out


def _far_pixels(
    bgr: npt.NDArray[np.uint8], us: Ints, vs: Ints, du: int, dv: int
) -> npt.NDArray[np.uint8]:
    """(N, far samples, 3) B, G, R of the far ring around each candidate, shifted by
    (du, dv) px (clipped to the frame)."""
    h, w = bgr.shape[:2]
    cols = np.clip(us[:, None] + _FAR_DU[None, :] + du, 0, w - 1)
    rows = np.clip(vs[:, None] + _FAR_DV[None, :] + dv, 0, h - 1)
    out: npt.NDArray[np.uint8] = bgr.reshape(-1, 3)[rows * w + cols]
    return out


def _context_cues(
    bgr: npt.NDArray[np.uint8],
    us: Ints,
    vs: Ints,
    colour: npt.NDArray[np.float32],
    *,
    value: npt.NDArray[np.float32],
    ring_v: npt.NDArray[np.float32],
) -> Floats:
    """dark_ring, far_texture, texture_ratio, far_colour_step, far_value_step, from the
    frame and what :func:`_colour_cues` measured (its cues, the patch's V, the surround's
    median V)."""
    ring = colour[:, [FEATURES.index(n) for n in ("ring_b", "ring_g", "ring_r")]].astype(np.float64)
    dark = np.percentile(value[:, _HOUSING], 10, axis=-1) - ring_v
    far = _far_pixels(bgr, us, vs, 0, 0)
    far_v, right, below = (
        np.maximum(np.maximum(p[..., 0], p[..., 1]), p[..., 2]).astype(np.int16)
        for p in (far, _far_pixels(bgr, us, vs, 1, 0), _far_pixels(bgr, us, vs, 0, 1))
    )
    far_texture = (np.abs(right - far_v).mean(axis=1) + np.abs(below - far_v).mean(axis=1)) / (
        2.0 * 255.0
    )
    near_texture = colour[:, FEATURES.index("texture_value")].astype(np.float64)
    floor = 1.0 / 255.0
    ratio = np.log((near_texture + floor) / (far_texture + floor))
    far_bgr = np.median(far, axis=1) / 255.0
    step = np.abs(far_bgr - ring).sum(axis=1)
    far_step = np.median(far_v, axis=1) / 255.0 - ring_v
    out: Floats = np.stack([dark, far_texture, ratio, step, far_step], axis=1).astype(np.float64)
    return out


def _blob_cues(found: list[SpotDetection]) -> Floats:
    return np.array(
        [
            [
                math.log(max(d.area_px, 1.0)),
                d.circularity,
                d.value / 255.0,
                float(d.depth_m is not None),
                1000.0 * d.diameter_m if d.diameter_m is not None else UNKNOWN,
            ]
            for d in found
        ],
        np.float64,
    ).reshape(len(found), 5)


def _depth_cues(
    found: list[SpotDetection], rows: Ints, cols: Ints, geometry: Geometry | None
) -> Floats:
    """height_mm, off_floor_share, depth_spread (each -1 when it cannot be measured)."""
    n = len(found)
    out = np.full((n, 3), UNKNOWN)
    if geometry is None or geometry.depth is None or geometry.camera_info is None:
        return out
    depth = geometry.depth[rows[:, :, None], cols[:, None, :]].reshape(n, -1)
    z = depth.astype(np.float32) * np.float32(0.001 if depth.dtype == np.uint16 else 1.0)
    with np.errstate(invalid="ignore"):
        valid = (z >= 0.1) & (z <= 10.0)  # NaN fails both
    count = valid.sum(axis=1)
    enough = count >= 8
    ordered = np.sort(np.where(valid, z, np.inf), axis=1)  # the valid depths first
    last = np.maximum(count - 1, 0)
    q25, q50, q75 = (
        np.take_along_axis(ordered, (q * last)[:, None].astype(np.int64), axis=1)[:, 0]
        for q in (0.25, 0.5, 0.75)
    )
    with np.errstate(invalid="ignore"):
        out[:, 2] = np.where(enough, (q75 - q25) / np.maximum(q50, 0.1), UNKNOWN)
    mount, info = geometry.mount, geometry.camera_info
    if mount is None:
        return out
    r = mount.rotation_optical_to_base[2]
    spot_z = np.array([d.depth_m if d.depth_m is not None else np.nan for d in found])
    u = np.array([d.u for d in found])
    v = np.array([d.v for d in found])
    lift = r[0] * (u - info.cx) / info.fx + r[1] * (v - info.cy) / info.fy + r[2]
    out[:, 0] = np.where(np.isfinite(spot_z), 1000.0 * np.abs(spot_z * lift + mount.z_m), UNKNOWN)
    du = (r[0] * (cols[:, None, :] - info.cx) / info.fx).astype(np.float32)
    dv = (r[1] * (rows[:, :, None] - info.cy) / info.fy + r[2]).astype(np.float32)
    with np.errstate(invalid="ignore"):
        height = z * (du + dv).reshape(n, -1) + np.float32(mount.z_m)
        off = (valid & (np.abs(height) > OFF_FLOOR_M)).sum(axis=1)
    out[:, 1] = np.where(enough, off / np.maximum(count, 1), UNKNOWN)
    return out


def verify(
    bgr: npt.NDArray[np.uint8],
    found: list[SpotDetection],
    verifier: Verifier | None,
    geometry: Geometry | None = None,
    sources: Sequence[int] | None = None,
) -> list[SpotDetection]:
    """The candidates whose score reaches the threshold, with their score, best first (ties:
    brighter, larger, upper-left); without a verifier, ``found`` unchanged. ``sources``: see
    :func:`candidate_features`."""
    if verifier is None or not found:
        return found
    model = verifier.for_geometry(geometry)
    scores = model.scores(candidate_features(bgr, found, geometry, sources))
    limits = model.limits(len(found), sources)
    kept = [
        replace(d, score=float(s))
        for d, s, limit in zip(found, scores.tolist(), limits, strict=True)
        if s >= limit
    ]
    return sorted(kept, key=lambda d: (-(d.score or 0.0), -d.value, -d.area_px, d.v, d.u))


def default_verifier() -> Verifier:
    """The shipped model (``verifier.json`` next to this module), read once."""
    return _default()
