"""Every training candidate's raw patch (:func:`~tests.detection.corpus.patchnet.raw_patches`)
and cues, for the patch-network experiment (:mod:`.train_patchnet`).

``python -m tests.detection.corpus.patch_cache --cache DIR`` writes ``DIR/patches-<chunk>.npz``
and the verifier trainer's ``DIR/samples-<chunk>.npz`` in one pass over the same frames as
:func:`~tests.detection.corpus.train_verifier.collect` (frames from ``DIR/frames``, made where
missing), so that patches and cues are the same candidates in the same order.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.generate import CorpusFrame
from tests.detection.corpus.patchnet import SIDE, raw_patches
from tests.detection.corpus.plain import plain_frames
from virtual_borders.detection import DetectorConfig, SpotDetection
from virtual_borders.detection.stages import Geometry

__all__ = ["Patches", "collect_patches", "patches"]


@dataclasses.dataclass(frozen=True, eq=False)
class Patches:
    """Every candidate's B, G, R patch (uint8) and height patch (float16, NaN unknown)."""

    pixels: npt.NDArray[np.uint8]
    height: npt.NDArray[np.float16]
    index: npt.NDArray[np.int64]

    def save(self, path: Path) -> None:
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, pixels=self.pixels, height=self.height, index=self.index)
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> Patches:
        with np.load(path) as data:
            return cls(data["pixels"], data["height"], data["index"])


def patches(frames: Iterable[CorpusFrame], config: DetectorConfig) -> tuple[tv.Samples, Patches]:
    """:func:`~tests.detection.corpus.train_verifier.samples` and the same candidates'
    patches, in one pass."""
    pix: list[npt.NDArray[np.uint8]] = []
    hts: list[npt.NDArray[np.float16]] = []

    def keep(frame: CorpusFrame, found: list[SpotDetection], geometry: Geometry) -> None:
        p, h = raw_patches(frame.bgr, found, geometry)
        pix.append(p)
        hts.append(h.astype(np.float16))

    samples = tv.samples(frames, config, keep)
    return samples, Patches(
        np.concatenate(pix) if pix else np.zeros((0, SIDE, SIDE, 3), np.uint8),
        np.concatenate(hts) if hts else np.zeros((0, SIDE, SIDE), np.float16),
        samples.index.copy(),
    )


def _chunk(
    name: str, make: Callable[[], list[CorpusFrame]], cache: Path
) -> tuple[tv.Samples, Patches]:
    """A chunk's samples and patches, written together (``samples-<name>.npz``, the
    trainer's cache, and ``patches-<name>.npz``) when not yet there."""
    path, samples_path = cache / f"patches-{name}.npz", cache / f"samples-{name}.npz"
    if path.exists() and samples_path.exists():
        return tv.Samples.load(samples_path), Patches.load(path)
    samples, data = patches(make(), DetectorConfig.verified())
    samples.save(samples_path)
    data.save(path)
    return samples, data


def collect_patches(extra: int, first_generator: int, cache: Path, plain: int) -> Patches:
    """The patches of :func:`~tests.detection.corpus.train_verifier.collect`'s frames."""
    frames_dir = cache / "frames"
    parts: list[tuple[tv.Samples, Patches]] = []
    for k in range(0, len(tv.TUNING_USED), tv.CHUNK):
        chunk = tv.TUNING_USED[k : k + tv.CHUNK]
        make = functools.partial(tv._frames, chunk, frames_dir)
        parts.append(_chunk(str(chunk[0]), make, cache))
    for k in range(0, first_generator, tv.CHUNK):
        n = min(tv.CHUNK, first_generator - k)
        make = functools.partial(tv.first_generator_frames, n, k)
        parts.append(_chunk(f"first-{k}-{n}", make, cache))
    for k in range(0, extra, tv.CHUNK):
        chunk = tv.EXTRA_SEEDS[k : min(k + tv.CHUNK, extra)]
        make = functools.partial(tv._frames, chunk, frames_dir)
        parts.append(_chunk(str(chunk[0]), make, cache))
    for k in range(0, plain, tv.CHUNK):
        n = min(tv.CHUNK, plain - k)
        parts.append(_chunk(f"plain-{k}-{n}", functools.partial(plain_frames, n, k), cache))
    offsets = np.cumsum([0] + [len(s.has_spot) for s, _ in parts])
    return Patches(
        np.concatenate([p.pixels for _, p in parts]),
        np.concatenate([p.height for _, p in parts]),
        np.concatenate([p.index + o for (_, p), o in zip(parts, offsets.tolist(), strict=False)]),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--extra", type=int, default=1550)
    parser.add_argument("--first-generator", type=int, default=300)
    parser.add_argument("--plain", type=int, default=tv.PLAIN)
    args = parser.parse_args(argv)
    data = collect_patches(args.extra, args.first_generator, args.cache, args.plain)
    print(len(data.index), "patches")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
