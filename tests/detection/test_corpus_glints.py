"""The second generator's glints on flat glossy red objects (session 9): drawn in neg_glint
frames only, from a random stream of their own, so that every other class's frames are the
frames they were; a flat object's highlight lies on it, at most 3 cm above the floor."""

from __future__ import annotations

import numpy as np
import pytest

from tests.detection.corpus import generate as gen
from tests.detection.corpus import train_verifier as tv
from tests.detection.corpus.generate import CLASSES, make_frame
from tests.detection.corpus.refresh_cache import frame_rows, same_samples
from tests.detection.corpus.validate import flat_glint_seed

GLINT = CLASSES.index("neg_glint")


def _flat(seed: int) -> bool:
    return flat_glint_seed(seed)


def _same(a: gen.CorpusFrame, b: gen.CorpusFrame) -> bool:
    mounts = [(f.mount.z_m, f.mount.pitch_rad) for f in (a, b)]  # CameraMount: eq by identity
    return (
        np.array_equal(a.bgr, b.bgr)
        and np.array_equal(a.depth, b.depth)
        and (a.spot, a.spot_sigma_px, a.floor) == (b.spot, b.spot_sigma_px, b.floor)
        and mounts[0] == mounts[1]
    )


def _refuse(*_: object) -> None:
    raise AssertionError("a glint-stream draw in a frame that is not neg_glint")


def test_no_other_class_draws_from_the_glint_stream(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gen, "_neg_glint", _refuse)
    monkeypatch.setattr(gen, "_flat_glint", _refuse)
    spawned: list[int] = []
    real_pick = gen._pick_floor

    def pick(kind: str, rng: np.random.Generator) -> str:  # after the streams are spawned
        spawned.append(rng.bit_generator.seed_seq.n_children_spawned)  # type: ignore[attr-defined]
        return real_pick(kind, rng)

    monkeypatch.setattr(gen, "_pick_floor", pick)
    kinds = [k for k in range(len(CLASSES)) if k != GLINT]
    for k in kinds:  # one frame of every other class, glints on domes among them
        frame = make_frame(k + len(CLASSES))
        assert frame.kind == CLASSES[k]
    assert len(spawned) >= len(kinds) and set(spawned) == {1}  # only the depth stream


def test_a_dome_glint_frame_is_the_frame_it_was() -> None:
    """A neg_glint frame whose stream chooses a dome is drawn by the session-8 code path
    (``_glint``) with the main stream untouched by the glint stream's spawning: the same
    frame as before; a flat one is another frame."""
    seeds = list(range(GLINT, 20 * len(CLASSES), len(CLASSES)))
    dome = next(s for s in seeds if not _flat(s))
    flat = next(s for s in seeds if _flat(s))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(gen, "_neg_glint", gen._glint)  # what neg_glint frames drew before
        before = {s: make_frame(s) for s in (dome, flat)}
    assert _same(make_frame(dome), before[dome])
    assert not _same(make_frame(flat), before[flat])


def _bare_scene(seed: int) -> gen._Scene:
    rng = np.random.default_rng([seed, 41])
    s = gen._scene(rng, rng.spawn(1)[0])
    s.albedo = gen._floor_albedo("dark", s)
    return s


@pytest.mark.parametrize("seed", range(6))
def test_a_flat_glint_lies_on_a_red_thing_on_the_floor(seed: int) -> None:
    s = _bare_scene(seed)
    floor_depth = s.depth.copy()
    gen._flat_glint(s, np.random.default_rng(seed))
    v, u = np.unravel_index(int(np.argmax(s.extra.max(axis=-1))), s.extra.shape[:2])
    assert s.extra[v, u].max() > 0.1  # a highlight (or the sheen around it)
    b, g, r = s.albedo[v, u]
    assert r > 3 * max(b, g)  # on the red thing
    height = s.mount.z_m - float(s.depth[v, u] * s.ray_down[v, u])
    assert -1e-4 <= height <= 0.031  # lying on the floor, not a dome
    changed = s.depth != floor_depth
    assert (floor_depth[changed] > s.depth[changed]).all()  # nearer where it has a top


def test_flat_glint_frames_are_half_the_glint_class() -> None:
    seeds = range(GLINT, 200 * len(CLASSES), len(CLASSES))
    share = np.mean([_flat(s) for s in seeds])
    assert 0.4 <= share <= 0.6


def test_a_cached_chunk_splits_into_frames_and_joins_back() -> None:
    rng = np.random.default_rng(3)
    counts = [2, 0, 3, 1, 0, 0]  # candidates per (frame, mode): 3 frames, two modes each
    index = np.repeat(np.arange(len(counts)), counts)
    n = len(index)
    data = tv.Samples(
        rng.random((n, 4)),
        rng.random(n) < 0.3,
        np.where(rng.random(n) < 0.5, np.inf, rng.random(n)),
        index,
        np.array([True, True, False, False, True, True]),
        np.array([7, 7, 27, 27, 41, 41]),
        np.array([True, False] * 3),
    )
    parts = [frame_rows(data, f) for f in range(3)]
    assert [len(p.y) for p in parts] == [2, 4, 0]
    assert parts[1].index.tolist() == [0, 0, 0, 1] and parts[1].seed.tolist() == [27, 27]
    assert same_samples(tv._join(parts), data)
    assert not same_samples(tv._join([parts[0], parts[2], parts[1]]), data)
