"""Fit the detector's thresholds to one camera and floor from frames of the user's own pointer.

0. Frames wider than the detector's ``working_width_px`` are reduced to it first (the
   detector does the same, :mod:`.scale`), so the thresholds fitted are those of that width.
1. Label: in each frame with the pointer, find the spot where it is unambiguous. With three
   frames or more the floor is the per-pixel median of all of them and the spot is the
   strongest rise of red (R, and R over the other channels) above it (the spot moves, the floor
   does not); with fewer, the strongest red in the frame. A frame whose strongest peak is not
   ``min_peak_ratio`` times the next one (15 px away or more) is left out.
2. Split: a ``held_back_fraction`` of the labelled frames (and of the negatives) is kept aside,
   chosen by ``seed``.
3. Fit: coordinate descent over the pixel and blob thresholds (:data:`KNOBS`), two passes,
   maximising hits - ``false_positive_cost`` x false detections on the other frames; a change
   is kept only when it strictly helps.
4. Report precision and recall on the held-back frames, before and after.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.config import DEFAULT_CONFIG, DetectorConfig
from virtual_borders.detection.detector import LaserSpotDetector
from virtual_borders.detection.scale import to_working
from virtual_borders.errors import ConfigError, DetectionError

__all__ = ["KNOBS", "Calibration", "CalibrationConfig", "calibrate", "find_spots"]

Frame = npt.NDArray[np.uint8]

#: The thresholds calibration may change, with the values it tries.
KNOBS: dict[str, tuple[float, ...]] = {
    "min_value": (150, 170, 190, 200, 215, 230, 245),
    "local_offset": (8, 12, 16, 20, 25, 30, 40),
    "min_saturation": (10, 20, 30, 50, 80),
    "min_colour_value": (60, 100, 140),
    "core_min_value": (220, 235, 250),
    "clipped_hue_margin": (3, 6, 10, 15),
    "min_colour_fraction": (0.0, 0.05, 0.15, 0.3),
    "min_circularity": (0.1, 0.2, 0.35, 0.5),
    "max_area_px": (300.0, 900.0, 3000.0),
}
_FLOAT_KNOBS = {"min_colour_fraction", "min_circularity", "max_area_px"}


@dataclass(frozen=True)
class CalibrationConfig:
    """Knobs of :func:`calibrate`.

    Attributes:
        held_back_fraction: share (0..1) of the frames kept aside for the report.
        seed: the split's random seed.
        hit_px: a detection within this many pixels of the labelled spot is a hit.
        min_peak_ratio: the spot must be this many times stronger than the next peak.
        min_peak: the spot's red rise must reach this (8-bit units).
        false_positive_cost: one false detection costs this many hits.
        passes: rounds of coordinate descent.
    """

    held_back_fraction: float = 0.25
    seed: int = 0
    hit_px: float = 3.0
    min_peak_ratio: float = 1.5
    min_peak: float = 25.0
    false_positive_cost: float = 3.0
    passes: int = 2


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` found.

    Attributes:
        config: the fitted configuration.
        changes: field -> (old, new) for every threshold it changed.
        before, after: (precision, recall) on the held-back frames with the starting and the
            fitted configuration.
        labelled: frames with the pointer in which the spot was found (of all given).
        held_back: (frames with the pointer, negatives) in the held-back part.
    """

    config: DetectorConfig
    changes: dict[str, tuple[object, object]]
    before: tuple[float, float]
    after: tuple[float, float]
    labelled: tuple[int, int]
    held_back: tuple[int, int]


def _red_score(frame: Frame) -> npt.NDArray[np.float32]:
    f = frame.astype(np.float32)
    b, g, r = f[..., 0], f[..., 1], f[..., 2]
    return r + (r - np.maximum(g, b))


def find_spots(
    frames: Sequence[Frame], config: CalibrationConfig
) -> list[tuple[float, float] | None]:
    """The unambiguous spot (u, v) of each frame, or None (see the module docstring)."""
    scores = [_red_score(f) for f in frames]
    if len(frames) >= 3:
        floor = np.median(np.stack(scores), axis=0)
        scores = [s - floor for s in scores]
    return [_peak(np.asarray(cv2.GaussianBlur(s, (0, 0), 1.0), np.float32), config) for s in scores]


def _peak(score: npt.NDArray[np.float32], config: CalibrationConfig) -> tuple[float, float] | None:
    v, u = np.unravel_index(int(np.argmax(score)), score.shape)
    best = float(score[v, u])
    masked = score.copy()
    cv2.circle(masked, (int(u), int(v)), 15, float(masked.min()), -1)
    second = max(float(masked.max()), 1.0)
    if best < config.min_peak or best < config.min_peak_ratio * second:
        return None
    h, w = score.shape
    y0, y1, x0, x1 = max(0, v - 3), min(h, v + 4), max(0, u - 3), min(w, u + 4)
    win = np.maximum(score[y0:y1, x0:x1] - 0.5 * best, 0.0)
    ys, xs = np.mgrid[y0:y1, x0:x1]
    total = float(win.sum())
    return float((xs * win).sum() / total), float((ys * win).sum() / total)


def _merit(
    detector: LaserSpotDetector,
    frames: Sequence[tuple[Frame, tuple[float, float] | None]],
    config: CalibrationConfig,
) -> tuple[int, int, int]:
    """(hits, false detections, spots) over ``frames`` (frame, labelled spot or None)."""
    hits = false = spots = 0
    for frame, spot in frames:
        det = detector.detect(frame)
        spots += spot is not None
        if det is None:
            continue
        if spot is not None and math.hypot(det.u - spot[0], det.v - spot[1]) <= config.hit_px:
            hits += 1
        else:
            false += 1
    return hits, false, spots


def _pr(counts: tuple[int, int, int]) -> tuple[float, float]:
    hits, false, spots = counts
    return (hits / (hits + false) if hits + false else 1.0), (hits / spots if spots else 0.0)


def calibrate(
    positives: Sequence[Frame],
    negatives: Sequence[Frame] = (),
    base: DetectorConfig = DEFAULT_CONFIG,
    config: CalibrationConfig | None = None,
) -> Calibration:
    """Fit ``base``'s thresholds to these frames (DetectionError: no spot found in any frame,
    frames of different sizes, too few frames)."""
    cfg = config or CalibrationConfig()
    everything = [*positives, *negatives]
    if not positives:
        raise DetectionError("calibration needs frames with the pointer's spot")
    if len({f.shape for f in everything}) != 1:
        sizes = sorted({f"{f.shape[1]}x{f.shape[0]}" for f in everything})
        raise DetectionError(f"calibration frames must all have one size, got {', '.join(sizes)}")
    positives, negatives = _working(positives, base), _working(negatives, base)
    spots = find_spots(positives, cfg)
    labelled: list[tuple[Frame, tuple[float, float] | None]] = [
        (f, s) for f, s in zip(positives, spots, strict=True) if s is not None
    ]
    if not labelled:
        raise DetectionError(
            f"no unambiguous laser spot found in any of the {len(positives)} frames"
        )
    rng = np.random.default_rng(cfg.seed)
    pos_train, pos_test = _split(labelled, cfg.held_back_fraction, rng)
    neg_train, neg_test = _split([(f, None) for f in negatives], cfg.held_back_fraction, rng)
    train, test = pos_train + neg_train, pos_test + neg_test
    if not pos_train or not pos_test:
        raise DetectionError(
            f"found the spot in only {len(labelled)} frame(s): need at least 2 to fit and report"
        )
    fitted = _descend(base, train, cfg)
    changes = {
        f.name: (getattr(base, f.name), getattr(fitted, f.name))
        for f in dataclasses.fields(base)
        if getattr(base, f.name) != getattr(fitted, f.name)
    }
    return Calibration(
        fitted,
        changes,
        _pr(_merit(LaserSpotDetector(base), test, cfg)),
        _pr(_merit(LaserSpotDetector(fitted), test, cfg)),
        (len(labelled), len(positives)),
        (len(pos_test), len(neg_test)),
    )


def _working(frames: Sequence[Frame], base: DetectorConfig) -> list[Frame]:
    """The frames at the detector's working width (:mod:`.scale`): the labels, the hit
    distance and the fitted pixel thresholds then mean what they mean at 640 px."""
    return [to_working(f, None, None, None, base.working_width_px).bgr for f in frames]


def _split(
    items: list[tuple[Frame, tuple[float, float] | None]], fraction: float, rng: np.random.Generator
) -> tuple[
    list[tuple[Frame, tuple[float, float] | None]], list[tuple[Frame, tuple[float, float] | None]]
]:
    order = rng.permutation(len(items))
    n_test = round(fraction * len(items))
    test = {int(i) for i in order[:n_test]}
    return (
        [it for i, it in enumerate(items) if i not in test],
        [it for i, it in enumerate(items) if i in test],
    )


def _descend(
    base: DetectorConfig,
    train: list[tuple[Frame, tuple[float, float] | None]],
    cfg: CalibrationConfig,
) -> DetectorConfig:
    def value(c: DetectorConfig) -> float:
        hits, false, _ = _merit(LaserSpotDetector(c), train, cfg)
        return hits - cfg.false_positive_cost * false

    current, best = base, value(base)
    for _ in range(cfg.passes):
        for name, values in KNOBS.items():
            for v in values:
                typed = float(v) if name in _FLOAT_KNOBS else int(v)
                if typed == getattr(current, name):
                    continue
                try:
                    trial = dataclasses.replace(current, **{name: typed})  # type: ignore[arg-type]
                except ConfigError:  # e.g. core_min_value below min_colour_value
                    continue
                score = value(trial)
                if score > best:
                    current, best = trial, score
    return current
