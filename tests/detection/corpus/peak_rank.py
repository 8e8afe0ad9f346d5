"""Fit and judge the learned ranking of the peak proposals (``detection/peak_rank.py``).

Tuning seeds only (:data:`SEEDS`: the corpus' seeds 0-679 and 1,000,000-1,001,549); the
frames whose seed is 0 mod 5 (:data:`~tests.detection.corpus.candidates.VALIDATION_SEEDS`
among them) are the validation fifth and never fitted on. For every frame, ``collect``
lists every peak the proposal finds (all of them, before any cap: the 5 x 5 maxima above
``peak_offset`` in each channel) with its cues
(:func:`~virtual_borders.detection.peak_rank.peak_features`) and session 9's texture score,
into ``DIR/<seed>.npz``. The label: the peak nearest the true spot within the evaluation's
hit radius max(3 px, 2 sigma) is the spot; other peaks within that radius are left out of
the fit (fragments of the same spot), every other peak is not the spot. ``fit`` fits a
logistic regression (scikit-learn, lbfgs; the same caches give the same file) on each
training frame's positive (weighted down where the paper's detection or one of the first
16 blobs is the spot already: there the peaks do not matter), its ``--hard`` hardest
negatives (highest by session 9's score) and ``--random`` more drawn with seed 0 (weighted
up to stand for the frame's other peaks), and prints, on the validation fifth, how often
the spot is among the ``max_peaks`` peaks the proposal keeps (the same cross-channel
suppression as :func:`~virtual_borders.detection.peaks._strongest`) and in the capped
merged list (:func:`merged_hit`), for the ranking by rise, session 9's and the fitted one.

``python -m tests.detection.corpus.peak_rank collect --frames FRAMES --out PEAKS`` and
``collect --blobs --frames FRAMES --out BLOBS`` (the paper's detection and the blobs of each
frame), then ``fit --cache PEAKS --blobs BLOBS [--save PATH]`` (FRAMES: a
:mod:`.frame_cache` folder; frames not in it are rendered into it).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from tests.detection.corpus.evaluate import HIT_PX
from tests.detection.corpus.frame_cache import cached_frames
from tests.detection.corpus.generate import CLASSES
from virtual_borders.detection import DetectorConfig, LaserSpotDetector
from virtual_borders.detection.peak_rank import PEAK_FEATURES, PeakRanker, peak_features, peak_maps
from virtual_borders.detection.peaks import PAPER

__all__ = [
    "SEEDS",
    "collect",
    "collect_blobs",
    "covered",
    "fit",
    "frame_peaks",
    "kept",
    "main",
    "merged_hit",
    "report",
]

Floats = npt.NDArray[np.float64]
if TYPE_CHECKING:
    Array = npt.NDArray[np.generic[object]]
    Arrays = dict[str, Array]
#: every tuning seed the ranking sees (fitted on those not 0 mod 5): the corpus' 0-679 and
#: 1,000,000-1,001,549, but for the neg_glint frames of 340-679 (session 9's frame cache has
#: none: their glints changed, and only the trainer's seeds were rendered again)
SEEDS = tuple(
    s
    for s in (*range(0, 680), *range(1_000_000, 1_001_550))
    if s < 340 or s >= 680 or CLASSES[s % len(CLASSES)] != "neg_glint"
)
_COVERED_FIRST = 17  # the paper's detection and the first 16 blobs


def frame_peaks(bgr: npt.NDArray[np.uint8], config: DetectorConfig) -> Arrays:
    """Every peak of ``bgr`` (the whole frame searched): rows, cols, channel, rise key, session
    9's score and the cues."""
    from virtual_borders.detection.kernels.peaks import peak_maxima
    from virtual_borders.detection.peaks import _channels, _peak_hits, peak_contrast, standing

    assert config.peak_offset is not None and config.peak_texture_px is not None
    channels = _channels(bgr)
    contrast, rings = peak_contrast(channels, config.peak_inner_px, config.peak_outer_px)
    rings = rings.reshape(channels.shape)
    texture = standing(contrast, config.peak_texture_px)
    assert texture is not None
    mean, sd = texture
    maps = peak_maps(channels, contrast, rings, texture)
    found, starts = peak_maxima(channels.shape, *_peak_hits(contrast, channels, config.peak_offset))
    parts: dict[str, list[Array]] = {k: [] for k in ("rows", "cols", "k", "rise", "s9", "x")}
    for k in range(3):
        rows, cols, strength = found[starts[k] : starts[k + 1]].T
        s9 = (strength / 256.0 - mean[rows, cols, k].astype(np.float64)) / (
            sd[rows, cols, k].astype(np.float64) + 1.0
        )
        parts["rows"].append(rows.astype(np.int16))
        parts["cols"].append(cols.astype(np.int16))
        parts["k"].append(np.full(len(rows), k, np.int8))
        parts["rise"].append(strength.astype(np.float64))
        parts["s9"].append(s9)
        parts["x"].append(peak_features(maps, rows, cols, k).astype(np.float32))
    return {name: np.concatenate(v) for name, v in parts.items()}


def collect(frames_dir: Path, out: Path, seeds: Iterable[int]) -> None:
    config = DetectorConfig.verified()
    out.mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(cached_frames(seeds, frames_dir)):
        path = out / f"{frame.seed}.npz"
        if path.exists():
            continue
        got = frame_peaks(frame.bgr, config)
        spot = np.array(frame.spot if frame.spot is not None else (np.nan, np.nan))
        radius = max(HIT_PX, 2.0 * frame.spot_sigma_px)
        np.savez(
            path,
            spot=spot,
            radius=np.array(radius),
            kind=np.array(frame.kind),
            rows=got["rows"],
            cols=got["cols"],
            k=got["k"],
            rise=got["rise"],
            s9=got["s9"],
            x=got["x"],
        )
        if i % 100 == 0:
            print(frame.seed, len(got["rows"]), flush=True)


def collect_blobs(frames_dir: Path, out: Path, seeds: Iterable[int]) -> None:
    """The paper's detection and the blobs of each frame (with depth, as the verified path
    proposes them, in its order, no cap): (N, 2) pixels in ``DIR/<seed>.npz``, so that the
    merged candidate list can be made again for any ranking of the peaks."""
    config = replace(DetectorConfig.verified(), verify=False, peak_offset=None, max_candidates=None)
    detector = LaserSpotDetector(config)
    out.mkdir(parents=True, exist_ok=True)
    for frame in cached_frames(seeds, frames_dir):
        path = out / f"{frame.seed}.npz"
        if path.exists():
            continue
        found, sources, _ = detector.proposed(
            frame.bgr, frame.depth, frame.camera, mount=frame.mount
        )
        uv = np.array([(d.u, d.v) for d in found], np.float64).reshape(-1, 2)
        np.savez(path, uv=uv, paper=np.array([s == PAPER for s in sources], bool))


def _labels(data: Arrays) -> npt.NDArray[np.int8]:
    """1 the spot's peak, -1 left out (another peak within the radius), 0 not the spot."""
    n = len(data["rows"])
    out = np.zeros(n, np.int8)
    spot = np.asarray(data["spot"], np.float64)
    if np.isnan(spot[0]) or n == 0:
        return out
    d = np.hypot(
        data["cols"].astype(np.float64) - spot[0], data["rows"].astype(np.float64) - spot[1]
    )
    near = d <= float(data["radius"])
    out[near] = -1
    if near.any():
        out[int(np.argmin(d))] = 1
    return out


def _load(path: Path) -> Arrays:
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def kept(score: Floats, data: Arrays, max_peaks: int) -> list[int]:
    """The indices the proposal keeps: each channel's 4 ``max_peaks`` best, then best first
    across channels, a peak within 3 px of a kept one dropped, at most ``max_peaks``."""
    k = data["k"]
    pool: list[int] = []
    for c in range(3):
        idx = np.nonzero(k == c)[0]
        if len(idx) > 4 * max_peaks:
            idx = idx[np.argpartition(-score[idx], 4 * max_peaks - 1)[: 4 * max_peaks]]
        pool += idx.tolist()
    rows, cols = data["rows"].astype(np.int64), data["cols"].astype(np.int64)
    order = sorted(pool, key=lambda i: (-score[i], rows[i], cols[i], k[i]))
    out: list[int] = []
    for i in order:
        if all(max(abs(rows[i] - rows[j]), abs(cols[i] - cols[j])) > 3 for j in out):
            out.append(i)
            if len(out) >= max_peaks:
                break
    return out


def merged_hit(
    data: Arrays,
    blobs: Arrays,
    score: Floats,
    max_peaks: int,
    cap: int,
) -> bool:
    """Whether the spot is in the capped candidate list made as :func:`~virtual_borders.
    detection.peaks.merged` makes it, from the frame's blobs and its peaks ranked by
    ``score`` (a peak at its pixel, not its centroid, and without the metric filter: a
    proxy of ``candidates``)."""
    spot = np.asarray(data["spot"], np.float64)
    rows, cols = data["rows"].astype(np.float64), data["cols"].astype(np.float64)
    peaks = [(cols[i], rows[i]) for i in kept(score, data, max_peaks)]
    uv, paper = np.asarray(blobs["uv"], np.float64), np.asarray(blobs["paper"], bool)
    queue = [tuple(p) for p in uv[paper]]
    for blob, peak in itertools.zip_longest([tuple(b) for b in uv[~paper]], peaks):
        queue += [q for q in (blob, peak) if q is not None]
    found: list[tuple[float, float]] = []
    for u, v in queue:
        if len(found) >= cap:
            break
        if any(abs(u - a) <= 3 and abs(v - b) <= 3 for a, b in found):
            continue
        found.append((u, v))
    radius = float(data["radius"])
    return any(math.hypot(u - spot[0], v - spot[1]) <= radius for u, v in found)


def covered(data: Arrays, blobs: Arrays, first: int) -> bool:
    """Whether the paper's detection or one of the first blobs (``first`` in all) is the spot."""
    spot = np.asarray(data["spot"], np.float64)
    uv = np.asarray(blobs["uv"], np.float64)[:first]
    d = np.hypot(uv[:, 0] - spot[0], uv[:, 1] - spot[1])
    return bool((d <= float(data["radius"])).any())


def report(
    name: str,
    paths: list[Path],
    blobs: Path,
    scorer: Callable[[Arrays], Floats],
    *,
    max_peaks: int = 16,
    cap: int = 32,
) -> None:
    """Print how often the spot is among the kept peaks and in the merged capped list
    (:func:`merged_hit`), per class, over the spot frames of ``paths``."""
    peaks = merged = spots = 0
    per: dict[str, list[int]] = {}
    for path in paths:
        data = _load(path)
        if np.isnan(np.asarray(data["spot"], np.float64)[0]):
            continue
        score = scorer(data)
        lab = _labels(data)
        got = any(lab[i] != 0 for i in kept(score, data, max_peaks))
        hit = merged_hit(data, _load(blobs / path.name), score, max_peaks, cap)
        spots += 1
        peaks += got
        merged += hit
        row = per.setdefault(str(data["kind"]), [0, 0])
        row[0] += hit
        row[1] += 1
    cls = ", ".join(f"{k} {v[0]}/{v[1]}" for k, v in sorted(per.items()))
    print(f"{name}: peaks {peaks}/{spots}, merged {merged}/{spots} ({cls})", flush=True)


def _training_rows(
    paths: list[Path], blobs: Path, *, hard: int, random: int, covered_weight: float, seed: int
) -> tuple[Floats, Floats, Floats]:
    """Each frame's positive (weighted as its ``hard`` hardest negatives together, times
    ``covered_weight`` when the paper's detection or one of the first 16 blobs is the spot
    already), those hardest negatives (by session 9's score, weight 1) and ``random`` more,
    each weighted as (the frame's other negatives / ``random``) / 50."""
    rng = np.random.default_rng(seed)
    xs, ys, ws = [], [], []
    for path in paths:
        data = _load(path)
        lab = _labels(data)
        neg = np.nonzero(lab == 0)[0]
        s9 = np.asarray(data["s9"], np.float64)
        top = neg[np.argsort(-s9[neg], kind="stable")[:hard]]
        rest = np.setdiff1d(neg, top)
        pick = rng.choice(rest, min(random, len(rest)), replace=False) if len(rest) else rest
        pos = np.nonzero(lab == 1)[0]
        weight = float(hard)
        if len(pos) and covered(data, _load(blobs / path.name), _COVERED_FIRST):
            weight *= covered_weight
        x = np.asarray(data["x"], np.float64)
        xs += [x[pos], x[top], x[pick]]
        ys += [np.ones(len(pos)), np.zeros(len(top) + len(pick))]
        ws += [
            np.full(len(pos), weight),
            np.ones(len(top)),
            np.full(len(pick), len(rest) / max(len(pick), 1) / 50.0),
        ]
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ws)


def fit(
    paths: list[Path],
    blobs: Path,
    *,
    hard: int = 200,
    random: int = 200,
    covered_weight: float = 0.2,
    c: float = 1.0,
    seed: int = 0,
) -> PeakRanker:
    """The logistic ranking fitted on the frames of ``paths`` (see the module's docstring)."""
    from sklearn.linear_model import LogisticRegression  # type: ignore[import-untyped]

    x, y, w = _training_rows(
        paths, blobs, hard=hard, random=random, covered_weight=covered_weight, seed=seed
    )
    centre = x.mean(axis=0)
    scale = x.std(axis=0)
    scale[scale <= 0] = 1.0
    model = LogisticRegression(C=c, max_iter=3000)
    model.fit((x - centre) / scale, y, sample_weight=w)
    return PeakRanker(
        tuple(float(v) for v in model.coef_[0]),
        tuple(float(v) for v in centre),
        tuple(float(v) for v in scale),
        float(model.intercept_[0]),
    )


def _paths(cache: Path, validation: bool) -> list[Path]:
    return [
        cache / f"{s}.npz"
        for s in SEEDS
        if (s % 5 == 0) == validation and (cache / f"{s}.npz").exists()
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    sub = parser.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--frames", type=Path, required=True)
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--blobs", action="store_true", help="the blobs and the paper's detection")
    f = sub.add_parser("fit")
    f.add_argument("--cache", type=Path, required=True, help="the peaks collected")
    f.add_argument("--blobs", type=Path, required=True, help="the blobs collected")
    f.add_argument("--hard", type=int, default=200)
    f.add_argument("--random", type=int, default=200)
    f.add_argument("--covered-weight", type=float, default=0.2)
    f.add_argument("--C", type=float, default=1.0)
    f.add_argument("--save", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.cmd == "collect":
        (collect_blobs if args.blobs else collect)(args.frames, args.out, SEEDS)
        return 0
    ranker = fit(
        _paths(args.cache, False),
        args.blobs,
        hard=args.hard,
        random=args.random,
        covered_weight=args.covered_weight,
        c=args.C,
    )
    val = _paths(args.cache, True)
    for name, scorer in (
        ("rise", lambda d: np.asarray(d["rise"], np.float64)),
        ("session 9 (texture)", lambda d: np.asarray(d["s9"], np.float64)),
        ("learned", lambda d: ranker.scores(np.asarray(d["x"], np.float64))),
    ):
        report(name, val, args.blobs, scorer)
    print(dict(zip(PEAK_FEATURES, (round(w, 3) for w in ranker.weights), strict=True)))
    if args.save is not None:
        args.save.write_text(json.dumps(ranker.to_dict(), indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
