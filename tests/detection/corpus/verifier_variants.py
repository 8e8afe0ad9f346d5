"""Variants of the verifier's trees on the trainer's cached candidates (issue 19, session 8).

``python -m tests.detection.corpus.verifier_variants --cache DIR [--variants a,b] [--fold K]``
fits the trees as :mod:`.train_verifier` does (same hyper-parameters, labels and weights) on
the frames whose seed is not K mod 5 (default 0: the trainer's validation fifth) and prints,
at the lowest threshold with precision >= 0.975 on that fold's frames with depth (both
generators, as the trainer chooses it), P / R on its corpus frames with depth and colour only
and on its first-generator frames. Variants: ``base`` (as
shipped), ``competition`` (each of a few key cues minus the best of the frame's other
candidates, and its rank in the frame, plus the log of the frame's candidate count),
``spotless_negatives_x2`` (the false candidates of frames without a spot weigh 2),
``depth_only`` (fitted on the frames with depth alone).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.plain import PLAIN_SEEDS
from virtual_borders.detection.verify import FEATURES

__all__ = ["VARIANTS", "competition_cues", "main"]

VARIANTS = ("base", "competition", "spotless_negatives_x2", "depth_only")
KEY_CUES = ("red_excess", "near_excess", "value_contrast", "excess_1", "core_r")


def competition_cues(x: tv.Floats, index: tv.Ints) -> tv.Floats:
    """Per candidate: log(candidates in its frame), then for each of :data:`KEY_CUES` its
    value minus the best other candidate's in the same frame (1 alone) and its rank there."""
    n = int(index.max()) + 1 if len(index) else 0
    cols = [np.log(np.bincount(index, minlength=n)[index])]
    order = np.lexsort((np.arange(len(index)), index))
    starts = np.r_[0, np.flatnonzero(np.diff(index[order])) + 1]
    for name in KEY_CUES:
        f = x[:, FEATURES.index(name)]
        top = np.full(n, -np.inf)
        np.maximum.at(top, index, f)
        is_top = f == top[index]
        second = np.full(n, -np.inf)
        np.maximum.at(second, index, np.where(is_top, -np.inf, f))
        tops = np.bincount(index, weights=is_top.astype(np.float64), minlength=n)
        other = np.where(is_top & (tops[index] == 1), second[index], top[index])
        cols.append(f - np.where(np.isfinite(other), other, f - 1.0))
        ranked = np.lexsort((-f, index))
        position = np.arange(len(f)) - np.repeat(starts, np.diff(np.r_[starts, len(f)]))
        rank = np.zeros(len(f))
        rank[ranked] = position
        cols.append(rank)
    return np.stack(cols, axis=1)


def _fit_scores(x: tv.Floats, y: tv.Bools, weight: tv.Floats, train: tv.Bools) -> tv.Floats:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from sklearn.ensemble import HistGradientBoostingClassifier  # type: ignore[import-untyped]

    model = HistGradientBoostingClassifier(
        max_iter=tv.TREES,
        max_depth=tv.MAX_DEPTH,
        max_leaf_nodes=tv.MAX_LEAVES,
        learning_rate=tv.LEARNING_RATE,
        l2_regularization=tv.L2,
        early_stopping=False,
        random_state=0,
    )
    model.fit(x[train], y[train], sample_weight=weight[train])
    out: tv.Floats = model.predict_proba(x)[:, 1]
    return out


def run(data: tv.Samples, variant: str, fold: int) -> dict[str, float]:
    """The threshold and the fold's figures of one variant."""
    y, weight = tv.training_labels(data)
    frame_val = data.seed % 5 == fold
    train = ~frame_val[data.index] & (weight > 0)
    x = data.x
    if variant == "competition":
        x = np.concatenate([x, competition_cues(data.x, data.index)], axis=1)
    elif variant == "spotless_negatives_x2":
        weight = np.where(~y & ~data.has_spot[data.index], 2.0 * weight, weight)
    elif variant == "depth_only":
        train &= data.depth[data.index]
    scores = _fit_scores(x, y, weight, train)
    best, right = tv.frame_scores(scores, data.y, data.index, len(data.has_spot))
    plain = data.seed >= PLAIN_SEEDS.start
    corpus = (data.seed >= 0) & ~plain
    pick = frame_val & data.depth & ~plain  # as the trainer: both generators, with depth
    chosen = next(
        (
            float(t)
            for t in tv.GRID
            if tv.pr_at(best[pick], right[pick], data.has_spot[pick], float(t))[0]
            >= tv.TARGET_PRECISION
        ),
        0.99,
    )
    out = {"threshold": chosen}
    for name, sel in (
        ("depth", frame_val & corpus & data.depth),
        ("colour", frame_val & corpus & ~data.depth),
        ("first_generator", frame_val & (data.seed < 0)),
    ):
        p, r = tv.pr_at(best[sel], right[sel], data.has_spot[sel], chosen)
        out[f"{name}_p"], out[f"{name}_r"] = round(p, 3), round(r, 3)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--fold", type=int, default=0, help="validation: seeds K mod 5")
    args = parser.parse_args(argv)
    data = tv.collect(1550, 300, args.cache, tv.PLAIN)
    for variant in args.variants.split(","):
        if variant not in VARIANTS:
            parser.error(f"unknown variant {variant!r}: one of {', '.join(VARIANTS)}")
        print(variant, json.dumps(run(data, variant, args.fold)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
