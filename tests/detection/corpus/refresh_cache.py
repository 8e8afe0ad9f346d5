"""Re-collect the trainer's cached candidates of one corpus class after the generator changed
that class alone (session 9: neg_glint frames got flat glossy red objects).

``python -m tests.detection.corpus.refresh_cache --cache DIR [--kind neg_glint]`` rewrites
every corpus chunk ``DIR/samples-<first seed>.npz`` of :mod:`.train_verifier` (the tuning and
the extra seeds; the first generator's and the plain chunks have no corpus class): the frames
of class ``--kind`` are rendered again (:func:`~tests.detection.corpus.generate.make_frame`)
and their candidates collected as :func:`~tests.detection.corpus.train_verifier.samples`
collects them; every other frame's rows are kept as they were. Stale frames of that class in
``DIR/frames`` are removed (the trainer would read them back), and patch files
(``patches-*.npz``, :mod:`.patch_cache`) of a rewritten chunk too, since they no longer match.
It prints how many re-collected frames gave exactly the rows they had (the frames the change
left as they were: a check that the cache matches the code).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.generate import CLASSES, make_frame
from virtual_borders.detection import DetectorConfig

__all__ = ["frame_rows", "main", "refresh_chunk", "same_samples"]


def frame_rows(data: tv.Samples, frame: int) -> tv.Samples:
    """The samples of the ``frame``-th frame of ``data`` (its two (frame, mode) entries, with
    depth then without, and their candidates), indexed from 0."""
    entries = slice(2 * frame, 2 * frame + 2)
    rows = (data.index >= 2 * frame) & (data.index < 2 * frame + 2)
    return tv.Samples(
        data.x[rows],
        data.y[rows],
        data.err[rows],
        data.index[rows] - 2 * frame,
        data.has_spot[entries],
        data.seed[entries],
        data.depth[entries],
    )


def same_samples(a: tv.Samples, b: tv.Samples) -> bool:
    """Whether two samples are equal, array by array."""
    return all(
        np.array_equal(getattr(a, f), getattr(b, f), equal_nan=f in ("x", "err"))
        for f in ("x", "y", "err", "index", "has_spot", "seed", "depth")
    )


def refresh_chunk(data: tv.Samples, kind: str) -> tuple[tv.Samples, int, int]:
    """``data`` with the frames of ``kind`` collected again; how many were, and how many of
    them gave the rows they had."""
    if len(data.seed) % 2 or not (data.seed[0::2] == data.seed[1::2]).all():
        raise ValueError("not a chunk of frames with two modes each")
    config = DetectorConfig.verified()
    parts, redone, unchanged = [], 0, 0
    for f, seed in enumerate(data.seed[0::2].tolist()):
        old = frame_rows(data, f)
        if seed < 0 or CLASSES[seed % len(CLASSES)] != kind:
            parts.append(old)
            continue
        new = tv.samples([make_frame(seed)], config)
        redone += 1
        unchanged += same_samples(old, new)
        parts.append(new)
    return tv._join(parts), redone, unchanged


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--kind", default="neg_glint", choices=CLASSES)
    args = parser.parse_args(argv)
    cache: Path = args.cache
    starts = list(tv.TUNING_USED[:: tv.CHUNK]) + list(tv.EXTRA_SEEDS[: 1_000_000 : tv.CHUNK])
    total = same = 0
    for first in starts:
        path = cache / f"samples-{first}.npz"
        if not path.exists():
            continue
        data, redone, unchanged = refresh_chunk(tv.Samples.load(path), args.kind)
        total, same = total + redone, same + unchanged
        print(f"{path.name}: {redone} {args.kind} frames, {unchanged} unchanged", flush=True)
        if redone == unchanged:
            continue  # nothing changed in this chunk
        for seed in set(data.seed.tolist()):
            if CLASSES[seed % len(CLASSES)] == args.kind:
                (cache / "frames" / f"{seed}.npz").unlink(missing_ok=True)
        (cache / f"patches-{first}.npz").unlink(missing_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        data.save(tmp)
        tmp.replace(path)
    print(f"{total} frames re-collected, {same} gave the rows they had")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
