"""Scripted frames that no generator draws, to score any verifier file on: a white glint on a
flat red object lying on the floor (session 8's test case; the first generator's floor and
depth, the object painted into the colour image only, so its depth is the floor's).

``python -m tests.detection.corpus.scripted [--model F.json]`` prints, for each glint, the best
score of a candidate within 4 px of it (the verifier's model for a frame with depth: its
:attr:`~virtual_borders.detection.verify.Verifier.depth_model` when it has one), that model's
threshold and whether the verified detector refuses the glint (default: the shipped model).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from tests.detection import laser_frames as lf
from virtual_borders.detection import DetectorConfig, LaserSpotDetector, SpotDetection
from virtual_borders.detection.verify import (
    Verifier,
    candidate_features,
    default_verifier,
    load_verifier,
)

__all__ = ["FLAT_GLINTS", "ScriptedGlint", "flat_glint_frames", "glint_report", "main"]

#: (u, v) of each flat red object's centre; the glint is 3 px right and 2 px up of it
FLAT_GLINTS = ((200, 300), (420, 260), (330, 380))
NEAR_PX = 4.0


@dataclasses.dataclass(frozen=True, eq=False)
class ScriptedGlint:
    """A frame (BGR, depth in m) and its glint's pixel."""

    bgr: npt.NDArray[np.uint8]
    depth: npt.NDArray[np.float32]
    glint: tuple[float, float]


def _floor(seed: int) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32]]:
    frame = lf.make_frame(seed, spot=False)
    depth = np.asarray(frame.depth, np.float32)
    if frame.depth.dtype == np.uint16:
        depth = depth * np.float32(0.001)
    return frame.bgr.copy(), depth


def flat_glint_frames() -> list[ScriptedGlint]:
    """A 30 x 22 px red ellipse with a clipped white glint (radius 2.5 px) on the floors of
    the first generator's seeds 3, 4 and 5."""
    out = []
    for k, (u, v) in enumerate(FLAT_GLINTS):
        img, depth = _floor(3 + k)
        cv2.ellipse(img, (u, v), (30, 22), 0, 0, 360, (40, 35, 200), -1, cv2.LINE_AA)
        lf.render_spot(img, u + 3, v - 2, 2.5, white_core=True, rim_bgr=(255, 255, 255))
        out.append(ScriptedGlint(img, depth, (float(u + 3), float(v - 2))))
    return out


def _near(found: list[SpotDetection], u: float, v: float) -> bool:
    return any(math.hypot(d.u - u, d.v - v) <= NEAR_PX for d in found)


def glint_report(verifier: Verifier) -> list[dict[str, float | bool]]:
    """Per scripted glint: the best score of a candidate near it (-1 without one) under the
    model ``verifier`` uses for a frame with depth, that model's threshold, and whether the
    verified detector with ``verifier`` refuses it (no detection near the glint)."""
    config = DetectorConfig.verified()
    proposer = LaserSpotDetector(dataclasses.replace(config, verify=False))
    detector = LaserSpotDetector(config, verifier)
    rows: list[dict[str, float | bool]] = []
    for case in flat_glint_frames():
        u, v = case.glint
        found, sources, geometry = proposer.proposed(
            case.bgr, case.depth, lf.CAMERA, mount=lf.MOUNT
        )
        model = verifier.for_geometry(geometry)
        near = [i for i, d in enumerate(found) if math.hypot(d.u - u, d.v - v) <= NEAR_PX]
        best = -1.0
        if near:
            scores = model.scores(candidate_features(case.bgr, found, geometry, sources))
            best = float(scores[near].max())
        kept = detector.candidates(case.bgr, case.depth, lf.CAMERA, mount=lf.MOUNT)
        rows.append(
            {
                "score": round(best, 3),
                "threshold": model.threshold,
                "refused": not _near(kept, u, v),
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", type=Path, default=None, help="a verifier file")
    args = parser.parse_args(argv)
    verifier = default_verifier() if args.model is None else load_verifier(args.model)
    rows = glint_report(verifier)
    for row in rows:
        print(json.dumps(row))
    print(json.dumps({"refused": sum(bool(r["refused"]) for r in rows), "of": len(rows)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
