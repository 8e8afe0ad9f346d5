"""What the simulated person sees of the room, and what they have learnt of the robot's view.

Positions are map-frame metres (REP 105); a bearing is radians from the robot's heading, left
positive. :class:`RobotView` is the part of the floor where the robot's camera finds the dot,
as a trained user knows it from practice (measured with the default camera and detector: see
``tests/sim/test_sim_person_view.py``). :class:`Floor` knows where there is floor to point at
(the prior map: walls and furniture stop the dot) and where sunlight washes the dot out (the
scenario's sun patches: the person sees the bright floor, and their own dot fading on it).
Nothing here reads the robot's internal state: only its pose, which the person sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.ndimage import distance_transform_edt

from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.sim.person.tuning import FloorTuning
from virtual_borders.sim.scenario import Scenario

if TYPE_CHECKING:
    from virtual_borders.sim.person.belief import Beliefs

__all__ = ["Floor", "RobotView", "polar", "relative"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
#: Rounding allowance for comparing lengths (m) and angles (rad), far below any tolerance.
_EPS = 1e-9


def relative(xy: tuple[float, float], robot: Pose2D) -> tuple[float, float]:
    """Distance (m) and bearing (rad, left positive) of map point ``xy`` from the robot."""
    bearing = math.atan2(xy[1] - robot.y, xy[0] - robot.x) - robot.yaw
    return math.dist(xy, (robot.x, robot.y)), wrap_angle(bearing)


def polar(robot: Pose2D, bearing_rad: float, reach_m: float) -> tuple[float, float]:
    """The map point ``reach_m`` from the robot at ``bearing_rad`` from its heading."""
    angle = robot.yaw + bearing_rad
    return robot.x + reach_m * math.cos(angle), robot.y + reach_m * math.sin(angle)


@dataclass(frozen=True, slots=True)
class RobotView:
    """Where on the floor the robot sees the dot, with a margin for the hand's tremor.

    Attributes:
        min_reach_m, max_reach_m: nearest and farthest dot from the robot's centre (m).
        near_reach_m: up to this reach the camera sees wider (m) ...
        near_half_angle_rad: ... within this bearing of the heading (rad);
        far_half_angle_rad: beyond ``near_reach_m``, within this bearing (rad).
    """

    min_reach_m: float = 0.45
    near_reach_m: float = 0.65
    max_reach_m: float = 1.6
    near_half_angle_rad: float = 0.55
    far_half_angle_rad: float = 0.45

    def half_angle_rad(self, reach_m: float) -> float:
        """How far to the side (rad) a dot at ``reach_m`` may be."""
        return self.near_half_angle_rad if reach_m <= self.near_reach_m else self.far_half_angle_rad

    def contains(self, reach_m: float, bearing_rad: float) -> bool:
        """Whether a dot at ``reach_m`` and ``bearing_rad`` is in the robot's view."""
        inside = self.min_reach_m - _EPS <= reach_m <= self.max_reach_m + _EPS
        return inside and abs(bearing_rad) <= self.half_angle_rad(reach_m) + _EPS


class Floor:
    """The room as the person sees it: floor, obstacles and sunlit patches.

    Args:
        scenario: the world (its prior map and lighting).
        sun_margin_m: how far outside a sunlit patch the person keeps the dot (m).
        view: the robot's true view (None: ``beliefs``' true view, or the default one).
        tuning: how the person judges floor (margins, steps); a ``margin_m`` of None below
            is ``tuning.dot_margin_m``.
        beliefs: what the person believes of that view (None: they know it); every plan
            here (:attr:`view`, :meth:`sees`, :meth:`along_ray`) uses the believed view.
    """

    def __init__(
        self,
        scenario: Scenario,
        sun_margin_m: float = 0.08,
        view: RobotView | None = None,
        tuning: FloorTuning | None = None,
        beliefs: Beliefs | None = None,
    ) -> None:
        grid = scenario.prior
        self._grid = grid
        occupied = np.pad(grid.obstacle_mask(), 1, constant_values=True)
        dist = distance_transform_edt(~occupied) * grid.resolution
        #: metres from each cell's centre to the nearest obstacle (good to half a cell)
        self._clear: FloatArray = np.maximum(dist[1:-1, 1:-1] - 0.5 * grid.resolution, 0.0)
        o = grid.origin
        # OccupancyGrid.world_to_cell's transform, for the scalar and vectorised look-ups
        self._to_grid = (o.x, o.y, math.cos(o.yaw), math.sin(o.yaw), grid.resolution)
        self._patches = tuple(
            np.asarray(p.polygon, dtype=np.float64) for p in scenario.lighting.sun_patches
        )
        # the same patches as Python floats: (edges (x1, y1, x2, y2), bounding box) each
        self._patch_edges = tuple(
            (
                [(*a, *b) for a, b in zip(p.tolist(), np.roll(p, -1, 0).tolist(), strict=True)],
                (*p.min(axis=0).tolist(), *p.max(axis=0).tolist()),
            )
            for p in self._patches
        )
        self.sun_margin_m = sun_margin_m
        self.beliefs = beliefs
        if view is None:
            view = RobotView() if beliefs is None else beliefs.true_view
        self._view = view
        if beliefs is not None:
            beliefs.true_view = view
        self.tuning = tuning or FloorTuning()

    @property
    def view(self) -> RobotView:
        """The robot's view as the person believes it (the true view when they know it)."""
        return self._view if self.beliefs is None else self.beliefs.view

    @property
    def true_view(self) -> RobotView:
        """The robot's true view."""
        return self._view

    @true_view.setter
    def true_view(self, view: RobotView) -> None:
        """Plan around another true view (the marker person's: where the card is found)."""
        self._view = view
        if self.beliefs is not None:
            self.beliefs.true_view = view

    # -- the floor -----------------------------------------------------------------------
    def clearance(self, xy: npt.ArrayLike) -> FloatArray:
        """Metres from map points (N, 2) to the nearest obstacle (0 in one or off the map).
        The cell of each point is ``OccupancyGrid.world_to_cell``'s, by the same operations."""
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        ox, oy, c, s, res = self._to_grid
        dx = pts[:, 0] - ox
        dy = pts[:, 1] - oy
        col = np.floor((c * dx + s * dy) / res).astype(np.int64)
        row = np.floor((-s * dx + c * dy) / res).astype(np.int64)
        h, w = self._clear.shape
        inside = (col >= 0) & (row >= 0) & (col < w) & (row < h)
        out = np.zeros(len(pts))
        out[inside] = self._clear[row[inside], col[inside]]
        return out

    def clearance_at(self, x: float, y: float) -> float:
        """:meth:`clearance` of one point (m), in scalar arithmetic (the same operations)."""
        ox, oy, c, s, res = self._to_grid
        dx, dy = x - ox, y - oy
        gx = (c * dx + s * dy) / res
        gy = (-s * dx + c * dy) / res
        if not (math.isfinite(gx) and math.isfinite(gy)):
            return 0.0
        col, row = math.floor(gx), math.floor(gy)
        h, w = self._clear.shape
        if 0 <= col < w and 0 <= row < h:
            return float(self._clear[row, col])
        return 0.0

    def sunlit(self, xy: npt.ArrayLike) -> BoolArray:
        """Map points (N, 2) in a sunlit patch or within ``sun_margin_m`` of one."""
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        out = np.zeros(len(pts), dtype=np.bool_)
        for poly in self._patches:
            out |= _inside(pts, poly) | (_edge_distance(pts, poly) < self.sun_margin_m)
        return out

    def sunlit_at(self, x: float, y: float) -> bool:
        """:meth:`sunlit` of one point. Inside a patch is the even-odd test by the operations
        of ``_inside``, in scalar arithmetic; outside, a point farther than the margin (and a
        micrometre) from the patch's bounding box is farther than it from the patch's edges,
        and only one nearer is measured (by ``_edge_distance``, as :meth:`sunlit`)."""
        near = self.sun_margin_m + 1e-6
        for (edges, (x0, y0, x1, y1)), poly in zip(self._patch_edges, self._patches, strict=True):
            hits = 0
            for ax, ay, bx, by in edges:
                if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
                    hits += 1
            if hits % 2 == 1:
                return True
            if x0 - near < x < x1 + near and y0 - near < y < y1 + near:
                pts = np.array([[x, y]], dtype=np.float64)
                if _edge_distance(pts, poly)[0] < self.sun_margin_m:
                    return True
        return False

    def usable(self, xy: npt.ArrayLike, margin_m: float | None = None) -> BoolArray:
        """Map points (N, 2) on the floor, ``margin_m`` clear of obstacles, out of the sun."""
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        margin = self.tuning.dot_margin_m if margin_m is None else margin_m
        return (self.clearance(pts) >= margin) & ~self.sunlit(pts)

    def usable_at(self, xy: tuple[float, float], margin_m: float | None = None) -> bool:
        """:meth:`usable` of one point."""
        margin = self.tuning.dot_margin_m if margin_m is None else margin_m
        if not self.clearance_at(xy[0], xy[1]) >= margin:
            return False
        return not (self._patches and self.sunlit_at(float(xy[0]), float(xy[1])))

    def out_of_sun(self, xy: tuple[float, float]) -> tuple[float, float]:
        """``xy``, or the nearest point just outside the sunlit patches (the person moves the
        dot off the bright floor); unchanged where no such point is found nearby."""
        if not self._patches:
            return float(xy[0]), float(xy[1])
        p = np.asarray(xy, dtype=np.float64)
        for _ in range(self.tuning.sun_tries):
            if not self.sunlit_at(float(p[0]), float(p[1])):
                return float(p[0]), float(p[1])
            best: FloatArray | None = None
            for poly in self._patches:
                q = _nearest_on_edges(p, poly)
                away = q - p if _inside(p[None], poly)[0] else p - q
                norm = float(np.hypot(*away))
                if norm < _EPS:
                    continue
                cand = q + away / norm * (self.sun_margin_m + self.tuning.sun_step_out_m)
                if best is None or np.hypot(*(cand - p)) < np.hypot(*(best - p)):
                    best = cand
            if best is None:
                break
            p = best
        return float(p[0]), float(p[1])

    def clear_line(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """No wall between map points ``a`` and ``b`` (the camera sees over the floor): every
        one of the ``n + 1`` points ``a + f (b - a)``, f = 0, 1/n, .., 1, has clearance.

        In scalar arithmetic, stopping at the first point in a wall: f is what
        ``np.linspace(0, 1, n + 1)`` gives (``k * (1 / n)``, the last exactly 1), and each
        point's clearance is :meth:`clearance_at`'s, the operations :meth:`clearance` does
        (``tests/sim/test_sim_person_view.py`` holds it to the array version)."""
        n = max(int(math.dist(a, b) / self.tuning.line_step_m), 1)
        ax, ay = float(a[0]), float(a[1])
        dx, dy = float(b[0]) - ax, float(b[1]) - ay
        step = 1.0 / n
        clearance_at = self.clearance_at
        for k in range(n):
            f = k * step
            if not clearance_at(ax + f * dx, ay + f * dy) > 0.0:
                return False
        return clearance_at(ax + dx, ay + dy) > 0.0

    # -- the robot's view ----------------------------------------------------------------
    def sees(self, robot: Pose2D, xy: tuple[float, float], margin_m: float | None = None) -> bool:
        """Whether the robot would see a dot at ``xy``: in its view, on usable floor, with
        no wall in between."""
        reach, bearing = relative(xy, robot)
        return (
            self.view.contains(reach, bearing)
            and self.usable_at(xy, margin_m)
            and self.clear_line((robot.x, robot.y), xy)
        )

    def along_ray(
        self,
        robot: Pose2D,
        bearing_rad: float,
        reach_m: float,
        margin_m: float | None = None,
    ) -> tuple[float, float] | None:
        """The farthest dot the robot sees at ``bearing_rad``, no farther than ``reach_m``
        (shortened from there in ``ray_step_m`` steps); None if there is none."""
        view = self.view
        reach = min(max(reach_m, view.min_reach_m), view.max_reach_m)
        while reach >= view.min_reach_m - _EPS:
            xy = polar(robot, bearing_rad, reach)
            if self.sees(robot, xy, margin_m):
                return xy
            reach -= self.tuning.ray_step_m
        return None


def _inside(pts: FloatArray, poly: FloatArray) -> BoolArray:
    """Points (N, 2) inside polygon (M, 2) (even-odd rule)."""
    x, y = pts[:, 0:1], pts[:, 1:2]
    x1, y1 = poly[:, 0], poly[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        at_x = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    hits = crosses & (x < at_x)
    out: BoolArray = np.count_nonzero(hits, axis=1) % 2 == 1
    return out


def _segment_feet(pts: FloatArray, poly: FloatArray) -> FloatArray:
    """For points (N, 2), the nearest point on each edge of polygon (M, 2): (N, M, 2)."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    t = np.clip(np.einsum("nmk,mk->nm", pts[:, None, :] - a[None], ab) / denom, 0.0, 1.0)
    feet: FloatArray = a[None] + t[..., None] * ab[None]
    return feet


def _edge_distance(pts: FloatArray, poly: FloatArray) -> FloatArray:
    """Distance (m) of points (N, 2) to the boundary of polygon (M, 2)."""
    feet = _segment_feet(pts, poly)
    d: FloatArray = np.min(np.hypot(*(feet - pts[:, None, :]).transpose(2, 0, 1)), axis=1)
    return d


def _nearest_on_edges(p: FloatArray, poly: FloatArray) -> FloatArray:
    """The point of the boundary of polygon (M, 2) nearest point ``p`` (2,)."""
    feet = _segment_feet(p[None], poly)[0]
    k = int(np.argmin(np.hypot(*(feet - p).T)))
    out: FloatArray = feet[k]
    return out
