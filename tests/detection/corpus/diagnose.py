"""Which blob stage kills each true spot the default detector misses (tuning seeds only).

For every frame with a spot where the detection is not a hit, the stages are run over the
whole frame (:func:`~virtual_borders.detection.stages.compute_stages`) and the true spot's
neighbourhood (radius max(2 px, 2 sigma)) is followed through them, in pipeline order:
``colour`` (no colour or core pixel there), ``bright`` (no locally bright pixel), ``and`` (both
but not together), then its largest blob: ``area``, ``colour_fraction``, ``circularity``,
``centre_off_blob`` / ``V`` (the V threshold), ``metric`` (depth); a blob that passes them all
lost to a brighter candidate (``outranked``). Run
``python -m tests.detection.corpus.diagnose [--frames N] [--verbose]``.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter, defaultdict

import cv2
import numpy as np

from tests.detection.corpus.evaluate import is_hit
from tests.detection.corpus.generate import SPOT_CLASSES, TUNING_SEEDS, CorpusFrame, make_frame
from virtual_borders.detection import DetectorConfig, LaserSpotDetector
from virtual_borders.detection.stages import Geometry, StageMasks, compute_stages, evaluate_blob

__all__ = ["main", "stage_that_kills"]


def stage_that_kills(frame: CorpusFrame, config: DetectorConfig) -> str:
    """The first stage that refuses ``frame``'s true spot (see the module docstring)."""
    assert frame.spot is not None
    st = compute_stages(frame.bgr, config)
    r = max(2, math.ceil(2.0 * frame.spot_sigma_px))
    iu, iv = round(frame.spot[0]), round(frame.spot[1])
    win = np.s_[max(0, iv - r) : iv + r + 1, max(0, iu - r) : iu + r + 1]
    if not (st.colour[win] | st.core[win]).any():
        return "colour"
    if not st.bright[win].any():
        return "bright"
    if not st.combined[win].any():
        return "and"
    return _blob_stage(frame, st, win, config)


def _blob_stage(
    frame: CorpusFrame,
    st: StageMasks,
    win: tuple[slice[int, int, None], ...],
    config: DetectorConfig,
) -> str:
    _, labels, stats, _ = cv2.connectedComponentsWithStats(st.combined, connectivity=8)
    near = [int(k) for k in np.unique(labels[win]) if k > 0]
    lab = max(near, key=lambda k: int(stats[k, cv2.CC_STAT_AREA]))
    x, y, w, h, area = (int(s) for s in stats[lab])
    if not config.min_area_px <= area <= config.max_area_px:
        return "area"
    blob = (labels[y : y + h, x : x + w] == lab).astype(np.uint8)
    # the blob filters one at a time: each run with the later ones switched off
    relaxed = {"min_colour_fraction": 0.0, "min_circularity": 0.0, "min_value": 1}
    geometry = Geometry(frame.depth, frame.camera, frame.mount)
    for name, stage in (
        ("min_colour_fraction", "colour_fraction"),
        ("min_circularity", "circularity"),
        ("min_value", "V"),
    ):
        relaxed.pop(name)
        cfg = DetectorConfig(**{**_fields(config), **relaxed})  # type: ignore[arg-type]
        if evaluate_blob(blob, st, (x, y), (0, 0), config=cfg, geometry=Geometry()) is None:
            return stage
    if evaluate_blob(blob, st, (x, y), (0, 0), config=config, geometry=geometry) is None:
        return "metric"
    return "outranked"


def _fields(config: DetectorConfig) -> dict[str, object]:
    return {k: getattr(config, k) for k in config.__dataclass_fields__}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=340, help="first N tuning seeds")
    parser.add_argument("--verbose", action="store_true", help="one line per missed spot")
    args = parser.parse_args(argv)
    config = DetectorConfig()
    detector = LaserSpotDetector(config)
    totals: Counter[str] = Counter()
    by_class: dict[str, Counter[str]] = defaultdict(Counter)
    for seed in list(TUNING_SEEDS)[: args.frames]:
        frame = make_frame(seed)
        if frame.spot is None:
            continue
        det = detector.detect(frame.bgr, frame.depth, frame.camera, mount=frame.mount)
        stage = "hit" if det is not None and is_hit(frame, det)[0] else None
        stage = stage or stage_that_kills(frame, config)
        by_class[frame.kind][stage] += 1
        totals[stage] += stage != "hit"
        if args.verbose and stage != "hit":
            print(seed, frame.kind, stage)
    stages = [s for s, _ in totals.most_common() if totals[s]]
    print("| class | hits | " + " | ".join(stages) + " |")
    print("|---" * (len(stages) + 2) + "|")
    for kind in SPOT_CLASSES:
        row = by_class[kind]
        print(f"| {kind} | {row['hit']} | " + " | ".join(str(row[s]) for s in stages) + " |")
    print(
        "| all | "
        + str(sum(r["hit"] for r in by_class.values()))
        + " | "
        + " | ".join(str(totals[s]) for s in stages)
        + " |"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
