"""The reference RGB-D renderer (numpy and OpenCV): floor texture, extruded walls, the laser
spot, sensor noise. The fast renderer (:mod:`virtual_borders.sim.render.fast`) computes the
same frames in compiled loops; this one stays as the definition it is tested against.

The camera is rigidly mounted, so every pixel's ray, its floor intersection in ``base_link``,
its azimuth and its depth-per-horizontal-metre are computed once. Per frame the floor points
are moved into the map frame by one 2-D rigid transform folded into the texture's affine and
the texture is sampled with ``cv2.remap``; one horizontal ray per azimuth bin (one per image
column) is cast through the grid, and a pixel shows the wall when the wall is nearer than its
floor point (below ``wall_height_m``; above it, a dim background with no depth).

The laser spot is a Gaussian on the floor (``spot_diameter_m`` full width at half maximum)
mapped into the image through the local Jacobian of the projection and blurred by the optics'
point spread (``psf_px``); its energy is conserved, so a far spot is smaller and dimmer. Only
red light is reflected, scaled by the floor's red reflectance; a few per cent leak into green
and blue (``spot_crosstalk``), and where the red channel overflows the pixel whitens
(``spot_bloom_dn``), so a bright spot has a white centre, a red rim and a faint red halo. Depth
is the optical z in millimetres (uint16, 0 = hole) with Kinect-like noise (sigma =
``depth_noise_per_m`` z^2), disparity quantisation, random holes and holes at saturated or very
dark pixels and out of range. Noise comes from banks drawn once; each frame takes a random
window of them from the ``rng`` it is given, so frames are reproducible.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.frames import Pose2D
from virtual_borders.sim.render.camera import (
    BACKGROUND_BGR,
    BANK_PAD,
    HALO_SCALE,
    WALL_BGR,
    WHITE_RED_DN,
    RendererBase,
)

__all__ = ["ReferenceRenderer"]

FloatArray = npt.NDArray[np.float64]


def _gaussian(du: FloatArray, dv: FloatArray, cov: FloatArray) -> FloatArray:
    """exp(-q / 2) of the offsets (du, dv) px for covariance ``cov`` px^2 (peak 1)."""
    inv = np.linalg.inv(cov)
    q = inv[0, 0] * du * du + 2 * inv[0, 1] * du * dv + inv[1, 1] * dv * dv
    out: FloatArray = np.exp(-0.5 * q)
    return out


class ReferenceRenderer(RendererBase):
    """Renders what the robot's RGB-D camera sees (see the module docstring), with numpy and
    OpenCV; ``render`` as :class:`RendererBase` describes."""

    # -- geometry ------------------------------------------------------------------------
    def _walls(self, pose: Pose2D) -> tuple[FloatArray, FloatArray]:
        cam = self._camera_xy(pose)
        angles = pose.yaw + self._rays.bin_azimuth
        dist = self.world.cast(cam, angles)
        finite = np.isfinite(dist)
        pts = np.column_stack(
            [
                cam[0] + np.where(finite, dist, 0) * np.cos(angles),
                cam[1] + np.where(finite, dist, 0) * np.sin(angles),
            ]
        )
        return dist, self.world.face_shade(pts)

    # -- colour --------------------------------------------------------------------------
    def _floor_image(self, pose: Pose2D) -> npt.NDArray[np.uint8]:
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        to_map = np.array([[c, -s, pose.x], [s, c, pose.y], [0.0, 0.0, 1.0]])
        m = (self._tex_affine @ to_map).astype(np.float32)
        coords = cv2.transform(self._rays.floor_xy, m)
        return np.asarray(
            cv2.remap(
                self.world.texture,
                coords,
                None,
                cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=(40, 40, 40),
            ),
            dtype=np.uint8,
        )

    def _shade_walls(
        self,
        img: npt.NDArray[np.uint8],
        wall: npt.NDArray[np.bool_],
        above: npt.NDArray[np.bool_],
        height: npt.NDArray[np.float32],
        shade: npt.NDArray[np.float32],
    ) -> None:
        rows = np.flatnonzero(wall.any(axis=1) | above.any(axis=1))
        if rows.size == 0:
            return
        band = slice(int(rows[0]), int(rows[-1]) + 1)
        w, a, h = wall[band], above[band], height[band]
        level = shade[band] * (0.8 + 0.25 / self._wall_height * h)
        level = np.where(h < 0.07, np.float32(0.45), level)
        gains = (WALL_BGR * self._ambient).astype(np.float32).reshape(3, 1)
        color = cv2.convertScaleAbs(cv2.transform(level[..., None], gains))
        color[a] = BACKGROUND_BGR
        cv2.copyTo(color, (w | a).astype(np.uint8), img[band])

    def _spot(
        self,
        img: npt.NDArray[np.uint8],
        pose: Pose2D,
        xy: tuple[float, float],
        visible_floor: npt.NDArray[np.bool_],
    ) -> None:
        centre = self.project_floor_point(pose, xy)
        if centre is None:
            return
        u0, v0, _ = centre
        if not (0 <= u0 < self.info.width - 0.5 and 0 <= v0 < self.info.height - 0.5):
            return
        if not visible_floor[round(v0), round(u0)]:
            return  # hidden behind a wall
        eps = 1e-3
        jac = np.empty((2, 2))
        for k, d in enumerate(((eps, 0.0), (0.0, eps))):
            p = self.project_floor_point(pose, (xy[0] + d[0], xy[1] + d[1]))
            if p is None:
                return
            jac[:, k] = ((p[0] - u0) / eps, (p[1] - v0) / eps)
        sigma_f = self.config.spot_diameter_m / 2.3548
        cov_spot = (sigma_f**2) * (jac @ jac.T)
        cov = cov_spot + (self.config.psf_px**2) * np.eye(2)
        peak = self.config.spot_radiance_dn * math.sqrt(
            max(np.linalg.det(cov_spot), 0.0) / np.linalg.det(cov)
        )
        self._laser_light(img, u0, v0, cov, peak)

    def _laser_light(
        self, img: npt.NDArray[np.uint8], u0: float, v0: float, cov: FloatArray, peak: float
    ) -> None:
        """Add the laser's reflected light (a Gaussian of covariance ``cov`` px^2 and red peak
        ``peak`` DN, plus its halo) to the floor pixels around (u0, v0).

        Only red light is reflected, scaled by the floor's red reflectance (its red level under
        nominal light over ``WHITE_RED_DN``); the sensor's crosstalk puts a few per cent of it
        into green and blue. Where the red channel overflows, the excess whitens the pixel
        (charge spilling from saturated photosites and the camera's highlight roll-off): green
        and blue move towards 255 by ``1 - exp(-excess / spot_bloom_dn)``, which keeps the hue
        of a clipped pixel, so the core turns white only when the spot is bright enough.
        """
        cfg = self.config
        halo_cov = cov * HALO_SCALE**2
        half = math.ceil(4.0 * math.sqrt(max(halo_cov[0, 0], halo_cov[1, 1]))) + 1
        u_lo, u_hi = max(round(u0) - half, 0), min(round(u0) + half + 1, self.info.width)
        v_lo, v_hi = max(round(v0) - half, 0), min(round(v0) + half + 1, self.info.height)
        if u_lo >= u_hi or v_lo >= v_hi:
            return
        du, dv = np.meshgrid(np.arange(u_lo, u_hi) - u0, np.arange(v_lo, v_hi) - v0)
        window = img[v_lo:v_hi, u_lo:u_hi].astype(np.float64)
        reflectance = float(np.clip(window[..., 2].mean() / WHITE_RED_DN, 0.25, 1.2))
        red = (
            peak
            * reflectance
            * (_gaussian(du, dv, cov) + cfg.spot_glow * _gaussian(du, dv, halo_cov))
        )
        green, blue = cfg.spot_crosstalk
        window += red[..., None] * np.array([blue, green, 1.0])
        excess = np.maximum(window[..., 2] - 255.0, 0.0)
        whiten = 1.0 - np.exp(-excess / cfg.spot_bloom_dn)
        window[..., :2] += (255.0 - np.minimum(window[..., :2], 255.0)) * whiten[..., None]
        img[v_lo:v_hi, u_lo:u_hi] = np.clip(window, 0, 255).astype(np.uint8)

    def _splat(
        self,
        img: npt.NDArray[np.uint8],
        u0: float,
        v0: float,
        cov: FloatArray,
        *,
        peak: float,
        bgr_gain: tuple[float, float, float],
    ) -> None:
        """Add a Gaussian of covariance ``cov`` (px^2) and red peak ``peak`` (DN) at (u0, v0)."""
        half = math.ceil(4.0 * math.sqrt(max(cov[0, 0], cov[1, 1]))) + 1
        u_lo, u_hi = max(round(u0) - half, 0), min(round(u0) + half + 1, self.info.width)
        v_lo, v_hi = max(round(v0) - half, 0), min(round(v0) + half + 1, self.info.height)
        if u_lo >= u_hi or v_lo >= v_hi:
            return
        du, dv = np.meshgrid(np.arange(u_lo, u_hi) - u0, np.arange(v_lo, v_hi) - v0)
        energy = peak * _gaussian(du, dv, cov)
        window = img[v_lo:v_hi, u_lo:u_hi].astype(np.float64)
        window += energy[..., None] * np.array(bgr_gain)
        img[v_lo:v_hi, u_lo:u_hi] = np.clip(window, 0, 255).astype(np.uint8)

    def _standby_leds(
        self, img: npt.NDArray[np.uint8], pose: Pose2D, wall_dist: FloatArray
    ) -> None:
        cam = self._camera_xy(pose)
        for led in self._leds:
            p = self.project_floor_point(pose, led.xy, led.height_m)
            if p is None or not (0 <= p[0] < self.info.width and 0 <= p[1] < self.info.height):
                continue
            angle = math.atan2(led.xy[1] - cam[1], led.xy[0] - cam[0])
            reach = math.hypot(led.xy[0] - cam[0], led.xy[1] - cam[1])
            if float(self.world.cast(cam, np.array([angle]))[0]) < reach - 0.05:
                continue
            cov = (self.config.psf_px**2 + 0.3) * np.eye(2)
            self._splat(img, p[0], p[1], cov, peak=900.0, bgr_gain=(0.03, 0.12, 1.0))

    # -- depth ---------------------------------------------------------------------------
    def _depth(
        self,
        wall: npt.NDArray[np.bool_],
        no_surface: npt.NDArray[np.bool_],
        wall_dist: npt.NDArray[np.float32],
        clean: npt.NDArray[np.uint8],
        off: tuple[int, int],
    ) -> npt.NDArray[np.uint16]:
        cfg = self.config
        z = np.where(wall, wall_dist * self._rays.inv_horiz, self._rays.floor_depth)
        h, w = z.shape
        oy, ox = off
        if cfg.depth_noise_per_m > 0:
            z += cfg.depth_noise_per_m * z * z * self._depth_bank[oy : oy + h, ox : ox + w]
        if cfg.depth_disparity_step_px > 0:
            # quantise the disparity fb / z in steps of depth_disparity_step_px
            k = np.float32(self.info.fx * cfg.depth_baseline_m / cfg.depth_disparity_step_px)
            steps = np.maximum(np.rint(k / np.maximum(z, np.float32(1e-3))), np.float32(1.0))
            z = k / steps
        hole = no_surface | (z < cfg.depth_min_m) | (z > cfg.depth_max_m)
        if cfg.depth_hole_fraction > 0:
            hole |= self._hole_bank[oy : oy + h, ox : ox + w]
        sat, dark = cfg.saturation_hole_dn, cfg.dark_hole_dn
        hole |= cv2.inRange(clean, (sat, sat, sat), (255, 255, 255)).astype(bool)
        hole |= cv2.inRange(clean, (0, 0, 0), (dark, dark, dark)).astype(bool)
        z[hole] = 0.0
        mm: npt.NDArray[np.uint16] = (z * np.float32(1000.0) + np.float32(0.5)).astype(np.uint16)
        return mm

    # -- the frame -----------------------------------------------------------------------
    def render(
        self,
        true_pose: Pose2D,
        spot_xy: tuple[float, float] | None,
        rng: np.random.Generator,
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]]:
        """BGR uint8 (H, W, 3) and depth uint16 mm (H, W) seen from the robot at ``true_pose``
        (map frame) with the laser spot at ``spot_xy`` (map metres) or none."""
        cfg = self.config
        rays = self._rays
        dist, shade = self._walls(true_pose)
        bins = np.stack([np.minimum(dist, 1e6), shade], axis=-1).astype(np.float32)[None]
        fetched = cv2.remap(bins, rays.bin_map, rays.zero_map, cv2.INTER_NEAREST)
        wall_dist = np.asarray(fetched[..., 0], dtype=np.float32)
        shade_px = np.asarray(fetched[..., 1], dtype=np.float32)
        in_front = wall_dist < rays.floor_dist
        height = (self.mount.z_m + wall_dist * rays.slope).astype(np.float32)
        wall = in_front & (height <= self._wall_height)
        above = in_front & ~wall
        img = self._floor_image(true_pose)
        self._shade_walls(img, wall, above, height, shade_px)
        off = (int(rng.integers(0, BANK_PAD)), int(rng.integers(0, BANK_PAD)))
        gain = cfg.exposure * (1.0 + cfg.exposure_jitter * float(rng.standard_normal()))
        if cfg.exposure_jitter > 0 or cfg.exposure != 1.0:
            img = np.asarray(cv2.convertScaleAbs(img, alpha=gain), dtype=np.uint8)
        if cfg.color_noise_std > 0:
            h, w = img.shape[:2]
            noise = self._color_bank[off[0] : off[0] + h, off[1] : off[1] + w]
            img = np.asarray(cv2.add(img, noise, dtype=cv2.CV_8U), dtype=np.uint8)
        if spot_xy is not None or self._leds:
            img = img.copy()
            if self._leds:
                self._standby_leds(img, true_pose, dist)
            if spot_xy is not None:
                self._spot(img, true_pose, spot_xy, ~in_front)
        no_surface = above | (~wall & rays.no_floor)
        depth = self._depth(wall, no_surface, wall_dist, img, off)
        return img, depth
