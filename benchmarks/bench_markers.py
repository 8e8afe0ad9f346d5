"""Frames per second of the ArUco marker detector (with pose and floor point) at 640 x 480 on
one core.

Frames: a floor-like textured background (smoothed noise) with a marker card drawn in by the
simulator's overlay (:mod:`virtual_borders.sim.marker_card`) at 0.7 to 1.6 m, tilted and
rolled, some with a thumb over the lower edge; and as many frames without a card. Each frame
goes through :meth:`MarkerDetector.detect` and :func:`marker_floor_point`. Speeds are frames
per CPU second of this single-threaded process (``cv2.setNumThreads(1)``), so other processes
on the machine do not count; still, absolute figures vary between machines and runs. The last
line is JSON: ``fps`` (all frames), ``fps_with_card``, ``fps_without_card``, ``detected``
(the fraction of card frames whose card was found).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection.aruco import MarkerConfig, MarkerDetector, marker_floor_point
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.frames import Pose2D
from virtual_borders.sim.marker_card import CardConfig, card_facing_camera, draw_card

N_FRAMES = 60
MIN_SECONDS = 1.0
INFO = kinect_camera_info()
MOUNT = CameraMount(z_m=0.5, pitch_rad=0.6)
CARD = CardConfig(0.12, 0.16)
MARKERS = MarkerConfig(side_m=0.12)

Frame = npt.NDArray[np.uint8]


def _background(rng: np.random.Generator) -> Frame:
    noise = rng.normal(0.0, 1.0, (480, 640, 3)).astype(np.float32)
    smooth = cv2.GaussianBlur(noise, (0, 0), 3.0)
    grey = 120.0 + 40.0 * smooth / max(float(np.std(smooth)), 1e-6)
    out: Frame = np.clip(grey, 0, 255).astype(np.uint8)
    return out


def _frames(rng: np.random.Generator) -> tuple[list[Frame], list[Frame]]:
    with_card, without = [], []
    for _ in range(N_FRAMES):
        bgr = _background(rng)
        without.append(bgr.copy())
        depth = np.full((480, 640), 1500, np.uint16)
        distance = float(rng.uniform(0.7, 1.6))
        lateral = float(rng.uniform(-0.3, 0.3)) * distance
        pose = card_facing_camera(
            (distance, lateral),
            0.15,
            MOUNT,
            tilt_rad=0.3 + float(rng.normal(0, 0.15)),
            roll_rad=float(rng.normal(0, 0.2)),
        )
        occlusion = float(rng.uniform(0.0, 0.1))
        draw_card(bgr, depth, INFO, MOUNT, pose, marker_id=0, config=CARD, occlusion=occlusion)
        with_card.append(bgr)
    return with_card, without


def _run(detector: MarkerDetector, frame: Frame) -> bool:
    found = False
    for det in detector.detect(frame, INFO):
        found = found or marker_floor_point(det, MOUNT, Pose2D()) is not None
    return found


def _fps(detector: MarkerDetector, frames: Sequence[Frame]) -> tuple[float, float]:
    """(frames per CPU second, fraction of frames with a located card)."""
    hits = sum(_run(detector, f) for f in frames)
    done, start = 0, time.process_time()
    while True:
        for frame in frames:
            _run(detector, frame)
        done += len(frames)
        elapsed = time.process_time() - start
        if elapsed >= MIN_SECONDS:
            return done / elapsed, hits / len(frames)


def main() -> None:
    cv2.setNumThreads(1)
    rng = np.random.default_rng(7)
    with_card, without = _frames(rng)
    detector = MarkerDetector(MARKERS)
    fps_card, detected = _fps(detector, with_card)
    fps_empty, false_hits = _fps(detector, without)
    fps_all, _ = _fps(detector, with_card + without)
    print(f"marker detector, 640x480, one core: {fps_all:.0f} frames/s")
    print(f"  with a card: {fps_card:.0f} frames/s, card located in {detected:.1%} of frames")
    print(f"  without:     {fps_empty:.0f} frames/s, false cards in {false_hits:.1%} of frames")
    print(
        json.dumps(
            {
                "fps": round(fps_all, 1),
                "fps_with_card": round(fps_card, 1),
                "fps_without_card": round(fps_empty, 1),
                "detected": round(detected, 3),
                "false_positive": round(false_hits, 3),
            }
        )
    )


if __name__ == "__main__":
    main()
