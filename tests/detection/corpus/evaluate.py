"""Precision, recall and position error of a detector on corpus frames, by class.

A detection is a hit when it lies within ``max(HIT_PX, 2 sigma)`` of the true spot pixel
(sigma: the spot's Gaussian radius in pixels); any other detection is a false positive (in a
frame with a spot it is also a miss). Run ``python -m tests.detection.corpus.evaluate`` for the
table on the held-back seeds (``--fresh`` for the second held-back set, 700000-700679;
``--tuning`` for the tuning seeds, ``--no-depth`` without depth,
``--verified`` for :meth:`DetectorConfig.verified`, ``--table`` for every column of the README's
table in one pass, ``--peak-ranks`` for the verified path with session 9's and the learned
peak ranking side by side, ``--validation`` on the verifier trainer's validation fifth (seeds
0 mod 5 of its corpus frames) instead; ``--cache DIR`` reads and keeps the frames in a folder, see
:mod:`.frame_cache`).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tests.detection.corpus.frame_cache import cached_frames
from tests.detection.corpus.generate import (
    CLASSES,
    FRESH_SEEDS,
    HELD_BACK_SEEDS,
    TUNING_SEEDS,
    CorpusFrame,
)
from virtual_borders.detection import DetectorConfig, LaserSpotDetector, SpotDetection

__all__ = ["HIT_PX", "Score", "add", "is_hit", "main", "score"]

HIT_PX = 3.0

Detect = Callable[[CorpusFrame], SpotDetection | None]


@dataclass
class Score:
    """Counts of one class (or all)."""

    frames: int = 0
    spots: int = 0
    hits: int = 0
    detections: int = 0
    errors_px: list[float] = field(default_factory=list)

    @property
    def precision(self) -> float:
        return self.hits / self.detections if self.detections else 1.0

    @property
    def recall(self) -> float:
        return self.hits / self.spots if self.spots else math.nan

    @property
    def median_error_px(self) -> float:
        return float(np.median(self.errors_px)) if self.errors_px else math.nan


def is_hit(frame: CorpusFrame, det: SpotDetection) -> tuple[bool, float]:
    """Whether ``det`` is the frame's spot, and its distance (px) to the true pixel."""
    if frame.spot is None:
        return False, math.inf
    err = math.hypot(det.u - frame.spot[0], det.v - frame.spot[1])
    return err <= max(HIT_PX, 2.0 * frame.spot_sigma_px), err


def score(detect: Detect, frames: Iterable[CorpusFrame]) -> dict[str, Score]:
    """Scores per class and under ``"all"``."""
    table: dict[str, Score] = {}
    for frame in frames:
        add(table, frame, detect(frame))
    return table


def add(table: dict[str, Score], frame: CorpusFrame, det: SpotDetection | None) -> None:
    """Count ``det``, the detection in ``frame``, under the frame's class and ``"all"``."""
    for key in (frame.kind, "all"):
        s = table.setdefault(key, Score())
        s.frames += 1
        s.spots += frame.spot is not None
        if det is not None:
            s.detections += 1
            hit, err = is_hit(frame, det)
            if hit:
                s.hits += 1
                s.errors_px.append(err)


def detector_fn(detector: LaserSpotDetector, use_depth: bool) -> Detect:
    def run(f: CorpusFrame) -> SpotDetection | None:
        if use_depth:
            return detector.detect(f.bgr, f.depth, f.camera, mount=f.mount)
        return detector.detect(f.bgr)

    return run


def table_lines(table: dict[str, Score]) -> list[str]:
    lines = [
        "| class | frames | detections | precision | recall | median error (px) |",
        "|---|---|---|---|---|---|",
    ]
    for key in [*CLASSES, "all"]:
        s = table.get(key)
        if s is None:
            continue
        rec = f"{s.recall:.3f}" if s.spots else "-"
        err = f"{s.median_error_px:.2f}" if s.errors_px else "-"
        lines.append(f"| {key} | {s.frames} | {s.detections} | {s.precision:.3f} | {rec} | {err} |")
    return lines


def paper_fn() -> Detect:
    """The authors' published pipeline (colour only: it uses no depth)."""
    from virtual_borders.detection.baseline import paper_detect

    def run(f: CorpusFrame) -> SpotDetection | None:
        found = paper_detect(f.bgr)
        return None if found is None else SpotDetection(found[0], found[1], 255, 0.0, 1.0)

    return run


def columns() -> dict[str, Detect]:
    """The README table's detectors, by column name."""
    default, verified = LaserSpotDetector(), LaserSpotDetector(DetectorConfig.verified())
    return {
        "default (depth)": detector_fn(default, True),
        "default (colour only)": detector_fn(default, False),
        "verified (depth)": detector_fn(verified, True),
        "verified (colour only)": detector_fn(verified, False),
        "authors' pipeline": paper_fn(),
    }


def rank_columns() -> dict[str, Detect]:
    """The verified path with session 9's texture-ranked peaks and with the learned ranking
    (:mod:`virtual_borders.detection.peak_rank`), with depth and colour only."""
    out: dict[str, Detect] = {}
    for name, learned in (("texture rank", False), ("learned rank", True)):
        detector = LaserSpotDetector(DetectorConfig.verified(learned_peak_rank=learned))
        out[f"{name} (depth)"] = detector_fn(detector, True)
        out[f"{name} (colour only)"] = detector_fn(detector, False)
    return out


def readme_table(tables: dict[str, dict[str, Score]]) -> list[str]:
    """One row per class, one column per detector: P / R (and the median error in px) for
    spot classes, false alarms for the negative ones."""
    names = list(tables)
    lines = [
        "| class | frames | " + " | ".join(names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for key in [*CLASSES, "all"]:
        cells = []
        for name in names:
            s = tables[name].get(key)
            if s is None:
                cells.append("-")
            elif s.spots:
                err = f", {s.median_error_px:.2f} px" if s.errors_px else ""
                cells.append(f"{s.precision:.3f} / {s.recall:.3f}{err}")
            else:
                cells.append(f"{s.detections} false alarms")
        frames = next((t[key].frames for t in tables.values() if key in t), 0)
        lines.append(f"| {key} | {frames} | " + " | ".join(cells) + " |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tuning", action="store_true", help="the tuning seeds")
    parser.add_argument(
        "--fresh", action="store_true", help="the second held-back set (700000-700679)"
    )
    parser.add_argument("--no-depth", action="store_true", help="colour only")
    parser.add_argument("--verified", action="store_true", help="DetectorConfig.verified()")
    parser.add_argument(
        "--table", action="store_true", help="every detector of the README table, one pass"
    )
    parser.add_argument(
        "--validation", action="store_true", help="the verifier trainer's validation fifth"
    )
    parser.add_argument(
        "--peak-ranks",
        action="store_true",
        help="the verified path with session 9's and with the learned peak ranking",
    )
    parser.add_argument("--cache", type=Path, default=None, help="frames cached by frame_cache")
    parser.add_argument("--limit", type=int, default=0)
    args = parser.parse_args(argv)
    seeds = list(TUNING_SEEDS if args.tuning else FRESH_SEEDS if args.fresh else HELD_BACK_SEEDS)
    if args.validation:
        from tests.detection.corpus.candidates import VALIDATION_SEEDS

        seeds = list(VALIDATION_SEEDS)
    if args.limit:
        seeds = seeds[: args.limit]
    frames = cached_frames(seeds, args.cache)
    if args.table or args.peak_ranks:
        detectors = rank_columns() if args.peak_ranks else columns()
        tables: dict[str, dict[str, Score]] = {name: {} for name in detectors}
        for frame in frames:
            for name, detect in detectors.items():
                add(tables[name], frame, detect(frame))
        print("\n".join(readme_table(tables)))
        return 0
    config = DetectorConfig.verified() if args.verified else DetectorConfig()
    detect = detector_fn(LaserSpotDetector(config), not args.no_depth)
    table = score(detect, frames)
    print("\n".join(table_lines(table)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
