"""A polyline parametrised by arc length (metres), for the person walking a border.

The simulated person asks for points, tangents and projections several times a step, one at
a time, on borders of a few segments: those are scalar Python arithmetic on lists made once
(``bisect`` instead of a numpy search, no small arrays; :meth:`Polyline.project` loops over
the segments and takes one ``np.hypot`` of the candidates). Every value is computed by the
same float64 operations, in the same order, as the straightforward numpy version, so results
are bit-identical to it (tests/sim/test_sim_path.py compares them).
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np
import numpy.typing as npt

__all__ = ["Polyline"]

FloatArray = npt.NDArray[np.float64]


def _divide(a: float, b: float) -> float:
    """``a / b`` as numpy divides (inf or nan for a zero ``b``, as a length's square that
    underflows)."""
    if b != 0:
        return a / b
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.divide(a, b))


class Polyline:
    """Points (N, 2) metres joined by segments; ``s`` is the arc length from the first point."""

    def __init__(self, points: npt.ArrayLike) -> None:
        self.points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        seg = np.diff(self.points, axis=0)
        self._seg = seg
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cumulative = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self.length_m = float(self.cumulative[-1])
        # the same values as Python floats, for the scalar look-ups
        self._cum_list: list[float] = self.cumulative.tolist()
        self._pts_list: list[list[float]] = self.points.tolist()
        self._seg_list: list[list[float]] = seg.tolist()
        self._len_list: list[float] = self._seg_len.tolist()
        self._last = max(len(self._seg_list) - 1, 0)
        self._safe_len = np.where(self._seg_len > 0, self._seg_len, 1.0)
        # project's last question and answer (the person asks the same one while holding still)
        self._last_project: tuple[tuple[float, ...], float] | None = None

    def _segment(self, s: float) -> tuple[int, float]:
        s = min(max(s, 0.0), self.length_m)
        i = bisect_right(self._cum_list, s) - 1
        i = min(max(i, 0), self._last)
        return i, float(s - self._cum_list[i])

    def point_at(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` (clamped to the ends)."""
        i, rest = self._segment(s)
        length = self._len_list[i]
        f = rest / length if length > 0 else 0.0
        p, d = self._pts_list[i], self._seg_list[i]
        return float(p[0] + f * d[0]), float(p[1] + f * d[1])

    def tangent_at(self, s: float) -> tuple[float, float]:
        """Unit direction of travel at arc length ``s``."""
        i, _ = self._segment(s)
        length = self._len_list[i]
        if length == 0:
            return 1.0, 0.0
        d = self._seg_list[i]
        return float(d[0] / length), float(d[1] / length)

    def points_at(self, s: npt.ArrayLike) -> FloatArray:
        """:meth:`point_at` of every arc length in ``s`` (1-D), as (N, 2)."""
        s = np.minimum(np.maximum(np.asarray(s, dtype=np.float64), 0.0), self.length_m)
        i = np.searchsorted(self.cumulative, s, side="right") - 1
        i = np.minimum(np.maximum(i, 0), self._last)
        rest = s - self.cumulative[i]
        length = self._seg_len[i]
        f = np.where(length > 0, rest / self._safe_len[i], 0.0)
        out: FloatArray = self.points[i] + f[:, None] * self._seg[i]
        return out

    def project(self, xy: tuple[float, float], s_lo: float = 0.0, s_hi: float = np.inf) -> float:
        """Arc length of the point of the polyline nearest ``xy`` with s in [s_lo, s_hi]:
        each segment's nearest point (clipped to the segment and to [s_lo, s_hi]), the
        nearest of those (the first of equals). The same question as the last call's (the
        same bits, signs of zeros too) gets the last answer without asking again."""
        px, py = float(xy[0]), float(xy[1])
        signs = (math.copysign(1.0, px), math.copysign(1.0, py), math.copysign(1.0, s_lo))
        key = (px, py, s_lo, s_hi, *signs)
        last = self._last_project
        if last is not None and last[0] == key:
            return last[1]
        hi = min(s_hi, self.length_m)
        ss: list[float] = []
        dxs: list[float] = []
        dys: list[float] = []
        for (ax, ay), (dx, dy), length, cum in zip(
            self._pts_list, self._seg_list, self._len_list, self._cum_list, strict=False
        ):
            f = _divide((px - ax) * dx + (py - ay) * dy, length * length) if length > 0 else 0.0
            s = cum + min(max(f, 0.0), 1.0) * length
            s = min(max(s, s_lo), hi)
            x, y = self.point_at(s)
            ss.append(s)
            dxs.append(x - px)
            dys.append(y - py)
        d = np.hypot(np.array(dxs), np.array(dys))
        out = float(ss[int(d.argmin())])
        self._last_project = (key, out)
        return out
