"""The person's body and hand: where they stand, and how their hand shakes the dot.

Map-frame metres (REP 105), seconds. The person walks beside the border at ``standoff_m`` on
the side away from the keep-off area, at most ``walking_speed_mps``; the dot's tremor is an
angular jitter of the hand (``tremor_rad``, correlated over ``tremor_time_s``), so on the
floor it grows with the distance from the hand to the dot.
"""

from __future__ import annotations

import math

import numpy as np

from virtual_borders.sim.path import Polyline
from virtual_borders.sim.person.profile import PersonProfile

__all__ = ["Hand"]

#: Rounding allowance (m): a person this near where they want to stand does not move.
_EPS_M = 1e-9


class Hand:
    """Where the person stands and the tremor of their pointing hand."""

    def __init__(self, profile: PersonProfile, rng: np.random.Generator) -> None:
        self.profile = profile
        self.rng = rng
        #: where the person stands (map metres), None before the first step
        self.position_xy: tuple[float, float] | None = None
        self._tremor = (0.0, 0.0)  # the hand's angular error (rad), x and y

    def walk(
        self,
        aim: tuple[float, float],
        path: Polyline,
        keep_off_xy: tuple[float, float],
        dt: float,
    ) -> None:
        """Walk (for ``dt`` s) towards the point ``standoff_m`` beside ``aim``, across the
        border ``path`` from ``keep_off_xy``."""
        s = path.project(aim)
        tx, ty = path.tangent_at(s)
        nx, ny = -ty, tx
        kx, ky = keep_off_xy
        side = -1.0 if (kx - aim[0]) * nx + (ky - aim[1]) * ny > 0 else 1.0
        standoff = self.profile.standoff_m
        want = (aim[0] + side * nx * standoff, aim[1] + side * ny * standoff)
        if self.position_xy is None or dt <= 0:
            self.position_xy = want if self.position_xy is None else self.position_xy
            return
        gap = math.dist(want, self.position_xy)
        step = min(gap, self.profile.walking_speed_mps * dt)
        if gap > _EPS_M:
            f = step / gap
            px, py = self.position_xy
            self.position_xy = (px + f * (want[0] - px), py + f * (want[1] - py))

    def shake(self, aim: tuple[float, float], dt: float) -> tuple[float, float]:
        """Where the dot lands (map metres) when the person aims at ``aim``, ``dt`` s after
        the previous call."""
        p = self.profile
        if p.tremor_rad > 0 and dt > 0:
            decay = math.exp(-dt / p.tremor_time_s)
            # per axis what the arrays' element-wise operations were, from the same draws
            n = self.rng.standard_normal(2)
            gain = p.tremor_rad * math.sqrt(1 - decay * decay)
            tx, ty = self._tremor
            self._tremor = (tx * decay + gain * float(n[0]), ty * decay + gain * float(n[1]))
        px, py = self.position_xy or aim
        reach = math.hypot(math.dist((px, py), aim), p.hand_height_m)
        return aim[0] + self._tremor[0] * reach, aim[1] + self._tremor[1] * reach
