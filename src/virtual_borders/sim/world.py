"""The simulated world: a floor texture in the map frame and walls extruded from the grid.

The floor is one BGR image aligned with the grid (``texture_res_m`` metres per pixel, row 0 at
the grid origin, as the grid's cells), painted procedurally from the scenario's floor regions
(wood planks, tiles, carpet, a striped rug, concrete), lit by the ambient level and sunlight
patches, with red objects and glossy highlights on it. Walls are every obstacle cell (and the
outside of the map), extruded to ``scenario.wall_height_m``; :meth:`World.cast` finds them
along horizontal rays by sphere tracing on a distance transform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
import numpy.typing as npt
from scipy.ndimage import distance_transform_edt

from virtual_borders.frames import Pose2D
from virtual_borders.sim.scenario import FloorRegion, Scenario

__all__ = ["World", "WorldConfig"]

_PAD = 2  # cells of obstacle framing the grid for ray casting

FloatArray = npt.NDArray[np.float64]

_BASE_BGR: dict[str, tuple[float, float, float]] = {
    "wood": (70.0, 115.0, 160.0),
    "tiles": (185.0, 188.0, 190.0),
    "carpet": (120.0, 105.0, 95.0),
    "rug": (150.0, 170.0, 190.0),
    "concrete": (140.0, 142.0, 145.0),
}


@dataclass(frozen=True, slots=True)
class WorldConfig:
    """``texture_res_m``: floor texture metres per pixel (larger maps get coarser, so the
    texture stays <= ``max_texture_px`` pixels on a side); ``max_range_m``: ray length."""

    texture_res_m: float = 0.01
    max_texture_px: int = 1600
    max_range_m: float = 8.0


def _blur32(
    img: npt.ArrayLike, ksize: tuple[int, int], sigma: float, sigma_y: float = 0.0
) -> npt.NDArray[np.float32]:
    """cv2.GaussianBlur as float32 (``sigma_y`` 0: the same as ``sigma``), pixels."""
    src = np.asarray(img, dtype=np.float32)
    return np.asarray(cv2.GaussianBlur(src, ksize, sigma, sigmaY=sigma_y), dtype=np.float32)


def _noise(rng: np.random.Generator, shape: tuple[int, int], blur_px: float) -> FloatArray:
    out = rng.standard_normal(shape).astype(np.float32)
    if blur_px > 0:
        out = np.asarray(cv2.GaussianBlur(out, (0, 0), blur_px), dtype=np.float32)
        out /= max(float(out.std()), 1e-6)
    return out.astype(np.float64)


def _pattern(appearance: str, u: FloatArray, v: FloatArray, rng: np.random.Generator) -> FloatArray:
    """Brightness factor (around 1) of ``appearance`` at texture metres (u, v)."""
    shape = (u.shape[0], u.shape[1])
    if appearance == "wood":
        plank = np.floor(v / 0.15)
        shift = (plank * 0.37) % 1.0 * 1.2
        board = np.floor((u + shift) / 1.2)
        tone = 0.88 + 0.22 * ((plank * 7.3 + board * 3.1) % 1.0)
        streak = _blur32(rng.standard_normal(shape).astype(np.float32), (0, 0), 12.0, sigma_y=1.5)
        streak /= max(float(streak.std()), 1e-6)
        grain = 0.05 * np.sin(v * 300.0 + 3.0 * streak) + 0.04 * streak
        seam = ((v % 0.15) < 0.004) | (((u + shift) % 1.2) < 0.004)
        return np.where(seam, 0.55, tone + grain)
    if appearance == "tiles":
        grout = ((u % 0.3) < 0.006) | ((v % 0.3) < 0.006)
        return np.where(grout, 0.6, 1.0 + 0.03 * _noise(rng, shape, 2.0))
    if appearance == "carpet":
        return 1.0 + 0.12 * _noise(rng, shape, 0.7) + 0.05 * _noise(rng, shape, 8.0)
    if appearance == "rug":
        stripe = (np.floor(u / 0.1) % 2) == 0
        return np.where(stripe, 1.15, 0.55) + 0.05 * _noise(rng, shape, 1.0)
    return 1.0 + 0.08 * _noise(rng, shape, 12.0) + 0.03 * _noise(rng, shape, 1.0)


class World:
    """Floor texture and wall geometry of a :class:`Scenario` (see the module docstring)."""

    def __init__(self, scenario: Scenario, config: WorldConfig | None = None) -> None:
        self.scenario = scenario
        self.config = config or WorldConfig()
        grid = scenario.prior
        rows, cols = np.nonzero(~grid.unknown_mask())
        if rows.size == 0:
            rows, cols = np.array([0, grid.height - 1]), np.array([0, grid.width - 1])
        #: The texture covers the known cells' bounding box: (col0, row0, col1, row1) cells.
        self.texture_cells = (
            int(cols.min()),
            int(rows.min()),
            int(cols.max()) + 1,
            int(rows.max()) + 1,
        )
        c0, r0, c1, r1 = self.texture_cells
        extent_m = max(c1 - c0, r1 - r0) * grid.resolution
        self.texture_res_m = max(self.config.texture_res_m, extent_m / self.config.max_texture_px)
        # A 2-cell obstacle frame round the map: rays stop at the map's edge and never leave it.
        pad = _PAD
        occupied = np.pad(grid.obstacle_mask(), pad, constant_values=True)
        clearance = distance_transform_edt(~occupied) * grid.resolution
        #: metres from each free cell's centre to the nearest obstacle cell's edge or the map's
        #: edge (a lower bound, good to half a cell).
        self.clearance_m: FloatArray = np.asarray(
            clearance[pad:-pad, pad:-pad] - 0.5 * grid.resolution, dtype=np.float64
        )
        self._occupied_flat = occupied.ravel()
        self._safe_flat = np.maximum(
            clearance - 1.5 * grid.resolution, 0.5 * grid.resolution
        ).ravel()
        self._padded_width = occupied.shape[1]
        #: cells of obstacle framing the grid in :attr:`cast_tables`
        self.pad = pad
        o = grid.origin
        self._origin = (o.x, o.y, math.cos(o.yaw), math.sin(o.yaw), grid.resolution)

    @property
    def cast_tables(self) -> tuple[npt.NDArray[np.bool_], FloatArray, int]:
        """What :meth:`cast` marches over, for the compiled ray march: the padded grid's
        obstacle cells (flat, row-major), each cell's safe step (m, flat) and the padded
        grid's width (cells). Read-only views."""
        occupied = self._occupied_flat.view()
        safe = self._safe_flat.view()
        occupied.flags.writeable = False
        safe.flags.writeable = False
        return occupied, safe, self._padded_width

    @cached_property
    def texture(self) -> npt.NDArray[np.uint8]:
        """The floor texture, BGR uint8, built on first use (procedural, from the seed)."""
        return self._make_texture()

    # -- floor ---------------------------------------------------------------------------
    def map_to_texture(self) -> FloatArray:
        """2x3 affine taking map metres (x, y, 1) to texture pixel coordinates (col, row)."""
        o = self.scenario.prior.origin
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        k = 1.0 / self.texture_res_m
        rot = np.array([[c, s], [-s, c]]) * k
        res = self.scenario.prior.resolution
        shift = np.array(self.texture_cells[:2], dtype=np.float64) * res * k + 0.5
        return np.hstack([rot, (-rot @ np.array([o.x, o.y]) - shift)[:, None]])

    def _texture_metres(self) -> tuple[FloatArray, FloatArray]:
        c0, r0, c1, r1 = self.texture_cells
        res = self.scenario.prior.resolution
        cols = math.ceil((c1 - c0) * res / self.texture_res_m)
        rows = math.ceil((r1 - r0) * res / self.texture_res_m)
        u = (np.arange(cols) + 0.5) * self.texture_res_m + c0 * res
        v = (np.arange(rows) + 0.5) * self.texture_res_m + r0 * res
        uu, vv = np.meshgrid(u, v)
        return uu, vv

    def _region_mask(self, polygon: FloatArray, shape: tuple[int, int]) -> npt.NDArray[np.bool_]:
        m = self.map_to_texture()
        px = polygon @ m[:, :2].T + m[:, 2]
        mask = np.zeros(shape, dtype=np.uint8)
        cv2.fillPoly(mask, [np.round(px * 16).astype(np.int32)], 1, cv2.LINE_AA, shift=4)
        return mask.astype(bool)

    def _paint(self, region: FloorRegion | None, uu: FloatArray, vv: FloatArray) -> FloatArray:
        rng = np.random.default_rng([self.scenario.texture_seed, len(uu)])
        appearance = self.scenario.floor_appearance if region is None else region.appearance
        angle = 0.0 if region is None else region.angle_rad
        u = math.cos(angle) * uu + math.sin(angle) * vv
        v = -math.sin(angle) * uu + math.cos(angle) * vv
        factor = _pattern(appearance, u, v, rng)
        color = _BASE_BGR[appearance]
        if region is not None and region.color_bgr is not None:
            color = tuple(float(c) for c in region.color_bgr)  # type: ignore[assignment]
        out: FloatArray = factor[..., None] * np.array(color)[None, None, :]
        return out

    def _make_texture(self) -> npt.NDArray[np.uint8]:
        uu, vv = self._texture_metres()
        shape = (uu.shape[0], uu.shape[1])
        albedo = self._paint(None, uu, vv)
        for region in self.scenario.floor_regions:
            mask = self._region_mask(region.polygon, shape)
            rows, cols = np.nonzero(mask)
            if rows.size == 0:
                continue
            box = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
            painted = self._paint(region, uu[box], vv[box])
            albedo[box][mask[box]] = painted[mask[box]]
        c0, r0, c1, r1 = self.texture_cells
        unknown = cv2.resize(
            self.scenario.prior.unknown_mask()[r0:r1, c0:c1].astype(np.uint8),
            (shape[1], shape[0]),
            interpolation=cv2.INTER_NEAREST,
        ).astype(bool)
        albedo[unknown] *= 0.35
        light = np.full(shape, self.scenario.lighting.ambient)
        for patch in self.scenario.lighting.sun_patches:
            soft = cv2.GaussianBlur(
                self._region_mask(patch.polygon, shape).astype(np.float32), (0, 0), 3.0
            )
            light += soft * (patch.gain - 1.0) * self.scenario.lighting.ambient
        img = albedo * light[..., None]
        self._paint_distractors(img)
        return np.asarray(np.clip(img, 0, 255), dtype=np.uint8)

    def _paint_distractors(self, img: FloatArray) -> None:
        m = self.map_to_texture()
        for d in self.scenario.distractors:
            cx, cy = m[:, :2] @ np.array(d.xy) + m[:, 2]
            r_px = max(d.size_m / 2 / self.texture_res_m, 1.0)
            centre = (round(cx * 16), round(cy * 16))
            if d.kind == "red_object":
                cv2.circle(img, centre, round(r_px * 16), (25, 25, 185), -1, cv2.LINE_AA, 4)
            elif d.kind == "glossy":
                patch = np.zeros(img.shape[:2], dtype=np.float32)
                axes = (round(r_px * 16), max(round(r_px * 6), 16))
                cv2.ellipse(patch, centre, axes, 30.0, 0.0, 360.0, 1.0, -1, cv2.LINE_AA, 4)
                patch = _blur32(patch, (0, 0), r_px / 4 + 0.5)
                img += patch[..., None] * 400.0

    # -- walls ---------------------------------------------------------------------------
    def cast(
        self,
        origin_xy: tuple[float, float],
        angles_rad: FloatArray,
        max_range_m: float | None = None,
    ) -> FloatArray:
        """Horizontal distance (m) from ``origin_xy`` (map metres) along each map-frame
        heading in ``angles_rad`` to the first obstacle cell or the map's edge; ``inf`` past
        ``max_range_m`` (default the config's). Exact to about a tenth of a cell."""
        grid = self.scenario.prior
        max_r = self.config.max_range_m if max_range_m is None else max_range_m
        o = grid.origin
        # Work in padded-grid cells: rotate the rays into the grid frame.
        lx, ly = o.inverse_transform_points([origin_xy])[0] / grid.resolution + _PAD
        ang = np.asarray(angles_rad, dtype=np.float64) - o.yaw
        dx, dy = np.cos(ang), np.sin(ang)
        inv = 1.0 / grid.resolution
        t = np.zeros_like(ang)
        hit = np.zeros(ang.shape, dtype=bool)
        step = np.zeros_like(ang)
        for _ in range(64):
            blocked = self._blocked(lx + t * inv * dx, ly + t * inv * dy)
            hit |= blocked
            active = ~hit & (t < max_r)
            if not active.any():
                break
            cells = self._flat(lx + t * inv * dx, ly + t * inv * dy)
            new = np.where(active, self._safe_flat.take(cells, mode="clip"), 0.0)
            step = np.where(active, new, step)
            t = t + new
        # Bisect back into the last step for a precise hit.
        lo, hi = np.maximum(t - np.where(hit, step, 0.0), 0.0), t
        for _ in range(8):
            mid = 0.5 * (lo + hi)
            blocked = self._blocked(lx + mid * inv * dx, ly + mid * inv * dy)
            hi = np.where(blocked, mid, hi)
            lo = np.where(blocked, lo, mid)
        return np.where(hit & (hi <= max_r), hi, np.inf)

    def _flat(self, col: FloatArray, row: FloatArray) -> npt.NDArray[np.intp]:
        c = np.clip(col, 0, self._padded_width - 1).astype(np.intp)
        return np.asarray(row.astype(np.intp) * self._padded_width + c, dtype=np.intp)

    def _blocked(self, col: FloatArray, row: FloatArray) -> npt.NDArray[np.bool_]:
        out: npt.NDArray[np.bool_] = self._occupied_flat.take(self._flat(col, row), mode="clip")
        return out | (col < 0) | (row < 0)

    def clearance_at(self, x: float, y: float) -> float:
        """Metres from map point (x, y) to the nearest obstacle (0 inside one or off the map);
        accurate to about half a cell. Scalar arithmetic (the robot asks this several times
        a step): the cell is ``OccupancyGrid.cell_at``'s, by the same operations."""
        o = self._origin
        dx, dy = x - o[0], y - o[1]
        col = math.floor((o[2] * dx + o[3] * dy) / o[4])
        row = math.floor((-o[3] * dx + o[2] * dy) / o[4])
        rows, cols = self.clearance_m.shape
        if not (0 <= col < cols and 0 <= row < rows):
            return 0.0
        return max(float(self.clearance_m[row, col]), 0.0)

    def camera_pose(self, robot: Pose2D, x_m: float, y_m: float) -> tuple[float, float]:
        """Map position of a point (x_m, y_m) of the robot's ``base_link``: scalar arithmetic,
        the operations of ``Pose2D.transform_points`` in its order (so the same bits)."""
        c, s = math.cos(robot.yaw), math.sin(robot.yaw)
        return robot.x + c * x_m - s * y_m, robot.y + s * x_m + c * y_m

    def face_shade(self, points_xy: FloatArray) -> FloatArray:
        """Shading factor of the wall face hit at map points (N, 2): 1.0 on faces across the
        grid's rows, 0.78 on faces across its columns (a fixed light direction)."""
        g = self.scenario.prior.world_to_grid(points_xy)
        frac = g - np.floor(g)
        to_col_line = np.minimum(frac[:, 0], 1 - frac[:, 0])
        to_row_line = np.minimum(frac[:, 1], 1 - frac[:, 1])
        return np.where(to_col_line < to_row_line, 0.78, 1.0)
