"""A disk cache of corpus frames, so that training runs again in seconds rather than hours.

Frames go to ``DIR/<seed>.npz`` (BGR uint8, depth as uint16 millimetres: the corpus' depth is
already in millimetre steps, mount and truth as small arrays). Only for iterating on the
verifier (put the folder under /tmp, never in the repository); the result is the same frame
as :func:`~tests.detection.corpus.generate.make_frame` gives, its depth rounded to 1 mm.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from tests.detection.corpus.generate import CAMERA, CorpusFrame, make_frame
from virtual_borders.detection import CameraMount

__all__ = ["cached_frames", "load", "save"]


def save(frame: CorpusFrame, path: Path) -> None:
    """Write ``frame`` to ``path`` (a temporary name, then renamed)."""
    mm = np.clip(np.nan_to_num(frame.depth, nan=0.0, posinf=0.0) * 1000.0 + 0.5, 0, 65535)
    spot = np.array(frame.spot if frame.spot is not None else (np.nan, np.nan))
    tmp = path.with_suffix(".tmp.npz")
    np.savez(
        tmp,
        bgr=frame.bgr,
        depth_mm=mm.astype(np.uint16),
        mount=np.array([frame.mount.z_m, frame.mount.pitch_rad]),
        spot=spot,
        sigma=np.array(frame.spot_sigma_px),
        meta=np.array([frame.kind, frame.floor]),
        seed=np.array(frame.seed),
    )
    tmp.replace(path)


def load(path: Path) -> CorpusFrame:
    """The frame that :func:`save` wrote."""
    with np.load(path) as data:
        spot = data["spot"]
        kind, floor = (str(x) for x in data["meta"])
        z, pitch = (float(x) for x in data["mount"])
        return CorpusFrame(
            int(data["seed"]),
            kind,
            floor,
            data["bgr"],
            (data["depth_mm"].astype(np.float32) / np.float32(1000.0)).astype(np.float32),
            CAMERA,
            CameraMount(z_m=z, pitch_rad=pitch),
            None if np.isnan(spot[0]) else (float(spot[0]), float(spot[1])),
            float(data["sigma"]),
        )


def cached_frames(seeds: Iterable[int], folder: Path | None) -> Iterator[CorpusFrame]:
    """The frames of ``seeds``, from ``folder`` where there, else made (and saved there)."""
    for seed in seeds:
        if folder is None:
            yield make_frame(seed)
            continue
        path = folder / f"{seed}.npz"
        if path.exists():
            yield load(path)
            continue
        frame = make_frame(seed)
        save(frame, path)
        yield frame


if __name__ == "__main__":  # python -m tests.detection.corpus.frame_cache DIR FIRST COUNT
    out, first, count = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    for i, _ in enumerate(cached_frames(range(first, first + count), out)):
        if i % 100 == 0:
            print(first + i, flush=True)
