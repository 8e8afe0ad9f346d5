"""Polyline: known answers, and bit-identity with the straightforward numpy version it
replaced for speed (kept here as the reference: the simulated person's outcomes depend on
every bit of these values)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from virtual_borders.sim.path import Polyline

FloatArray = npt.NDArray[np.float64]


class _Reference:
    """The numpy Polyline as it was (the definition the fast one must equal)."""

    def __init__(self, points: FloatArray) -> None:
        self.points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        seg = np.diff(self.points, axis=0)
        self._seg = seg
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cumulative = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self.length_m = float(self.cumulative[-1])

    def _segment(self, s: float) -> tuple[int, float]:
        s = min(max(s, 0.0), self.length_m)
        i = int(np.searchsorted(self.cumulative, s, side="right") - 1)
        i = min(max(i, 0), len(self._seg) - 1)
        return i, s - float(self.cumulative[i])

    def point_at(self, s: float) -> tuple[float, float]:
        i, rest = self._segment(s)
        length = float(self._seg_len[i])
        f = rest / length if length > 0 else 0.0
        p = self.points[i] + f * self._seg[i]
        return float(p[0]), float(p[1])

    def tangent_at(self, s: float) -> tuple[float, float]:
        i, _ = self._segment(s)
        length = float(self._seg_len[i])
        if length == 0:
            return 1.0, 0.0
        return float(self._seg[i, 0] / length), float(self._seg[i, 1] / length)

    def project(self, xy: tuple[float, float], s_lo: float = 0.0, s_hi: float = np.inf) -> float:
        p = np.asarray(xy, dtype=np.float64)
        rel = p - self.points[:-1]
        with np.errstate(invalid="ignore", divide="ignore"):
            f = np.where(self._seg_len > 0, np.sum(rel * self._seg, axis=1) / self._seg_len**2, 0)
        s = self.cumulative[:-1] + np.clip(f, 0.0, 1.0) * self._seg_len
        s = np.clip(s, s_lo, min(s_hi, self.length_m))
        pts = np.array([self.point_at(float(v)) for v in s])
        d = np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1])
        return float(s[int(np.argmin(d))])


def _same(a: npt.ArrayLike, b: npt.ArrayLike) -> bool:
    """Equal values, nan equal to nan (both versions give nan on a degenerate polyline)."""
    return bool(np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True))


def test_known_answers_on_an_l() -> None:
    line = Polyline([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    assert line.length_m == 3.0
    assert line.point_at(0.5) == (0.5, 0.0)
    assert line.point_at(2.5) == (2.0, 0.5)
    assert line.point_at(-1.0) == (0.0, 0.0) and line.point_at(9.0) == (2.0, 1.0)
    assert line.tangent_at(1.0) == (1.0, 0.0) and line.tangent_at(2.5) == (0.0, 1.0)
    assert line.project((1.0, -0.3)) == 1.0
    assert line.project((2.4, 0.7)) == 2.7
    assert line.project((2.4, 0.7), 0.0, 1.5) == 1.5  # limited to s <= 1.5
    np.testing.assert_array_equal(line.points_at([0.5, 2.5]), [[0.5, 0.0], [2.0, 0.5]])


coord = st.floats(-5.0, 5.0, allow_nan=False)
point = st.tuples(coord, coord)


@settings(max_examples=300, derandomize=True, deadline=None)
@given(
    st.lists(point, min_size=2, max_size=9),
    st.integers(0, 8),
    point,
    st.floats(-1.0, 30.0),
    st.floats(-1.0, 30.0),
)
def test_equals_the_numpy_version_bit_for_bit(
    pts: list[tuple[float, float]],
    repeat: int,
    xy: tuple[float, float],
    s_lo: float,
    span: float,
) -> None:
    pts = [*pts[: repeat + 1], pts[min(repeat, len(pts) - 1)], *pts[repeat + 1 :]]  # a 0 m segment
    fast, ref = Polyline(pts), _Reference(np.array(pts))
    assert fast.length_m == ref.length_m
    for s in (s_lo, span, 0.0, ref.length_m, ref.length_m / 3, s_lo + span):
        assert _same(fast.point_at(s), ref.point_at(s))
        assert _same(fast.tangent_at(s), ref.tangent_at(s))
    assert _same(fast.project(xy), ref.project(xy))
    assert _same(fast.project(xy, s_lo, s_lo + span), ref.project(xy, s_lo, s_lo + span))
    assert _same(fast.project(xy, s_lo, math.inf), ref.project(xy, s_lo, math.inf))
    arcs = np.array([s_lo, span, s_lo + span])
    assert _same(fast.points_at(arcs), np.array([ref.point_at(float(v)) for v in arcs]))


@pytest.mark.parametrize("s", [float("nan"), float("inf"), -float("inf")])
def test_odd_arc_lengths_are_handled_as_the_numpy_version(s: float) -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    fast, ref = Polyline(pts), _Reference(pts)
    assert _same(fast.point_at(s), ref.point_at(s))
    assert _same(fast.tangent_at(s), ref.tangent_at(s))


def test_asking_project_the_same_question_again_gets_the_same_answer() -> None:
    line = Polyline([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
    first = line.project((1.9, 0.4))
    assert line.project((1.9, 0.4)) == first and line.project((1.9, 0.4), 0.0) == first
    window = line.project((1.9, 0.4), 2.5, 3.0)  # another window: asked anew
    assert window == 2.5 and line.project((0.5, 0.9)) == pytest.approx(4.5)
    assert line.project((1.9, 0.4)) == first == pytest.approx(2.4)
