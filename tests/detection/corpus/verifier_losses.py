"""Where the verified path loses the spots of the validation fifth, from the trainer's cache.

``python -m tests.detection.corpus.verifier_losses --cache DIR [--no-depth] [--top N]`` scores
the cached candidates (:mod:`.train_verifier`'s ``samples-*.npz``) of the validation fifth's
corpus frames (seeds 0 mod 5, the frames the shipped model was not fitted on) with the shipped
verifier and its thresholds, and sorts every spot frame into: a hit; no candidate at the spot
(the candidate stage's loss); the spot is the frame's best candidate but scores below the
threshold; a false candidate outranks it. Per class, then the highest-scoring false candidates
(they set the threshold): their class, score and distance from the true spot.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.generate import CLASSES
from tests.detection.corpus.plain import PLAIN_SEEDS
from virtual_borders.detection.verify import FEATURES, default_verifier

__all__ = ["OUTCOMES", "main", "outcomes"]

OUTCOMES = ("hit", "no candidate", "best but below", "outranked", "false elsewhere")


def outcomes(data: tv.Samples, scores: tv.Floats, threshold: float, frames: tv.Ints) -> list[str]:
    """The outcome (:data:`OUTCOMES`) of each spot frame in ``frames``."""
    n = len(data.has_spot)
    best, right = tv.frame_scores(scores, data.y, data.index, n)
    spot = np.full(n, -1.0)
    np.maximum.at(spot, data.index[data.y], scores[data.y])
    out = []
    for f in frames.tolist():
        if right[f] and best[f] >= threshold:
            out.append(OUTCOMES[0])
        elif spot[f] < 0:
            out.append(OUTCOMES[1])
        elif best[f] > spot[f]:
            out.append(OUTCOMES[3] if best[f] >= threshold else OUTCOMES[2])
        else:
            out.append(OUTCOMES[2])
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--no-depth", action="store_true", help="the frames without depth")
    parser.add_argument("--top", type=int, default=12, help="false candidates listed")
    args = parser.parse_args(argv)
    data = tv.collect(1550, 300, args.cache, tv.PLAIN)
    model = default_verifier()
    scores = model.scores(data.x)
    if model.paper_threshold is not None:  # the default's own detection passes from there on
        paper = data.x[:, FEATURES.index("paper_pick")] > 0.5
        lifted = paper & (scores >= model.paper_threshold)
        scores = np.where(lifted, np.maximum(scores, model.threshold), scores)
    plain = data.seed >= PLAIN_SEEDS.start
    sel = (data.seed % 5 == 0) & (data.seed >= 0) & ~plain & (data.depth != args.no_depth)
    best, right = tv.frame_scores(scores, data.y, data.index, len(data.has_spot))
    p, r = tv.pr_at(best[sel], right[sel], data.has_spot[sel], model.threshold)
    spots = int((sel & data.has_spot).sum())
    print(f"{int(sel.sum())} frames, {spots} with a spot: P {p:.3f} R {r:.3f}")
    frames = np.flatnonzero(sel & data.has_spot)
    kinds = [CLASSES[s % len(CLASSES)] for s in data.seed[frames].tolist()]
    counts = Counter(zip(kinds, outcomes(data, scores, model.threshold, frames), strict=True))
    print("| class | " + " | ".join(OUTCOMES[:4]) + " |")
    for kind in [*sorted(set(kinds)), "all"]:
        row = [
            sum(v for (k, o), v in counts.items() if o == name and kind in (k, "all"))
            for name in OUTCOMES[:4]
        ]
        print(f"| {kind} | " + " | ".join(str(v) for v in row) + " |")
    false = np.flatnonzero(~data.y & sel[data.index])
    print("highest-scoring false candidates: score, class, px from the spot")
    for i in false[np.argsort(-scores[false], kind="stable")][: args.top].tolist():
        seed = int(data.seed[data.index[i]])
        print(f"  {scores[i]:.3f} {CLASSES[seed % len(CLASSES)]} {data.err[i]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
