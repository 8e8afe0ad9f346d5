"""Train the detector's verification model on the corpus' tuning seeds (never the held-back).

``python -m tests.detection.corpus.train_verifier [--frames N] [--out PATH]`` renders the
first N tuning frames (default 340) and 300 frames of the first test generator
(``tests/detection/laser_frames.py``), collects every candidate of the pixel and blob stages
of :meth:`DetectorConfig.verified` (the verifier off), with depth and the mount (the robot)
and without (a plain photo), labels each as the spot or not
(:func:`~tests.detection.corpus.evaluate.is_hit`), fits an L2-regularised logistic regression
quadratic in the standardised features (Newton's method, numpy only: deterministic, no seed
needed beyond the frames'), picks the threshold with the best frame-level F1 (precision and
recall of the best-scored candidate per frame), and writes the model as plain JSON arrays
(default: the package's ``verifier.json``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from tests.detection.corpus.evaluate import is_hit
from tests.detection.corpus.generate import TUNING_SEEDS, CorpusFrame, make_frame
from virtual_borders.atomic import write_text_atomic
from virtual_borders.detection import DetectorConfig, LaserSpotDetector
from virtual_borders.detection.verify import (
    FEATURES,
    Verifier,
    candidate_features,
    quadratic_terms,
)

__all__ = ["fit_logistic", "main", "samples", "train"]

L2 = 1e-3
OUT = Path(__file__).resolve().parents[3] / "src/virtual_borders/detection/verifier.json"

Floats = npt.NDArray[np.float64]


def samples(
    frames: Iterable[CorpusFrame], config: DetectorConfig
) -> tuple[Floats, npt.NDArray[np.bool_], npt.NDArray[np.int64], list[bool]]:
    """Features, labels and frame index of every candidate (each frame twice: with depth and
    without), and whether each of those (frame, mode) pairs has a spot."""
    detector = LaserSpotDetector(dataclasses.replace(config, verify=False))
    feats: list[Floats] = []
    labels: list[bool] = []
    index: list[int] = []
    has_spot: list[bool] = []
    for frame in frames:
        for use_depth in (True, False):
            if use_depth:
                found = detector.candidates(frame.bgr, frame.depth, frame.camera, mount=frame.mount)
            else:
                found = detector.candidates(frame.bgr)
            if found:
                feats.append(candidate_features(frame.bgr, found))
                labels += [is_hit(frame, d)[0] for d in found]
                index += [len(has_spot)] * len(found)
            has_spot.append(frame.spot is not None)
    x = np.concatenate(feats) if feats else np.zeros((0, len(FEATURES)))
    return x, np.array(labels, bool), np.array(index, np.int64), has_spot


def fit_logistic(x: Floats, y: npt.NDArray[np.bool_], l2: float = L2) -> tuple[Floats, float]:
    """Weights and bias of an L2-regularised logistic regression (Newton / IRLS)."""
    n, d = x.shape
    a = np.hstack([x, np.ones((n, 1))])
    w = np.zeros(d + 1)
    reg = np.full(d + 1, l2 * n)
    reg[-1] = 0.0
    t = y.astype(np.float64)
    for _ in range(50):
        p = 1.0 / (1.0 + np.exp(-np.clip(a @ w, -50, 50)))
        grad = a.T @ (p - t) + reg * w
        hess = (a * (p * (1 - p))[:, None]).T @ a + np.diag(reg + 1e-9)
        step = np.linalg.solve(hess, grad)
        w -= step
        if float(np.abs(step).max()) < 1e-9:
            break
    return w[:-1], float(w[-1])


def _frame_scores(
    scores: Floats, labels: npt.NDArray[np.bool_], index: npt.NDArray[np.int64], n: int
) -> tuple[Floats, npt.NDArray[np.bool_]]:
    """Per (frame, mode): the best candidate's score (-1 without any) and whether it is the spot."""
    best = np.full(n, -1.0)
    right = np.zeros(n, bool)
    for s, ok, i in zip(scores.tolist(), labels.tolist(), index.tolist(), strict=True):
        if s > best[i]:
            best[i], right[i] = s, ok
    return best, right


def train(frames: list[CorpusFrame], config: DetectorConfig) -> tuple[Verifier, dict[str, float]]:
    """The fitted verifier and its tuning-set figures."""
    x, y, index, has_spot = samples(frames, config)
    mean = x.mean(axis=0)
    scale = np.maximum(x.std(axis=0), 1e-6)
    weights, bias = fit_logistic(quadratic_terms((x - mean) / scale), y)
    model = Verifier(tuple(weights.tolist()), tuple(mean.tolist()), tuple(scale.tolist()), bias)
    best, right = _frame_scores(model.scores(x), y, index, len(has_spot))
    spots = max(1, sum(has_spot))
    chosen, figures, merit = 0.5, {"precision": 0.0, "recall": 0.0}, -1.0
    for threshold in np.linspace(0.01, 0.99, 99):
        shown = best >= threshold
        hits = int((shown & right).sum())
        precision = hits / max(1, int(shown.sum()))
        recall = hits / spots
        score = 2.0 * precision * recall / max(1e-9, precision + recall)  # F1
        if score > merit:
            chosen, figures, merit = (
                float(threshold),
                {"precision": precision, "recall": recall},
                score,
            )
    candidate_recall = len(set(index[y].tolist())) / spots
    figures.update(
        {"threshold": chosen, "candidates": float(len(y)), "candidate_recall": candidate_recall}
    )
    return dataclasses.replace(model, threshold=chosen), figures


def first_generator_frames(n: int) -> list[CorpusFrame]:
    """``n`` frames of the first test generator (seeds 50000..., which its own tests do not
    use) as corpus frames: a second appearance in the training set, so that the model does
    not learn one renderer's look."""
    from tests.detection import laser_frames as lf

    return [
        CorpusFrame(-1, "laser_frames", f.floor, f.bgr, f.depth, lf.CAMERA, lf.MOUNT, f.spot, 1.0)  # type: ignore[arg-type]
        for f in (lf.make_frame(seed) for seed in range(50_000, 50_000 + n))
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=340)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument(
        "--first-generator", type=int, default=300, help="frames of tests/detection/laser_frames"
    )
    args = parser.parse_args(argv)
    frames = [make_frame(seed) for seed in list(TUNING_SEEDS)[: args.frames]]
    frames += first_generator_frames(args.first_generator)
    model, figures = train(frames, DetectorConfig.verified())
    write_text_atomic(args.out, json.dumps(model.to_dict(), indent=1) + "\n")
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
