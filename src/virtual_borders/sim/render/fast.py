"""The fast RGB-D renderer: the reference's scene and look in compiled loops.

:class:`RgbdRenderer` draws what :class:`~virtual_borders.sim.render.reference.ReferenceRenderer`
draws (see that module for the scene model) with the same arithmetic, in numba kernels
(:mod:`virtual_borders.sim.render.kernels`) instead of a dozen whole-image numpy and OpenCV
passes:

1. the walls: one ray per azimuth bin, marched through the grid (``cast_rays``) no farther
   than the farthest floor point in view plus a cell (a wall beyond it is behind the floor
   in every pixel; when some pixel sees no floor, the world's full range), and the shade of
   the face each one hits (``wall_bins``);
2. the scene (``scene_pass``, one pass over the pixels): each pixel is floor, wall or nothing
   from its bin's wall distance; walls are shaded, the floor texture is sampled bilinearly at
   the pixel's floor point moved by the pose; out come the noise-free colours, the optical
   depth and the pixel's class. A row whose farthest floor point is nearer than every wall
   of its azimuth bins is all floor and skips the per-pixel classification; in the others
   the texture is sampled only over the span of floor pixels. With
   ``CameraConfig.floor_sampling = FloorSampling.WARP`` the floor colours come instead from
   one ``cv2.warpPerspective`` per frame (the camera's pixel -> floor homography moved by the
   pose) over the rows from the first with a floor pixel (rows with a pixel that sees no
   floor stay exact), and the scene pass
   paints only the walls and background over them. Steps 1-2 depend on the pose only: when
   the robot has not moved since the last frame they are not redone;
3. the sensor (``finish_pass``, one pass): exposure, colour noise (int8 when it fits), and
   the depth image with its noise, disparity steps and holes (the colour loop marks the
   pixels whose colour leaves no depth, so the depth loop reads no interleaved colours);
4. the laser spot and standby LEDs are added in their small windows, whose depth holes are
   then recomputed (``redepth``).

Steps 2-4 work on pixel rectangles: :meth:`RgbdRenderer.begin` starts a frame
(:class:`~virtual_borders.sim.render.region.RegionFrame`) whose rectangles are rendered as a
reader asks for them, each pixel the same to the bit as :meth:`RgbdRenderer.render`'s (which
is ``begin`` and ``complete``); the scene cache keeps which rectangles it holds.

Per-pose-independent tables (every pixel's ray, floor point in ``base_link``, azimuth bin;
the noise banks; the texture) are computed once, by :class:`RendererBase`. The frames equal
the reference's up to rounding in a few pixels (tests/sim/test_sim_render_fast.py states the
tolerances). The kernels compile on first use and are cached on disk
(:func:`warm_up_renderer` compiles them ahead of time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.frames import Pose2D
from virtual_borders.sim.render.camera import (
    BACKGROUND_BGR,
    BANK_PAD,
    WALL_BGR,
    WHITE_RED_DN,
    CameraConfig,
    FloorSampling,
    RendererBase,
    floor_homography,
)
from virtual_borders.sim.render.light_windows import Lights, light_window, spot_light
from virtual_borders.sim.render.region import Rect, RegionFrame, subtract
from virtual_borders.sim.scenario import Scenario
from virtual_borders.sim.world import World

if TYPE_CHECKING:
    from types import ModuleType

__all__ = ["RgbdRenderer", "warm_up_renderer"]

FloatArray = npt.NDArray[np.float64]
_BORDER_DN = 40  # the floor outside the texture (the reference's remap borderValue)


def _kernels() -> ModuleType:
    from virtual_borders.sim.render import kernels

    return kernels


def _texel_pairs(texture: npt.NDArray[np.uint8], border: int) -> tuple[npt.NDArray[np.uint64], int]:
    """The texture as ``scene_pass`` reads it: a 2-texel frame of ``border`` DN round it, one
    texel per uint32 (B | G << 8 | R << 16), each with its right neighbour in the upper half
    of a uint64 (one load gives both taps of a row); flattened, and its row length."""
    t = texture.astype(np.uint64)
    packed = t[..., 0] | (t[..., 1] << np.uint64(8)) | (t[..., 2] << np.uint64(16))
    fill = border | (border << 8) | (border << 16)
    framed = np.full((packed.shape[0] + 4, packed.shape[1] + 5), fill, dtype=np.uint64)
    framed[2:-2, 2:-3] = packed
    pairs = framed[:, :-1] | (framed[:, 1:] << np.uint64(32))
    return np.ascontiguousarray(pairs).ravel(), int(pairs.shape[1])


def _pose_key(pose: Pose2D) -> tuple[float, float, float]:
    """What a scene is cached by: the pose it was rendered from, exactly."""
    return (pose.x, pose.y, pose.yaw)


@dataclass(slots=True)
class _Scene:
    """The pose-dependent, noise-free part of a frame (reused while the robot stands): the
    walls of its pose and the pixels rendered so far (``done``, disjoint rectangles)."""

    key: tuple[float, float, float]
    base: npt.NDArray[np.uint8]
    z: npt.NDArray[np.float32]
    flags: npt.NDArray[np.uint8]
    wall_dist: npt.NDArray[np.float32]
    wall_shade: npt.NDArray[np.float32]
    affine: npt.NDArray[np.float32]
    done: list[Rect]


class RgbdRenderer(RendererBase):
    """Renders what the robot's RGB-D camera sees, fast (see the module docstring);
    ``render`` as :class:`RendererBase` describes."""

    def __init__(self, world: World | Scenario, config: CameraConfig | None = None) -> None:
        super().__init__(world, config)
        self._k = _kernels()
        cfg, rays, info = self.config, self._rays, self.info
        self._bins = np.ascontiguousarray(rays.bin_index, dtype=np.int32)
        self._floor_x = np.ascontiguousarray(rays.floor_xy[..., 0])
        self._floor_y = np.ascontiguousarray(rays.floor_xy[..., 1])
        self._row_reach = np.ascontiguousarray(rays.floor_dist.max(axis=1), dtype=np.float32)
        self._row_bins = np.ascontiguousarray(
            np.stack([self._bins.min(axis=1), self._bins.max(axis=1)], axis=1), dtype=np.int32
        )
        bits = self._floor_x.view(np.uint32)
        self._row_x = bool((bits == bits[:, :1]).all())  # a camera without roll: True
        self._pairs, self._pairs_width = _texel_pairs(self.world.texture, _BORDER_DN)
        # A wall farther than every pixel's floor point is behind the floor in every pixel
        # (a pixel shows the wall only where it is nearer than the pixel's floor point): the
        # walls' ray march stops there, a cell on, unless some pixel sees no floor (inf).
        reach = float(rays.floor_dist.max())
        cell = self.world.scenario.prior.resolution
        self._wall_range_m = min(self.world.config.max_range_m, reach + cell)
        self._occupied, self._safe, self._padded_width = self.world.cast_tables
        grid = self.world.scenario.prior
        o = grid.origin
        self._origin = np.array([o.x, o.y, math.cos(o.yaw), math.sin(o.yaw)])
        gains = (WALL_BGR * self._ambient).astype(np.float32)
        self._consts = np.array(
            [self.mount.z_m, self._wall_height, 0.25 / self._wall_height, 0.8, 0.07, 0.45]
            + [float(g) for g in gains]
            + [float(c) for c in BACKGROUND_BGR],
            dtype=np.float32,
        )
        k = info.fx * cfg.depth_baseline_m / max(cfg.depth_disparity_step_px, 1e-300)
        self._dconsts = np.array(
            [
                cfg.depth_noise_per_m,
                k if cfg.depth_disparity_step_px > 0 else 0.0,
                cfg.depth_min_m,
                cfg.depth_max_m,
                1e-3,
                1.0,
                1000.0,
                0.5,
            ],
            dtype=np.float32,
        )
        self._iconsts = np.array(
            [cfg.saturation_hole_dn, cfg.dark_hole_dn, int(cfg.depth_hole_fraction > 0)],
            dtype=np.int32,
        )
        self._spot_params = np.array(
            [
                cfg.spot_glow,
                cfg.spot_crosstalk[0],
                cfg.spot_crosstalk[1],
                cfg.spot_bloom_dn,
                WHITE_RED_DN,
                0.25,
                1.2,
            ]
        )
        self._rot = [[float(x) for x in row] for row in self.mount.rotation_optical_to_base]
        self._trans = (self.mount.x_m, self.mount.y_m, self.mount.z_m)
        self._warp = cfg.floor_sampling is FloorSampling.WARP
        self._floor_h = floor_homography(info, self.mount)
        self._tex3 = np.vstack([self._tex_affine, [0.0, 0.0, 1.0]])
        partial = np.flatnonzero(rays.no_floor.any(axis=1))  # rows with a pixel seeing no floor
        self._warp_rows_from = int(partial[-1]) + 1 if partial.size else 0
        self._scene: _Scene | None = None
        self.scene_reuses = 0  # frames whose scene (steps 1-2) was the last frame's
        #: what :meth:`begin`'s frames hold where nothing is rendered yet: a colour and a
        #: depth image copied into each (e.g. poison, to prove nothing reads them); None:
        #: uninitialised memory
        self.unrendered: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]] | None = None
        fits = np.abs(self._color_bank).max(initial=0) <= np.iinfo(np.int8).max
        # the colour noise as int8 when it fits: half the bytes to read per frame
        self._noise_bank: npt.NDArray[np.int8] | npt.NDArray[np.int16] = (
            self._color_bank.astype(np.int8) if fits else self._color_bank
        )

    # -- geometry ------------------------------------------------------------------------
    def _project(
        self, pose: Pose2D, x: float, y: float, z_m: float = 0.0
    ) -> tuple[float, float, float] | None:
        """:meth:`project_floor_point` in scalar arithmetic (no arrays)."""
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        dx, dy = x - pose.x, y - pose.y
        p = (c * dx + s * dy - self._trans[0], -s * dx + c * dy - self._trans[1])
        pz = z_m - self._trans[2]
        r = self._rot
        ox = p[0] * r[0][0] + p[1] * r[1][0] + pz * r[2][0]
        oy = p[0] * r[0][1] + p[1] * r[1][1] + pz * r[2][1]
        oz = p[0] * r[0][2] + p[1] * r[1][2] + pz * r[2][2]
        if oz <= 1e-6:
            return None
        return self.info.fx * ox / oz + self.info.cx, self.info.fy * oy / oz + self.info.cy, oz

    def cast(
        self,
        origin_xy: tuple[float, float],
        angles_rad: FloatArray,
        max_range_m: float | None = None,
    ) -> FloatArray:
        """:meth:`World.cast` by the compiled ray march (``max_range_m`` None: the world's
        range)."""
        ang = np.asarray(angles_rad, dtype=np.float64) - self.world.scenario.prior.origin.yaw
        return self._cast(origin_xy, np.cos(ang), np.sin(ang), max_range_m)

    def _cast(
        self,
        origin_xy: tuple[float, float],
        cos_grid: FloatArray,
        sin_grid: FloatArray,
        max_range_m: float | None,
    ) -> FloatArray:
        """:meth:`cast` of rays whose directions in the grid's frame are given (cosines and
        sines of the map angles less the grid origin's yaw). The origin goes into padded-grid
        cells as ``Pose2D.inverse_transform_points`` takes it, in scalar arithmetic (the same
        operations in the same order)."""
        grid = self.world.scenario.prior
        o = grid.origin
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        dx, dy = origin_xy[0] - o.x, origin_xy[1] - o.y
        pad = self.world.pad
        lx = (c * dx + s * dy) / grid.resolution + pad
        ly = (-s * dx + c * dy) / grid.resolution + pad
        out = np.empty(cos_grid.shape, dtype=np.float64)
        self._k.cast_rays(
            lx,
            ly,
            cos_grid,
            sin_grid,
            1.0 / grid.resolution,
            self.world.config.max_range_m if max_range_m is None else max_range_m,
            self._occupied,
            self._safe,
            self._padded_width,
            out,
        )
        return out

    def _scene_for(self, pose: Pose2D, rects: list[Rect] | None = None) -> _Scene:
        """The scene of ``pose`` with at least the pixels of ``rects`` (disjoint; None: every
        pixel) rendered (the last frame's scene when the pose is its, with what it lacks
        added)."""
        key = _pose_key(pose)
        scene = self._scene
        if scene is None or scene.key != key:
            scene = self._new_scene(pose, key, scene)
        h = self.info.height
        rects = [(0, h, 0, self.info.width)] if rects is None else rects
        missing = subtract(rects, scene.done) if scene.done else list(rects)
        if missing and self._warp and not scene.done:  # the warped floor: the whole frame
            warped_from = self._warp_floor(pose, scene.wall_dist, scene.base)
            missing = [(0, h, 0, self.info.width)]
        else:
            warped_from = h
        rays = self._rays
        for rect in missing:
            self._k.scene_pass(
                self._bins,
                self._floor_x,
                self._floor_y,
                rays.floor_dist,
                rays.floor_depth,
                rays.inv_horiz,
                rays.slope,
                scene.wall_dist,
                scene.wall_shade,
                self._pairs,
                self._pairs_width,
                scene.affine,
                self._consts,
                self._row_reach,
                self._row_bins,
                self._row_x,
                warped_from,
                np.array(rect, dtype=np.int32),
                scene.base,
                scene.z,
                scene.flags,
            )
        scene.done.extend(missing)
        return scene

    def _new_scene(
        self, pose: Pose2D, key: tuple[float, float, float], old: _Scene | None
    ) -> _Scene:
        """A scene of ``pose`` with its walls and no pixel rendered (in ``old``'s buffers)."""
        rays, k = self._rays, self._k
        cam = self._camera_xy(pose)
        angles = pose.yaw + rays.bin_azimuth
        cos_a, sin_a = np.cos(angles), np.sin(angles)
        grid_yaw = self.world.scenario.prior.origin.yaw
        if grid_yaw == 0.0 and math.copysign(1.0, grid_yaw) > 0:  # angles - 0.0 is angles
            dist = self._cast(cam, cos_a, sin_a, self._wall_range_m)
        else:
            dist = self.cast(cam, angles, self._wall_range_m)
        n = dist.shape[0]
        wall_dist = np.empty(n, dtype=np.float32)
        wall_shade = np.empty(n, dtype=np.float32)
        res = self.world.scenario.prior.resolution
        k.wall_bins(
            cam[0],
            cam[1],
            dist,
            cos_a,
            sin_a,
            self._origin,
            res,
            wall_dist,
            wall_shade,
        )
        affine = (self._tex_affine @ self._to_map(pose)).astype(np.float32).ravel()
        h, w = self.info.height, self.info.width
        if old is None:
            base = np.empty((h, w, 3), np.uint8)
            z = np.empty((h, w), np.float32)
            flags = np.empty((h, w), np.uint8)
        else:
            base, z, flags = old.base, old.z, old.flags
        self._scene = _Scene(key, base, z, flags, wall_dist, wall_shade, affine, [])
        return self._scene

    @staticmethod
    def _to_map(pose: Pose2D) -> FloatArray:
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        return np.array([[c, -s, pose.x], [s, c, pose.y], [0.0, 0.0, 1.0]])

    def _warp_floor(
        self, pose: Pose2D, wall_dist: npt.NDArray[np.float32], base: npt.NDArray[np.uint8]
    ) -> int:
        """``FloorSampling.WARP``: the floor colours of the rows that can show floor into
        ``base`` by ``cv2.warpPerspective``; the first such row (the image's height: none).

        Rows above the first with a floor pixel (``first_floor_row``) are all wall or
        background; rows above ``_warp_rows_from`` (some pixel sees no floor) are left to the
        exact path."""
        h, w = self.info.height, self.info.width
        rays = self._rays
        first = int(
            self._k.first_floor_row(self._bins, rays.floor_dist, wall_dist, self._warp_rows_from)
        )
        if first >= h:
            return h
        shift = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, float(first)], [0.0, 0.0, 1.0]])
        view = base[first:]
        out = cv2.warpPerspective(
            self.world.texture,
            self._tex3 @ self._to_map(pose) @ self._floor_h @ shift,
            (w, h - first),
            dst=view,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(_BORDER_DN, _BORDER_DN, _BORDER_DN),
        )
        if out is not view:  # OpenCV made its own array: copy it in
            view[...] = out
        return first

    # -- light sources ---------------------------------------------------------------------
    def _standby_leds(
        self, pose: Pose2D
    ) -> list[tuple[npt.NDArray[np.int32], tuple[float, float]]]:
        """The window and centre of each standby LED in view and not behind a wall."""
        cam = self._camera_xy(pose)
        out = []
        var = self.config.psf_px**2 + 0.3
        for led in self._leds:
            p = self._project(pose, led.xy[0], led.xy[1], led.height_m)
            if p is None or not (0 <= p[0] < self.info.width and 0 <= p[1] < self.info.height):
                continue
            angle = math.atan2(led.xy[1] - cam[1], led.xy[0] - cam[0])
            reach = math.hypot(led.xy[0] - cam[0], led.xy[1] - cam[1])
            if float(self.cast(cam, np.array([angle]))[0]) < reach - 0.05:
                continue
            window = light_window(self.info, p[0], p[1], math.ceil(4.0 * math.sqrt(var)) + 1)
            if window is not None:
                out.append((window, (p[0], p[1])))
        return out

    def _lights(self, frame: RegionFrame) -> Lights:
        leds = self._standby_leds(frame.pose) if self._leds else []
        pose, xy = frame.pose, frame.spot_xy
        spot = None
        if xy is not None:
            spot = spot_light(self.config, xy, lambda x, y: self._project(pose, x, y))
        return Lights(leds, spot)

    def _add_light(self, frame: RegionFrame, lights: Lights, scene: _Scene) -> None:
        """The LEDs' and the spot's light into the frame (every window rendered), then the
        depth of their windows again."""
        k, img = self._k, frame.bgr
        var = self.config.psf_px**2 + 0.3
        inv = np.array([1.0 / var, 0.0, 0.0, 1.0 / var])
        gain = np.array([0.03, 0.12, 1.0])
        windows = []
        for window, (u, v) in lights.leds:
            k.splat(img, window, u, v, inv, 900.0, gain)
            windows.append(window)
        spot = lights.spot
        if (
            spot is not None
            and scene.flags[round(spot.centre[1]), round(spot.centre[0])] == k.FLOOR
        ):
            u0, v0 = spot.centre
            k.laser_light(
                img, spot.window, u0, v0, spot.inv, spot.inv_halo, spot.peak, self._spot_params
            )
            windows.append(spot.window)  # (a spot behind a wall is not drawn)
        oy, ox, _ = frame.noise
        for window in windows:
            k.redepth(
                img,
                scene.z,
                scene.flags,
                self._depth_bank,
                self._hole_bank,
                oy,
                ox,
                self._dconsts,
                self._iconsts,
                window,
                frame.depth,
            )

    # -- the frame -----------------------------------------------------------------------
    def render(
        self,
        true_pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        rng: np.random.Generator,
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]]:
        """BGR uint8 (H, W, 3) and depth uint16 mm (H, W) seen from the robot at ``true_pose``
        (map frame) with the laser spot at ``spot_xy`` (map metres) or none."""
        frame = self.begin(true_pose, spot_xy, rng)
        frame.complete()
        return frame.bgr, frame.depth

    def begin(
        self,
        true_pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        rng: np.random.Generator,
    ) -> RegionFrame:
        """:meth:`render`'s frame with no pixel rendered yet: its random draws are made (the
        same as :meth:`render`'s, in the same order), its pixels are rendered by
        :meth:`RegionFrame.ensure` and :meth:`RegionFrame.complete`, equal to the bit to
        :meth:`render`'s. The pixels not rendered hold ``unrendered``'s (if set; else
        uninitialised memory)."""
        cfg = self.config
        oy, ox = int(rng.integers(0, BANK_PAD)), int(rng.integers(0, BANK_PAD))
        gain = cfg.exposure * (1.0 + cfg.exposure_jitter * float(rng.standard_normal()))
        h, w = self.info.height, self.info.width
        if self.unrendered is None:
            img = np.empty((h, w, 3), np.uint8)
            depth = np.empty((h, w), np.uint16)
        else:
            img, depth = self.unrendered[0].copy(), self.unrendered[1].copy()
        return RegionFrame(
            self, pose=true_pose, spot_xy=spot_xy, noise=(oy, ox, gain), bgr=img, depth=depth
        )

    def fill(self, frame: RegionFrame, rect: Rect) -> None:
        """Render the pixels of ``rect`` that ``frame`` lacks (with its first rectangle,
        the windows of its lights too, and then the light): :class:`RegionFrame` calls this."""
        first = not frame.lit
        lights = self._lights(frame) if first else None
        wanted = [rect] if lights is None else [rect, *lights.windows()]
        missing = subtract(wanted, frame.done)
        if not missing:
            return
        if first and self._scene is not None and self._scene.key == _pose_key(frame.pose):
            self.scene_reuses += 1
        scene = self._scene_for(frame.pose, missing)
        cfg = self.config
        oy, ox, gain = frame.noise
        use_gain = cfg.exposure_jitter > 0 or cfg.exposure != 1.0
        for part in missing:
            self._k.finish_pass(
                scene.base,
                scene.z,
                scene.flags,
                np.float32(gain if use_gain else 0.0),
                self._noise_bank,
                self._depth_bank,
                self._hole_bank,
                oy,
                ox,
                self._dconsts,
                self._iconsts,
                np.array(part, dtype=np.int32),
                frame.bgr,
                frame.depth,
            )
        frame.done.extend(missing)
        if lights is not None:
            self._add_light(frame, lights, scene)
            frame.lit = True


def warm_up_renderer() -> None:
    """Compile the fast renderer's kernels now rather than on the first frame (numba compiles
    them on first use, then loads them from its disk cache): one small frame of a 2 m room
    with a standby LED and the laser spot in view, once per floor sampling."""
    from virtual_borders.detection.camera import kinect_camera_info
    from virtual_borders.maps.grid import OccupancyGrid
    from virtual_borders.sim.scenario import Distractor

    cells = np.full((44, 44), 100, dtype=np.int8)
    cells[2:-2, 2:-2] = 0
    grid = OccupancyGrid(cells, 0.05, Pose2D(-0.1, -0.1, 0.0))
    scene = Scenario(
        "warm-up",
        "compiles the renderer's kernels",
        grid,
        distractors=(Distractor("standby_led", (1.2, 1.0), 0.01, 0.1),),
        start_poses=(Pose2D(0.3, 1.0, 0.0),),
    )
    for floor in FloorSampling:
        config = CameraConfig(info=kinect_camera_info(64, 48), floor_sampling=floor)
        renderer = RgbdRenderer(scene, config)
        renderer.render(Pose2D(0.3, 1.0, 0.0), (1.3, 1.0), np.random.default_rng(0))
