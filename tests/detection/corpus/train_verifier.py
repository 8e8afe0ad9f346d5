"""Train the detector's verification model on training seeds of the corpus (never the held-back).

``python -m tests.detection.corpus.train_verifier [--extra N] [--first-generator N]
[--plain N] [--cache DIR] [--out PATH]`` takes the corpus' tuning seeds 0-339 and N more
frames of seeds 1,000,000 on (:data:`EXTRA_SEEDS`, disjoint from the held-back
500,000-500,679), frames of the first test generator (``tests/detection/laser_frames.py``,
seeds 50,000 on, which its own tests do not use, so that the simulator's look stays accepted)
and N plain frames (:mod:`.plain`, seeds 3,000,000 on: spots drawn as simply as anybody would,
so that the plainest spot is not refused for looking like neither generator), collects every
candidate of the pixel and blob stages of :meth:`DetectorConfig.verified` (the verifier off),
with depth and the mount (the robot) and without (a plain photo), labels as the spot only the
candidate of each (frame, mode) nearest the true centre among the hits of
:func:`~tests.detection.corpus.evaluate.is_hit` (the other hits, fragments of the spot's flank,
are left out: :data:`FRAGMENT_WEIGHT` 0, :func:`training_labels`), and fits scikit-learn's
``HistGradientBoostingClassifier`` (shallow trees, fixed seed, one thread: the same frames give
the same file) on 4/5 of the frames. The thresholds are chosen on the other fifth's frames
with depth (frames whose seed is 0 mod 5) of the two generators (the plain frames add
breadth; their validation figures are reported but do not set the threshold): the lowest
with frame-level precision (the best-scored candidate of each frame) >=
:data:`TARGET_PRECISION`, and the lowest for the default pipeline's own detection that keeps
it so (:attr:`Verifier.paper_threshold`). The trees are written as plain JSON arrays
(default: the package's ``verifier.json``); detection evaluates them with numpy, no
scikit-learn. ``--cache DIR`` keeps frames (:mod:`.frame_cache`) and features under a folder
outside the repository so that a second run takes seconds.

The shipped ``verifier.json`` (session 7) is what
``python -m tests.detection.corpus.train_verifier --cache DIR`` wrote from session 7's
candidates, byte for byte the same on every run from the same frames (sha256 3d0a1874...).
``--depth-model --base FILE`` keeps FILE's trees for frames without depth and adds trees
fitted on the frames with depth alone (:func:`train_depth`; session 8, not shipped: from the
shipped file and candidates collected with session 8's code, sha256 20b6dcc7...).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import os
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from tests.detection.corpus.evaluate import is_hit
from tests.detection.corpus.frame_cache import cached_frames
from tests.detection.corpus.generate import TUNING_SEEDS, CorpusFrame
from tests.detection.corpus.plain import NO_MOUNT, PLAIN_SEEDS, plain_frames
from virtual_borders.atomic import write_text_atomic
from virtual_borders.detection import DetectorConfig, LaserSpotDetector, SpotDetection
from virtual_borders.detection.stages import Geometry
from virtual_borders.detection.verify import (
    FEATURES,
    Verifier,
    candidate_features,
    load_verifier,
)

__all__ = ["EXTRA_SEEDS", "Samples", "fit", "main", "samples", "train", "train_depth"]

OUT = Path(__file__).resolve().parents[3] / "src/virtual_borders/detection/verifier.json"
EXTRA_SEEDS = range(1_000_000, 1_100_000)
TUNING_USED = range(0, 340)
TARGET_PRECISION = 0.975
#: plain frames (:mod:`.plain`, seeds 3,000,000 on) in the training set by default
PLAIN = 800
TREES, MAX_DEPTH, MAX_LEAVES, LEARNING_RATE, L2 = 200, 4, 12, 0.1, 1.0
#: the training weight of a flank fragment: a candidate within the hit radius of the spot that
#: is not the one nearest its true centre (0: left out of training, 1: a full negative)
FRAGMENT_WEIGHT = 0.0
#: the training weight of a candidate of a frame without depth in the depth model's fit
COLOUR_WEIGHT = 0.0

Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


@dataclasses.dataclass(frozen=True, eq=False)
class Samples:
    """Every candidate's features, label (a hit as the evaluation counts it), distance to the
    true spot (px, inf without one) and the (frame, mode) it came from, and per (frame,
    mode): whether it has a spot, its seed (-1 for the first generator) and whether it had
    depth."""

    x: Floats
    y: Bools
    err: Floats
    index: Ints
    has_spot: Bools
    seed: Ints
    depth: Bools

    def save(self, path: Path) -> None:
        np.savez(path, **{f.name: getattr(self, f.name) for f in dataclasses.fields(self)})

    @classmethod
    def load(cls, path: Path) -> Samples:
        with np.load(path) as data:
            return cls(*(data[f.name] for f in dataclasses.fields(cls)))


#: what :func:`samples` hands each frame's non-empty candidate list to (patch_cache's patches)
CandidateHook = Callable[[CorpusFrame, list[SpotDetection], Geometry], object]


def samples(
    frames: Iterable[CorpusFrame],
    config: DetectorConfig,
    on_candidates: CandidateHook | None = None,
) -> Samples:
    """The candidates of every frame, once with depth and the mount and once without;
    ``on_candidates(frame, found, geometry)`` is called with each non-empty list, in the
    order of the samples' rows."""
    detector = LaserSpotDetector(dataclasses.replace(config, verify=False))
    feats: list[Floats] = []
    labels: list[bool] = []
    errors: list[float] = []
    index: list[int] = []
    has_spot: list[bool] = []
    seeds: list[int] = []
    modes: list[bool] = []
    for frame in frames:
        for use_depth in (True, False):
            if use_depth:
                mount = None if frame.kind.endswith(NO_MOUNT) else frame.mount
                found, sources, geometry = detector.proposed(
                    frame.bgr, frame.depth, frame.camera, mount=mount
                )
            else:
                found, sources, geometry = detector.proposed(frame.bgr)
            if found:
                feats.append(candidate_features(frame.bgr, found, geometry, sources))
                hits = [is_hit(frame, d) for d in found]
                labels += [h for h, _ in hits]
                errors += [e for _, e in hits]
                index += [len(has_spot)] * len(found)
                if on_candidates is not None:
                    on_candidates(frame, found, geometry)
            has_spot.append(frame.spot is not None)
            seeds.append(frame.seed)
            modes.append(use_depth)
    x = np.concatenate(feats) if feats else np.zeros((0, len(FEATURES)))
    return Samples(
        x,
        np.array(labels, bool),
        np.array(errors, np.float64),
        np.array(index, np.int64),
        np.array(has_spot, bool),
        np.array(seeds, np.int64),
        np.array(modes, bool),
    )


def training_labels(
    data: Samples, fragment_weight: float = FRAGMENT_WEIGHT
) -> tuple[Bools, Floats]:
    """The label and weight each candidate is trained with: in each (frame, mode) only the
    hit nearest the true centre is the spot; the other hits (fragments of its flank, which
    the evaluation's radius of max(3 px, 2 sigma) also counts) are negatives of weight
    ``fragment_weight``, so that a fragment never learns to outrank the centre."""
    y = np.zeros(len(data.y), bool)
    weight = np.ones(len(data.y))
    hits = np.flatnonzero(data.y)
    if len(hits):
        order = hits[np.lexsort((data.err[hits], data.index[hits]))]  # by frame, nearest first
        first = np.ones(len(order), bool)
        first[1:] = data.index[order][1:] != data.index[order][:-1]
        y[order[first]] = True
        weight[order[~first]] = fragment_weight
    return y, weight


def fit(x: Floats, y: Bools, trees: int = TREES, weight: Floats | None = None) -> Verifier:
    """Boosted trees (scikit-learn, one thread, fixed seed) as a :class:`Verifier`."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from sklearn.ensemble import HistGradientBoostingClassifier  # type: ignore[import-untyped]

    model = HistGradientBoostingClassifier(
        max_iter=trees,
        max_depth=MAX_DEPTH,
        max_leaf_nodes=MAX_LEAVES,
        learning_rate=LEARNING_RATE,
        l2_regularization=L2,
        early_stopping=False,
        random_state=0,
    )
    model.fit(x, y, sample_weight=weight)
    out = []
    for (tree,) in model._predictors:
        nodes = tree.nodes
        leaf = nodes["is_leaf"].astype(bool)
        out.append(
            (
                tuple(np.where(leaf, -1, nodes["feature_idx"]).astype(int).tolist()),
                tuple(np.where(leaf, 0.0, nodes["num_threshold"]).astype(float).tolist()),
                tuple(np.where(leaf, 0, nodes["left"]).astype(int).tolist()),
                tuple(np.where(leaf, 0, nodes["right"]).astype(int).tolist()),
                tuple(np.where(leaf, nodes["value"], 0.0).astype(float).tolist()),
            )
        )
    bias = float(np.asarray(model._baseline_prediction).ravel()[0])
    verifier = Verifier(tuple(out), bias, 0.5)
    expected = 1.0 / (1.0 + np.exp(-model.decision_function(x[:2000])))
    if not np.allclose(verifier.scores(x[:2000]), expected, atol=1e-9):
        raise RuntimeError("the exported trees do not reproduce scikit-learn's scores")
    return verifier


def frame_scores(scores: Floats, labels: Bools, index: Ints, n: int) -> tuple[Floats, Bools]:
    """Per (frame, mode): the best candidate's score (-1 without any) and whether it is the spot."""
    best = np.full(n, -1.0)
    right = np.zeros(n, bool)
    order = np.lexsort((-scores, index))  # by frame, best first
    first = np.ones(len(order), bool)
    first[1:] = index[order][1:] != index[order][:-1]
    pick = order[first]
    best[index[pick]] = scores[pick]
    right[index[pick]] = labels[pick]
    return best, right


def pr_at(best: Floats, right: Bools, has_spot: Bools, threshold: float) -> tuple[float, float]:
    """Frame-level precision and recall when the best candidate must score >= threshold."""
    shown = best >= threshold
    hits = int((shown & right).sum())
    return hits / max(1, int(shown.sum())), hits / max(1, int(has_spot.sum()))


def _frame_best(
    scores: Floats, data: Samples, threshold: float, paper_threshold: float | None
) -> tuple[Floats, Bools]:
    """:func:`frame_scores` of the candidates' ``scores`` as
    :func:`~virtual_borders.detection.verify.verify` decides: the paper's own detection
    passes from ``paper_threshold`` on (scored as ``threshold`` then)."""
    if paper_threshold is not None:
        paper = data.x[:, FEATURES.index("paper_pick")] > 0.5
        scores = np.where(
            paper & (scores >= paper_threshold), np.maximum(scores, threshold), scores
        )
    return frame_scores(scores, data.y, data.index, len(data.has_spot))


GRID = np.round(np.linspace(0.01, 0.99, 99), 2)


def _thresholds(scores: Floats, data: Samples, pick: Bools) -> tuple[float, float | None]:
    """The lowest threshold with frame-level precision >= TARGET_PRECISION on the (frame,
    mode)s ``pick``, and the lowest paper threshold below it that keeps it so (or None)."""

    def precision(threshold: float, paper: float | None) -> float:
        best, right = _frame_best(scores, data, threshold, paper)
        return pr_at(best[pick], right[pick], data.has_spot[pick], threshold)[0]

    chosen = next((float(t) for t in GRID if precision(float(t), None) >= TARGET_PRECISION), 0.99)
    paper = next(
        (float(t) for t in GRID if t < chosen and precision(chosen, float(t)) >= TARGET_PRECISION),
        None,
    )
    return chosen, paper


def train_depth(
    data: Samples,
    base: Verifier,
    trees: int = TREES,
    fragment_weight: float = FRAGMENT_WEIGHT,
    colour_weight: float = 0.0,
) -> tuple[Verifier, dict[str, float]]:
    """``base`` (kept as it is, for frames without depth) with a :attr:`Verifier.depth_model`
    fitted on the training frames with depth alone, its thresholds chosen as :func:`train`
    chooses them (validation fifth, both generators, with depth)."""
    frame_val = data.seed % 5 == 0
    y, weight = training_labels(data, fragment_weight)
    if colour_weight > 0:  # the frames without depth too, weighed less
        weight = np.where(data.depth[data.index], weight, colour_weight * weight)
        rows = ~frame_val[data.index]
    else:
        rows = ~frame_val[data.index] & data.depth[data.index]
    model = fit(data.x[rows], y[rows], trees, weight[rows])
    scores = model.scores(data.x)
    plain = data.seed >= PLAIN_SEEDS.start
    chosen, paper = _thresholds(scores, data, frame_val & data.depth & ~plain)
    best, right = _frame_best(scores, data, chosen, paper)
    figures: dict[str, float] = {"threshold": chosen, "paper_threshold": paper or -1.0}
    for name, sel in (
        ("val_depth", frame_val & (data.seed >= 0) & ~plain & data.depth),
        ("val_first_generator_depth", frame_val & (data.seed < 0) & data.depth),
        ("val_plain_depth", frame_val & plain & data.depth),
        ("train_depth", ~frame_val & data.depth),
    ):
        p, r = pr_at(best[sel], right[sel], data.has_spot[sel], chosen)
        figures[f"{name}_precision"], figures[f"{name}_recall"] = round(p, 4), round(r, 4)
    depth = dataclasses.replace(model, threshold=chosen, paper_threshold=paper)
    return dataclasses.replace(base, depth_model=depth), figures


def train(
    data: Samples, trees: int = TREES, fragment_weight: float = FRAGMENT_WEIGHT
) -> tuple[Verifier, dict[str, float]]:
    """Fit on the training frames, choose the thresholds on the validation fifth's frames
    with depth (both generators, not the plain family; the goal's figures are those with
    depth): the threshold is the lowest with frame-level precision >= TARGET_PRECISION, the
    paper threshold the lowest that keeps it so (None when no lower one does)."""
    frame_val = data.seed % 5 == 0
    cand_val = frame_val[data.index]
    y, weight = training_labels(data, fragment_weight)
    model = fit(data.x[~cand_val], y[~cand_val], trees, weight[~cand_val])
    scores = model.scores(data.x)
    val = frame_val
    plain = data.seed >= PLAIN_SEEDS.start
    pick = val & data.depth & ~plain  # the two generators' frames; plain ones add breadth only

    chosen, paper = _thresholds(scores, data, pick)
    figures: dict[str, float] = {
        "threshold": chosen,
        "paper_threshold": -1.0 if paper is None else paper,
        "candidates": float(len(data.y)),
    }
    best, right = _frame_best(scores, data, chosen, paper)
    corpus = (data.seed >= 0) & ~plain
    for name, sel in (
        ("val_depth", val & corpus & data.depth),
        ("val_colour", val & corpus & ~data.depth),
        ("val_first_generator", val & (data.seed < 0)),
        ("val_plain_depth", val & plain & data.depth),
        ("val_plain_colour", val & plain & ~data.depth),
        ("train", ~val),
    ):
        p, r = pr_at(best[sel], right[sel], data.has_spot[sel], chosen)
        figures[f"{name}_precision"], figures[f"{name}_recall"] = round(p, 4), round(r, 4)
    spots = max(1, int(data.has_spot.sum()))
    figures["candidate_recall"] = round(len(set(data.index[data.y].tolist())) / spots, 4)
    return dataclasses.replace(model, threshold=chosen, paper_threshold=paper), figures


def first_generator_frames(n: int, start: int = 0) -> list[CorpusFrame]:
    """``n`` frames of the first test generator (seeds 50000..., which its own tests do not
    use) as corpus frames (seed -1 - i): a second appearance in the training set, so that the
    model does not learn one renderer's look."""
    from tests.detection import laser_frames as lf

    out = []
    for i, f in enumerate(
        (lf.make_frame(seed) for seed in range(50_000 + start, 50_000 + start + n)), start
    ):
        depth = np.asarray(f.depth, np.float32) * np.float32(
            0.001 if f.depth.dtype == np.uint16 else 1.0
        )
        out.append(
            CorpusFrame(
                -1 - i, "laser_frames", f.floor, f.bgr, depth, lf.CAMERA, lf.MOUNT, f.spot, 1.0
            )
        )
    return out


CHUNK = 50


def _frames(seeds: range, folder: Path | None) -> list[CorpusFrame]:
    return list(cached_frames(seeds, folder))


def _join(parts: list[Samples]) -> Samples:
    offsets = np.cumsum([0] + [len(p.has_spot) for p in parts])
    return Samples(
        np.concatenate([p.x for p in parts]),
        np.concatenate([p.y for p in parts]),
        np.concatenate([p.err for p in parts]),
        np.concatenate([p.index + o for p, o in zip(parts, offsets.tolist(), strict=False)]),
        np.concatenate([p.has_spot for p in parts]),
        np.concatenate([p.seed for p in parts]),
        np.concatenate([p.depth for p in parts]),
    )


def _chunk(name: str, make: Callable[[], list[CorpusFrame]], cache: Path | None) -> Samples:
    path = cache / f"samples-{name}.npz" if cache else None
    if path is not None and path.exists():
        return Samples.load(path)
    data = samples(make(), DetectorConfig.verified())
    if path is not None:
        data.save(path)
    return data


def collect(extra: int, first_generator: int, cache: Path | None, plain: int = 0) -> Samples:
    """The training samples, :data:`CHUNK` seeds at a time (each chunk kept under ``cache``
    as ``samples-<first seed>.npz``, and the frames under ``cache/frames``, when a cache folder
    is given)."""
    assert set(TUNING_USED) <= set(TUNING_SEEDS)
    frames_dir = cache / "frames" if cache else None
    parts: list[Samples] = []
    for k in range(0, len(TUNING_USED), CHUNK):
        chunk = TUNING_USED[k : k + CHUNK]
        parts.append(_chunk(str(chunk[0]), functools.partial(_frames, chunk, frames_dir), cache))
    for k in range(0, first_generator, CHUNK):
        n = min(CHUNK, first_generator - k)
        make = functools.partial(first_generator_frames, n, k)
        parts.append(_chunk(f"first-{k}-{n}", make, cache))
    for k in range(0, extra, CHUNK):
        chunk = EXTRA_SEEDS[k : min(k + CHUNK, extra)]
        parts.append(_chunk(str(chunk[0]), functools.partial(_frames, chunk, frames_dir), cache))
    for k in range(0, plain, CHUNK):
        n = min(CHUNK, plain - k)
        parts.append(_chunk(f"plain-{k}-{n}", functools.partial(plain_frames, n, k), cache))
    return _join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--extra", type=int, default=1550, help="frames of seeds 1,000,000 on")
    parser.add_argument(
        "--first-generator", type=int, default=300, help="frames of tests/detection/laser_frames"
    )
    parser.add_argument(
        "--plain", type=int, default=PLAIN, help="plain frames (tests/detection/corpus/plain.py)"
    )
    parser.add_argument("--trees", type=int, default=TREES)
    parser.add_argument(
        "--fragment-weight",
        type=float,
        default=FRAGMENT_WEIGHT,
        help="weight of a flank fragment as a negative (0: left out)",
    )
    parser.add_argument("--cache", type=Path, default=None, help="a folder outside the repo")
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--collect-only", action="store_true", help="only fill the cache")
    parser.add_argument(
        "--depth-model",
        action="store_true",
        help="keep --base as it is and add trees fitted on the frames with depth alone",
    )
    parser.add_argument("--base", type=Path, default=OUT, help="the verifier --depth-model adds to")
    parser.add_argument(
        "--colour-weight",
        type=float,
        default=COLOUR_WEIGHT,
        help="--depth-model: the weight of the frames without depth (0: left out)",
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    data = collect(args.extra, args.first_generator, args.cache, args.plain)
    collected = time.perf_counter()
    if args.collect_only:
        return 0
    if args.depth_model:
        base = dataclasses.replace(load_verifier(args.base), depth_model=None)
        model, figures = train_depth(
            data, base, args.trees, args.fragment_weight, args.colour_weight
        )
    else:
        model, figures = train(data, args.trees, args.fragment_weight)
    write_text_atomic(args.out, json.dumps(model.to_dict(), separators=(",", ":")) + "\n")
    figures["collect_s"] = round(collected - start, 1)
    figures["fit_s"] = round(time.perf_counter() - collected, 1)
    figures["frames"] = float(len(data.has_spot) // 2)
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
