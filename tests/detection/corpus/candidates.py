"""Candidate recall: is the true spot among the candidates the detector proposes?

The verification stage (:mod:`virtual_borders.detection.verify`) can only pick the spot if the
pixel and blob stages proposed it. For every frame with a spot this runs the detector with the
verifier off (the candidate list it would hand the verifier, capped at ``max_candidates`` as
the verified path caps it) and counts a frame as recalled when one candidate is a hit by
:func:`~tests.detection.corpus.evaluate.is_hit`; it also reports how many candidates a frame
gets (all frames, negatives included), and, with ``--why``, the first stage that refuses each
missed spot (:func:`~tests.detection.corpus.diagnose.stage_that_kills`), and with ``--lost``
the first limit of the verified path's candidate stage whose relaxation brings it back
(:func:`where_lost`: the cap on candidates, the cap on peaks, the metric depth filter, the peak
offset, or none: the spot is no 5 x 5 peak of any proposal channel).

Tuning seeds only unless ``--held-back`` or ``--fresh`` (for the final report);
``--validation`` takes the verifier trainer's validation fifth instead (seeds 0 mod 5 of its
training frames: tuning seeds 0-339 and extra seeds 1,000,000-1,001,549), where a change of
the candidate stage is judged before the verifier is retrained on it:
``python -m tests.detection.corpus.candidates [--frames N] [--default] [--why] [--lost]
[--validation] [--peaks-by-rise] [--learned-rank] [--cache DIR]`` (the peaks ranked as
``verified()`` does, by how the rise stands out of the texture, session 9; ``--peaks-by-rise``:
as before session 9, by the rise alone; ``--learned-rank``: by the learned score of
:mod:`virtual_borders.detection.peak_rank`, tried in session 10 and left opt-in).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

from tests.detection.corpus.diagnose import stage_that_kills
from tests.detection.corpus.evaluate import is_hit
from tests.detection.corpus.frame_cache import cached_frames
from tests.detection.corpus.generate import (
    CLASSES,
    FRESH_SEEDS,
    HELD_BACK_SEEDS,
    SPOT_CLASSES,
    TUNING_SEEDS,
    CorpusFrame,
)
from virtual_borders.detection import DetectorConfig, LaserSpotDetector, SpotDetection

__all__ = [
    "LOSSES",
    "VALIDATION_SEEDS",
    "CandidateScore",
    "candidate_list",
    "frames",
    "main",
    "measure",
    "where_lost",
]

#: the verifier trainer's validation fifth (``train_verifier``: seeds 0 mod 5 of its frames)
VALIDATION_SEEDS = tuple(s for s in (*range(0, 340), *range(1_000_000, 1_001_550)) if s % 5 == 0)
#: where :func:`where_lost` finds a missed spot, in the order it relaxes the limits
LOSSES = ("max_candidates", "max_peaks", "depth_filter", "peak_offset", "no_peak")
_ALL_PEAKS = 4096  # "no cap" on the peak proposals


@dataclass
class CandidateScore:
    """Counts of one class (or all)."""

    frames: int = 0
    spots: int = 0
    recalled: int = 0
    candidates: int = 0
    largest: int = 0
    ranks: list[int] = field(default_factory=list)  # where the hit stood in the list (0: first)
    missed_by: Counter[str] = field(default_factory=Counter)

    @property
    def recall(self) -> float:
        return self.recalled / self.spots if self.spots else float("nan")

    @property
    def per_frame(self) -> float:
        return self.candidates / self.frames if self.frames else float("nan")


def candidate_list(
    detector: LaserSpotDetector, frame: CorpusFrame, use_depth: bool = True
) -> list[SpotDetection]:
    """The candidates ``detector`` hands its verifier for ``frame``, in its order."""
    if use_depth:
        return detector.proposed(frame.bgr, frame.depth, frame.camera, mount=frame.mount)[0]
    return detector.proposed(frame.bgr)[0]


def where_lost(frame: CorpusFrame, config: DetectorConfig) -> str:
    """The first of :data:`LOSSES` whose relaxation makes a candidate of ``frame`` a hit (with
    depth): every candidate instead of the first ``max_candidates``; then every peak above the
    offset instead of the strongest ``max_peaks``; then no depth (the metric filters off);
    then a peak offset of 0; else ``no_peak`` (no proposal channel peaks at the spot)."""
    steps = (
        ("max_candidates", {"max_candidates": None}, True),
        ("max_peaks", {"max_candidates": None, "max_peaks": _ALL_PEAKS}, True),
        ("depth_filter", {"max_candidates": None, "max_peaks": _ALL_PEAKS}, False),
        (
            "peak_offset",
            {"max_candidates": None, "max_peaks": _ALL_PEAKS, "peak_offset": 0.0},
            False,
        ),
    )
    for name, over, use_depth in steps:
        detector = LaserSpotDetector(replace(config, verify=False, **over))
        if any(is_hit(frame, d)[0] for d in candidate_list(detector, frame, use_depth)):
            return name
    return LOSSES[-1]


def frames(seeds: Iterable[int], cache: Path | None) -> Iterator[CorpusFrame]:
    """The corpus frames of ``seeds``, read from (and written to) ``cache`` when given
    (:mod:`.frame_cache`)."""
    return cached_frames(seeds, cache)


def measure(
    config: DetectorConfig,
    corpus: Iterable[CorpusFrame],
    *,
    use_depth: bool = True,
    why: bool = False,
    lost: bool = False,
) -> tuple[dict[str, CandidateScore], float]:
    """Candidate recall per class and under ``"all"``, and the mean seconds per frame;
    ``why``: the default stage that refuses each missed spot; ``lost``: :func:`where_lost`."""
    detector = LaserSpotDetector(replace(config, verify=False))
    table: dict[str, CandidateScore] = {}
    spent, n = 0.0, 0
    for frame in corpus:
        start = time.perf_counter()
        found = candidate_list(detector, frame, use_depth)
        spent += time.perf_counter() - start
        n += 1
        rank = next((k for k, d in enumerate(found) if is_hit(frame, d)[0]), None)
        stage = None
        if frame.spot is not None and rank is None and why:
            stage = stage_that_kills(frame, replace(config, verify=False))
        elif frame.spot is not None and rank is None and lost:
            stage = where_lost(frame, config)
        for key in (frame.kind, "all"):
            s = table.setdefault(key, CandidateScore())
            s.frames += 1
            s.candidates += len(found)
            s.largest = max(s.largest, len(found))
            if frame.spot is None:
                continue
            s.spots += 1
            if rank is not None:
                s.recalled += 1
                s.ranks.append(rank)
            elif stage is not None:
                s.missed_by[stage] += 1
    return table, spent / max(n, 1)


def table_lines(table: dict[str, CandidateScore]) -> list[str]:
    lines = [
        "| class | frames | candidate recall | candidates / frame | most | missed by |",
        "|---|---|---|---|---|---|",
    ]
    for key in [*CLASSES, "all"]:
        s = table.get(key)
        if s is None:
            continue
        rec = f"{s.recall:.3f} ({s.recalled}/{s.spots})" if s.spots else "-"
        why = ", ".join(f"{k} {v}" for k, v in s.missed_by.most_common())
        lines.append(f"| {key} | {s.frames} | {rec} | {s.per_frame:.2f} | {s.largest} | {why} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=680, help="first N seeds")
    parser.add_argument("--first", type=int, default=0, help="skip the first N seeds")
    parser.add_argument("--default", action="store_true", help="the default config")
    parser.add_argument("--no-depth", action="store_true", help="colour only")
    parser.add_argument("--spots-only", action="store_true", help="skip the negative classes")
    parser.add_argument("--why", action="store_true", help="the stage that refuses each miss")
    parser.add_argument(
        "--peaks-by-rise", action="store_true", help="peaks ranked by their rise (before session 9)"
    )
    parser.add_argument(
        "--learned-rank", action="store_true", help="peaks ranked by the learned score (opt-in)"
    )
    parser.add_argument("--lost", action="store_true", help="where the verified path loses each")
    parser.add_argument("--validation", action="store_true", help="the verifier's validation fifth")
    parser.add_argument("--held-back", action="store_true", help="the held-back seeds (report)")
    parser.add_argument("--fresh", action="store_true", help="the second held-back set (report)")
    parser.add_argument("--cache", type=Path, default=None, help="keep the frames here")
    args = parser.parse_args(argv)
    seeds = list(FRESH_SEEDS if args.fresh else HELD_BACK_SEEDS if args.held_back else TUNING_SEEDS)
    if args.validation:
        seeds = list(VALIDATION_SEEDS)
    seeds = seeds[args.first : args.first + args.frames]
    if args.spots_only:
        seeds = [s for s in seeds if CLASSES[s % len(CLASSES)] in SPOT_CLASSES]
    config = DetectorConfig() if args.default else DetectorConfig.verified()
    if args.learned_rank and not args.peaks_by_rise:
        config = replace(config, learned_peak_rank=True)
    if args.peaks_by_rise:
        config = replace(config, peak_texture_px=None)
    table, seconds = measure(
        config, frames(seeds, args.cache), use_depth=not args.no_depth, why=args.why, lost=args.lost
    )
    print("\n".join(table_lines(table)))
    ranks = Counter(table["all"].ranks) if "all" in table else Counter()
    print(f"rank of the hit among the candidates: {dict(sorted(ranks.items()))}")
    print(f"candidate stage: {1000 * seconds:.2f} ms / frame (busy machine: rough)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
