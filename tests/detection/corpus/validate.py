"""Verifier files side by side on the trainer's validation fifth (session 9), from its cache.

``python -m tests.detection.corpus.validate --cache DIR --model A.json [--model B.json ...]``
scores the cached candidates (:mod:`.train_verifier`'s ``samples-*.npz``) of the frames whose
seed is 0 mod 5 (the frames no model of the trainer is fitted on; never the held-back seeds)
as :func:`~virtual_borders.detection.verify.verify` decides (a frame with depth by the
model's :attr:`~virtual_borders.detection.verify.Verifier.depth_model` when it has one, with
its thresholds) and prints per model: the corpus' frame-level P / R with depth and colour
only, the first generator's and the plain frames', the false alarms in each negative class
(neg_glint split into frames whose glint is on a flat thing and on a dome), and the scripted
flat glints it refuses (:mod:`.scripted`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.generate import CLASSES, NEGATIVE_CLASSES
from tests.detection.corpus.plain import PLAIN_SEEDS
from tests.detection.corpus.scripted import glint_report
from virtual_borders.detection.verify import Verifier, load_verifier

__all__ = ["flat_glint_seed", "main", "shown", "summary"]


def flat_glint_seed(seed: int) -> bool:
    """Whether the neg_glint frame of ``seed`` has its glint on a flat thing (its glint
    stream's first draw, as the generator makes it on the first attempt)."""
    rng = np.random.default_rng([seed, 19, 0])
    rng.spawn(1)  # the depth stream
    return bool(rng.spawn(1)[0].random() >= 0.5)


def shown(model: Verifier, data: tv.Samples) -> tuple[tv.Bools, tv.Bools]:
    """Per (frame, mode): whether the verified path shows a detection, and whether the shown
    (best) candidate is the spot."""
    out, right = np.zeros(len(data.has_spot), bool), np.zeros(len(data.has_spot), bool)
    depth_model = model.depth_model or model
    for use, part in ((True, depth_model), (False, model)):
        best, ok = tv._frame_best(part.scores(data.x), data, part.threshold, part.paper_threshold)
        sel = data.depth == use
        out[sel], right[sel] = best[sel] >= part.threshold, ok[sel]
    return out, right


def _pr(show: tv.Bools, right: tv.Bools, data: tv.Samples, sel: tv.Bools) -> str:
    hits = int((show & right & sel).sum())
    p = hits / max(1, int((show & sel).sum()))
    r = hits / max(1, int((data.has_spot & sel).sum()))
    return f"{p:.3f} / {r:.3f}"


def summary(model: Verifier, data: tv.Samples) -> dict[str, str]:
    """The figures :func:`main` prints for one model."""
    show, right = shown(model, data)
    val = data.seed % 5 == 0
    plain = data.seed >= PLAIN_SEEDS.start
    corpus = val & (data.seed >= 0) & ~plain
    out = {
        "corpus depth": _pr(show, right, data, corpus & data.depth),
        "corpus colour": _pr(show, right, data, corpus & ~data.depth),
        "first generator depth": _pr(show, right, data, val & (data.seed < 0) & data.depth),
        "first generator colour": _pr(show, right, data, val & (data.seed < 0) & ~data.depth),
        "plain depth": _pr(show, right, data, val & plain & data.depth),
    }
    kind = np.where(data.seed >= 0, data.seed % len(CLASSES), -1)
    glint = kind == CLASSES.index("neg_glint")
    flat = np.array(
        [bool(g) and flat_glint_seed(int(s)) for s, g in zip(data.seed, glint, strict=True)]
    )
    for name in NEGATIVE_CLASSES:
        sel = corpus & (kind == CLASSES.index(name))
        groups = {"": sel}
        if name == "neg_glint":
            groups = {" flat": sel & flat, " dome": sel & ~flat}
        for suffix, part in groups.items():
            frames = int((part & data.depth).sum())
            alarms = [int((show & part & (data.depth == d)).sum()) for d in (True, False)]
            out[name + suffix] = f"{alarms[0]} / {alarms[1]} of {frames}"
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--model", type=Path, action="append", required=True)
    parser.add_argument("--no-scripted", action="store_true", help="skip the scripted glints")
    args = parser.parse_args(argv)
    data = tv.collect(1550, 300, args.cache, tv.PLAIN)
    for path in args.model:
        model = load_verifier(path)
        row = summary(model, data)
        if not args.no_scripted:
            rows = glint_report(model)
            refused = sum(bool(r["refused"]) for r in rows)
            scores = ", ".join(f"{r['score']:.2f}" for r in rows)
            row["scripted flat glints refused"] = f"{refused} of {len(rows)} ({scores})"
        print(json.dumps({"model": str(path), **row}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
