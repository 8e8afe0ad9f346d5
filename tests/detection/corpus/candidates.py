"""Candidate recall: is the true spot among the candidates the detector proposes?

The verification stage (:mod:`virtual_borders.detection.verify`) can only pick the spot if the
pixel and blob stages proposed it. For every frame with a spot this runs the detector with the
verifier off (the candidate list it would hand the verifier, capped at ``max_candidates`` as
the verified path caps it) and counts a frame as recalled when one candidate is a hit by
:func:`~tests.detection.corpus.evaluate.is_hit`; it also reports how many candidates a frame
gets (all frames, negatives included), and, with ``--why``, the first stage that refuses each
missed spot (:func:`~tests.detection.corpus.diagnose.stage_that_kills`).

Tuning seeds only unless ``--held-back`` or ``--fresh`` (for the final report):
``python -m tests.detection.corpus.candidates [--frames N] [--default] [--why] [--cache DIR]``.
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

__all__ = ["CandidateScore", "candidate_list", "frames", "main", "measure"]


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
) -> tuple[dict[str, CandidateScore], float]:
    """Candidate recall per class and under ``"all"``, and the mean seconds per frame."""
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
    parser.add_argument("--held-back", action="store_true", help="the held-back seeds (report)")
    parser.add_argument("--fresh", action="store_true", help="the second held-back set (report)")
    parser.add_argument("--cache", type=Path, default=None, help="keep the frames here")
    args = parser.parse_args(argv)
    seeds = list(FRESH_SEEDS if args.fresh else HELD_BACK_SEEDS if args.held_back else TUNING_SEEDS)
    seeds = seeds[args.first : args.first + args.frames]
    if args.spots_only:
        seeds = [s for s in seeds if CLASSES[s % len(CLASSES)] in SPOT_CLASSES]
    config = DetectorConfig() if args.default else DetectorConfig.verified()
    table, seconds = measure(
        config, frames(seeds, args.cache), use_depth=not args.no_depth, why=args.why
    )
    print("\n".join(table_lines(table)))
    ranks = Counter(table["all"].ranks) if "all" in table else Counter()
    print(f"rank of the hit among the candidates: {dict(sorted(ranks.items()))}")
    print(f"candidate stage: {1000 * seconds:.2f} ms / frame (busy machine: rough)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
