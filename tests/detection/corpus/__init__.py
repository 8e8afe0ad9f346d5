"""A second, independent appearance corpus for the laser-spot detector (no code shared with
the simulator's renderer nor with ``tests/detection/laser_frames.py``).

See :mod:`.generate`: a physically grounded camera (linear irradiance, vignetting, white
balance, auto-exposure, optical blur, shot and read noise, blooming, a Bayer mosaic demosaiced
by OpenCV, a response curve, JPEG) looking at a textured floor plane with distractors and,
in most classes, a laser spot. Each frame carries its class and the true spot pixel.
"""

from tests.detection.corpus.generate import (
    CAMERA,
    CLASSES,
    HELD_BACK_SEEDS,
    NEGATIVE_CLASSES,
    SPOT_CLASSES,
    TUNING_SEEDS,
    CorpusFrame,
    make_frame,
    make_session,
)

__all__ = [
    "CAMERA",
    "CLASSES",
    "HELD_BACK_SEEDS",
    "NEGATIVE_CLASSES",
    "SPOT_CLASSES",
    "TUNING_SEEDS",
    "CorpusFrame",
    "make_frame",
    "make_session",
]
