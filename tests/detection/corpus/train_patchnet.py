"""Train the experimental patch network (:mod:`.patchnet`) and weigh it against the trees.

``python -m tests.detection.corpus.train_patchnet --cache DIR --out FILE.json [--cues]
[--epochs N]`` reads the verifier trainer's cached samples and the patches of the same
candidates (:mod:`.patch_cache`, which fills the cache first when they are not there: the
frames, the candidates and their cues as :mod:`.train_verifier` collects them), fits the
network on the same 4/5 of the frames (labels and weights of
:func:`~tests.detection.corpus.train_verifier.training_labels`), fits the trees as
:func:`~tests.detection.corpus.train_verifier.train` does, and prints, for the network alone
and for the trees' logit plus w times the network's, the lowest threshold with precision >=
0.975 on the validation fifth's frames with depth and the validation figures there
(:func:`combine`). ``--cues``: the verifier's 42 cues join the network's pooled features.
``FILE.json`` gets the table and the network. JAX and optax (the ``train`` extra) only here;
the network runs with numpy (checked against JAX). Fixed seeds, one thread.
"""

from __future__ import annotations

import os

os.environ.setdefault(
    "XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
)

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.patch_cache import collect_patches
from tests.detection.corpus.patchnet import (
    CHANNELS,
    PatchNet,
    check_input,
    network_input,
    scale_cues,
)
from tests.detection.corpus.plain import PLAIN_SEEDS
from virtual_borders.atomic import write_text_atomic

__all__ = ["combine", "fit_patchnet", "main"]

CONVS = (8, 16, 16)
POOL_AFTER = (0,)
HIDDEN = 32
CHECK_SEED = 19
EPOCHS, BATCH, LEARNING_RATE, WEIGHT_DECAY = 6, 256, 2e-3, 1e-4
Floats = npt.NDArray[np.float64]
F32 = npt.NDArray[np.float32]
if TYPE_CHECKING:
    from jax import Array

    Params = dict[str, Array]


def _init(rng: np.random.Generator, cues: int = 0) -> dict[str, F32]:
    params: dict[str, F32] = {}
    c = len(CHANNELS)
    for i, o in enumerate(CONVS):
        params[f"conv{i}_w"] = (rng.standard_normal((o, c, 3, 3)) * np.sqrt(2.0 / (9 * c))).astype(
            np.float32
        )
        params[f"conv{i}_b"] = np.zeros(o, np.float32)
        c = o
    for i, (a, b) in enumerate(((2 * c + cues, HIDDEN), (HIDDEN, 1))):
        params[f"dense{i}_w"] = (rng.standard_normal((a, b)) * np.sqrt(2.0 / a)).astype(np.float32)
        params[f"dense{i}_b"] = np.zeros(b, np.float32)
    return params


def _forward(params: Params, x: Array | F32, cues: Array | F32) -> Array:
    import jax
    import jax.numpy as jnp

    h = jnp.asarray(x)
    for i in range(len(CONVS)):
        h = jax.lax.conv_general_dilated(
            h, params[f"conv{i}_w"], (1, 1), "VALID", dimension_numbers=("NCHW", "OIHW", "NCHW")
        )
        h = jax.nn.relu(h + params[f"conv{i}_b"][None, :, None, None])
        if i in POOL_AFTER:
            n, c, hh, ww = h.shape
            h = h[:, :, : hh // 2 * 2, : ww // 2 * 2].reshape(n, c, hh // 2, 2, ww // 2, 2)
            h = h.max(axis=(3, 5))
    z = jnp.concatenate([h.max(axis=(2, 3)), h.mean(axis=(2, 3)), cues], axis=1)
    z = jax.nn.relu(z @ params["dense0_w"] + params["dense0_b"])
    return (z @ params["dense1_w"] + params["dense1_b"])[:, 0]


def _augment(x: F32, k: int) -> F32:
    """One of the 8 flips and quarter turns of the patches (the spot has no orientation)."""
    out = np.rot90(x, k % 4, axes=(2, 3))
    if k >= 4:
        out = out[:, :, :, ::-1]
    return np.ascontiguousarray(out)


@dataclasses.dataclass(frozen=True, eq=False)
class Inputs:
    """The raw patches, turned into the network's input a batch at a time."""

    pixels: npt.NDArray[np.uint8]
    height: npt.NDArray[np.float16]

    def __len__(self) -> int:
        return len(self.pixels)

    def __getitem__(self, idx: npt.NDArray[np.int64]) -> F32:
        return network_input(self.pixels[idx], self.height[idx].astype(np.float32))

    def rows(self, start: int, stop: int) -> F32:
        return self[np.arange(start, min(stop, len(self)))]


def logits(net: PatchNet, x: Inputs, cues: Floats) -> Floats:
    """The network's logit of every candidate, 4096 at a time."""
    parts = [net.logits(x.rows(k, k + 4096), cues[k : k + 4096]) for k in range(0, len(x), 4096)]
    return np.concatenate(parts) if parts else np.zeros(0)


def cue_scaling(cues: Floats) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The median and the interquartile range (at least 1e-3) of each cue."""
    q25, q50, q75 = np.percentile(cues, [25, 50, 75], axis=0)
    return tuple(q50.tolist()), tuple(np.maximum(q75 - q25, 1e-3).tolist())


def fit_patchnet(
    x: Inputs,
    y: npt.NDArray[np.bool_],
    weight: Floats,
    epochs: int = EPOCHS,
    cues: Floats | None = None,
) -> PatchNet:
    """AdamW with cosine decay on the weighted logistic loss, batches in a fixed order;
    ``cues``: the candidates' cues when the network takes them (scaled on the training rows)."""
    import jax
    import jax.numpy as jnp
    import optax

    rng = np.random.default_rng(0)
    keep = np.flatnonzero(weight > 0)
    scaling = None if cues is None else cue_scaling(cues[keep])
    c_in = (
        np.zeros((len(x), 0), np.float32)
        if scaling is None or cues is None
        else scale_cues(cues, *scaling)
    )
    params = {k: jnp.asarray(v) for k, v in _init(rng, c_in.shape[1]).items()}
    steps = epochs * (len(keep) // BATCH)
    opt = optax.adamw(optax.cosine_decay_schedule(LEARNING_RATE, steps), weight_decay=WEIGHT_DECAY)
    state = opt.init(params)

    def loss(p: Params, xb: F32, cb: F32, yb: F32, wb: F32) -> Array:
        logit = _forward(p, xb, cb)
        return jnp.sum(wb * optax.sigmoid_binary_cross_entropy(logit, yb)) / jnp.sum(wb)

    @jax.jit
    def step(  # noqa: PLR0917
        p: Params, s: object, xb: F32, cb: F32, yb: F32, wb: F32
    ) -> tuple[Params, object, Array]:
        value, grads = jax.value_and_grad(loss)(p, xb, cb, yb, wb)
        updates, s = opt.update(grads, s, p)
        return optax.apply_updates(p, updates), s, value

    for epoch in range(epochs):
        order = keep[rng.permutation(len(keep))]
        total = 0.0
        start = time.perf_counter()
        for b in range(len(keep) // BATCH):
            idx = np.sort(order[b * BATCH : (b + 1) * BATCH])
            xb = _augment(x[idx], int(rng.integers(8)))
            params, state, value = step(
                params,
                state,
                xb,
                c_in[idx],
                y[idx].astype(np.float32),
                weight[idx].astype(np.float32),
            )
            total += float(value)
        print(
            f"epoch {epoch}: loss {total / max(1, len(keep) // BATCH):.4f}"
            f" ({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    arrays = {k: np.asarray(v, np.float32) for k, v in params.items()}
    convs = tuple((arrays[f"conv{i}_w"], arrays[f"conv{i}_b"]) for i in range(len(CONVS)))
    dense = tuple((arrays[f"dense{i}_w"], arrays[f"dense{i}_b"]) for i in range(2))
    forward = jax.jit(_forward)
    probe = check_input(CHECK_SEED, 16)
    no_cues = np.zeros((16, c_in.shape[1]), np.float32)
    check = (CHECK_SEED, tuple(float(v) for v in np.asarray(forward(params, probe, no_cues))))
    net = PatchNet(convs, dense, POOL_AFTER, check, *(scaling or (None, None)))
    expected = np.asarray(forward(params, x.rows(0, 512), c_in[:512]))
    raw = None if cues is None else cues[:512]
    if not np.allclose(
        net.logits(x.rows(0, 512), raw), expected, atol=1e-3 * (1 + np.abs(expected))
    ):
        raise RuntimeError("the numpy network does not reproduce JAX's logits")
    return net


def combine(
    trees: Floats, net: Floats, data: tv.Samples, weights: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5)
) -> dict[str, dict[str, float]]:
    """For each weight w of the network's logit (added to the trees'), the lowest threshold
    with precision >= TARGET_PRECISION on the validation frames with depth and the
    validation figures there."""
    frame_val = data.seed % 5 == 0
    plain = data.seed >= PLAIN_SEEDS.start
    pick = frame_val & data.depth & ~plain
    corpus = (data.seed >= 0) & ~plain
    out: dict[str, dict[str, float]] = {}
    for w in (*weights, -1.0):  # -1: the network alone
        logit = net if w < 0 else trees + w * net
        scores = 1.0 / (1.0 + np.exp(-np.clip(logit, -50, 50)))
        best, right = tv.frame_scores(scores, data.y, data.index, len(data.has_spot))

        def precision(t: float, best: Floats = best, right: npt.NDArray[np.bool_] = right) -> float:
            return tv.pr_at(best[pick], right[pick], data.has_spot[pick], t)[0]

        chosen = next(
            (float(t) for t in tv.GRID if precision(float(t)) >= tv.TARGET_PRECISION), 0.99
        )
        figures = {"threshold": chosen}
        for name, sel in (
            ("val_depth", frame_val & corpus & data.depth),
            ("val_colour", frame_val & corpus & ~data.depth),
            ("val_first", frame_val & (data.seed < 0)),
            ("val_plain", frame_val & plain),
        ):
            p, r = tv.pr_at(best[sel], right[sel], data.has_spot[sel], chosen)
            figures[f"{name}_p"], figures[f"{name}_r"] = round(p, 4), round(r, 4)
        out["net" if w < 0 else f"w={w}"] = figures
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--epochs", type=int, default=EPOCHS)
    parser.add_argument("--cues", action="store_true", help="the 42 cues join the network")
    parser.add_argument("--out", type=Path, required=True, help="the table and the network")
    args = parser.parse_args(argv)
    data = tv.collect(1550, 300, args.cache, tv.PLAIN)
    patches = collect_patches(1550, 300, args.cache, tv.PLAIN)
    if not np.array_equal(patches.index, data.index):
        raise RuntimeError("patches and samples are not the same candidates")
    x = Inputs(patches.pixels, patches.height)
    y, weight = tv.training_labels(data)
    val = (data.seed % 5 == 0)[data.index]
    cues = data.x if args.cues else None
    net = fit_patchnet(x, y, np.where(val, 0.0, weight), args.epochs, cues)
    net_logit = logits(net, x, data.x)
    model, _ = tv.train(data)
    scores = np.clip(model.scores(data.x), 1e-12, 1 - 1e-12)
    tree_logit = np.log(scores / (1 - scores))
    table = combine(tree_logit, net_logit, data)
    for k, v in table.items():
        print(k, json.dumps(v))
    out = {"table": table, "network": net.to_dict()}
    write_text_atomic(args.out, json.dumps(out) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
