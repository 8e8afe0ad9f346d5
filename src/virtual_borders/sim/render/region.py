"""Region rendering: a frame whose pixels are rendered when a reader asks for them.

The fast renderer (:class:`~virtual_borders.sim.render.fast.RgbdRenderer`) can render any
pixel rectangle of a frame with every pixel equal to the bit to the whole frame's (the scene
pass reads only a pixel's own tables, the colour and depth noise come from banks at the
frame's random offset moved by the pixel's own position). :class:`RegionFrame` is a frame
begun by :meth:`RgbdRenderer.begin`: its random draws are made, its colour and depth buffers
exist, and rectangles are rendered into them on :meth:`RegionFrame.ensure`;
:meth:`RegionFrame.complete` renders what is left. It is the
:class:`~virtual_borders.teaching.protocols.FrameFill` of a simulated
:class:`~virtual_borders.teaching.protocols.SensorFrame`.

Rectangles here are ``(v_lo, v_hi, u_lo, u_hi)`` tuples, half-open; :func:`subtract` gives
disjoint rectangles covering what some rectangles cover and others do not, so no pixel is
rendered twice (the sensor pass would overwrite the light the spot added).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from virtual_borders.frames import Pose2D
from virtual_borders.teaching.protocols import PixelRect

if TYPE_CHECKING:
    from virtual_borders.sim.render.fast import RgbdRenderer

__all__ = ["Rect", "RegionFrame", "area", "subtract"]

Rect = tuple[int, int, int, int]  # (v_lo, v_hi, u_lo, u_hi), half-open


def _union(intervals: list[tuple[int, int]]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for lo, hi in sorted(intervals):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def _minus(want: list[tuple[int, int]], have: list[tuple[int, int]]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for w_lo, hi in want:
        lo = w_lo
        for h_lo, h_hi in have:
            if h_hi <= lo or h_lo >= hi:
                continue
            if h_lo > lo:
                out.append((lo, h_lo))
            lo = max(lo, h_hi)
            if lo >= hi:
                break
        if lo < hi:
            out.append((lo, hi))
    return out


def _columns(rects: Sequence[Rect], v_a: int, v_b: int) -> list[tuple[int, int]]:
    """The union of the column intervals of the rectangles covering rows ``v_a..v_b``."""
    return _union([(r[2], r[3]) for r in rects if r[0] <= v_a and r[1] >= v_b and r[2] < r[3]])


def subtract(wanted: Sequence[Rect], done: Sequence[Rect]) -> list[Rect]:
    """Disjoint rectangles covering the pixels of ``wanted`` that no rectangle of ``done``
    covers (bands of rows between the rectangles' edges; a band continues the rectangle
    above it when its columns are the same)."""
    if not done and len(wanted) == 1:
        return [wanted[0]] if wanted[0][0] < wanted[0][1] and wanted[0][2] < wanted[0][3] else []
    edges = sorted({r[0] for r in (*wanted, *done)} | {r[1] for r in (*wanted, *done)})
    out: list[Rect] = []
    open_: dict[tuple[int, int], int] = {}  # columns -> index in out of the rect ending here
    for v_a, v_b in itertools.pairwise(edges):
        spans = _minus(_columns(wanted, v_a, v_b), _columns(done, v_a, v_b))
        next_open: dict[tuple[int, int], int] = {}
        for span in spans:
            k = open_.get(span)
            if k is not None and out[k][1] == v_a:
                out[k] = (out[k][0], v_b, span[0], span[1])
            else:
                k = len(out)
                out.append((v_a, v_b, span[0], span[1]))
            next_open[span] = k
        open_ = next_open
    return out


def area(rects: Sequence[Rect]) -> int:
    """Pixels in disjoint rectangles."""
    return sum((r[1] - r[0]) * (r[3] - r[2]) for r in rects)


class RegionFrame:
    """A frame begun by :meth:`RgbdRenderer.begin`: ``bgr`` and ``depth`` hold the frame's
    pixels where :meth:`ensure` (or :meth:`complete`) has rendered them, and whatever the
    renderer's ``unrendered`` fill put there elsewhere (uninitialised memory without one).

    The first rectangle rendered also renders the laser spot's and the standby LEDs' windows
    (their light depends on the colours under them), and adds their light."""

    def __init__(
        self,
        renderer: RgbdRenderer,
        *,
        pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        noise: tuple[int, int, float],
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.uint16],
    ) -> None:
        self._renderer = renderer
        self.pose = pose
        self.spot_xy = spot_xy
        self.noise = noise  # the frame's (oy, ox) noise offsets and exposure gain
        self.bgr = bgr
        self.depth = depth
        self.done: list[Rect] = []  # rendered so far (disjoint)
        self.lit = False  # the spot's and the LEDs' light added

    @property
    def rendered_px(self) -> int:
        """Pixels rendered so far."""
        return area(self.done)

    @property
    def is_complete(self) -> bool:
        h, w = self.depth.shape
        return not subtract([(0, h, 0, w)], self.done)

    def ensure(self, rect: PixelRect) -> None:
        """Render the pixels of ``rect`` (clipped to the frame) not rendered yet."""
        h, w = self.depth.shape
        v_lo, v_hi = max(rect.v_lo, 0), min(rect.v_hi, h)
        u_lo, u_hi = max(rect.u_lo, 0), min(rect.u_hi, w)
        if v_lo < v_hi and u_lo < u_hi:
            self._renderer.fill(self, (v_lo, v_hi, u_lo, u_hi))

    def complete(self) -> None:
        """Render every pixel not rendered yet: the frame is then the whole render's."""
        h, w = self.depth.shape
        self._renderer.fill(self, (0, h, 0, w))
