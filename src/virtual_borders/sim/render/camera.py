"""The simulated RGB-D camera shared by both renderers: its configuration, the per-pixel
constants of its rigid mount (each pixel's ray, floor point, azimuth bin), the noise banks and
the projection of map points into the image.

Both renderers (:class:`~virtual_borders.sim.render.reference.ReferenceRenderer`, the
original numpy/OpenCV one, and :class:`~virtual_borders.sim.render.fast.RgbdRenderer`, the
compiled one) derive from :class:`RendererBase`, so they see the same rays, draw the same noise
and project the same way; see the reference module for the scene model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo, CameraMount, kinect_camera_info
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.sim.scenario import Distractor, Scenario
from virtual_borders.sim.world import World

__all__ = [
    "BACKGROUND_BGR",
    "BANK_PAD",
    "HALO_SCALE",
    "WALL_BGR",
    "WHITE_RED_DN",
    "CameraConfig",
    "FloorSampling",
    "Rays",
    "RendererBase",
    "default_mount",
    "floor_homography",
    "make_rays",
]

FloatArray = npt.NDArray[np.float64]
BANK_PAD = 32  # the noise banks are this much larger than the image (random windows)
WALL_BGR = np.array([196.0, 204.0, 210.0])  # wall colour under nominal light
BACKGROUND_BGR = (60, 60, 62)  # above the walls
WHITE_RED_DN = 200.0  # red level (DN) of a white floor under nominal light
HALO_SCALE = 2.45  # the laser halo's width over the spot's


class FloorSampling(Enum):
    """How the fast renderer samples the floor texture (the reference always remaps).

    ``EXACT``: per pixel, the reference's arithmetic (its float32 floor points moved by the
    pose, ``cv2.remap``'s float bilinear), equal to the reference's frames to the last bit
    almost everywhere. ``WARP``: the floor is a plane seen through the renderer's pinhole, so
    pixel -> texture is one homography per pose; ``cv2.warpPerspective`` samples it over the
    rows that can show floor (coordinates in double precision rather than through the
    float32 floor points: a value differs from the reference's in about 1e-4 of the pixels,
    by one level)."""

    EXACT = "exact"
    WARP = "warp"


def default_mount() -> CameraMount:
    """Camera 0.5 m above the floor at the robot's centre, pitched 0.6 rad down: the floor
    is in view from about 0.3 m to 2.9 m ahead (Kinect vertical field of view 49 deg)."""
    return CameraMount(x_m=0.0, z_m=0.5, pitch_rad=0.6)


@dataclass(frozen=True, eq=False)
class CameraConfig:
    """The simulated RGB-D camera.

    Attributes:
        info: intrinsics (default Kinect-like 640 x 480, fx = fy = 525 px).
        mount: pose on the robot (see :func:`default_mount`).
        exposure: colour gain (1 = nominal); ``exposure_jitter`` its relative std per frame.
        color_noise_std: sensor noise std in 8-bit digital numbers (DN).
        psf_px: std of the optics' blur in pixels (applied to the spot and the LED).
        spot_diameter_m: full width at half maximum of the laser spot on the floor.
        spot_radiance_dn: red-channel brightness a fully resolved spot would have on a white
            floor, DN (far above 255: the sensor saturates; about 60 x a white floor's red,
            a few-mW pointer against room light). Darker floors reflect less (their red level
            over 200 DN, clipped to 0.25..1.2). With the defaults the blob the detector sees
            is 15-24 mm across at 0.5-3 m (the 5 mm spot widened by the blur).
        spot_crosstalk: fraction of the spot's red that reaches (green, blue) after the
            camera's colour correction (a few per cent).
        spot_glow: peak of the red halo (scatter in the floor and the lens, 2.45 x wider
            than the spot) as a fraction of the spot's peak.
        spot_bloom_dn: red overflow (DN above 255) at which green and blue have moved 63 %
            of the way to 255 (charge spill and highlight roll-off whiten a clipped spot).
        depth_noise_per_m: Kinect depth noise, sigma_z = this * z^2 (metres, z in metres).
        depth_disparity_step_px: disparity quantisation step in pixels (0 = none).
        depth_baseline_m: projector-camera baseline used for the disparity quantisation.
        depth_hole_fraction: fraction of pixels that drop out at random.
        depth_min_m, depth_max_m: working range; depth outside it is a hole.
        saturation_hole_dn / dark_hole_dn: pixels whose every channel is at or above / at or
            below this (before noise) have no depth (glare, glossy or black surfaces).
        noise_seed: seed of the noise banks (per-frame windows come from the render rng).
        floor_sampling: how the fast renderer samples the floor (:class:`FloorSampling`).
    """

    info: CameraInfo = field(default_factory=kinect_camera_info)
    mount: CameraMount = field(default_factory=default_mount)
    exposure: float = 1.0
    exposure_jitter: float = 0.02
    color_noise_std: float = 2.5
    psf_px: float = 1.0
    spot_diameter_m: float = 0.005
    spot_radiance_dn: float = 12000.0
    spot_crosstalk: tuple[float, float] = (0.04, 0.03)
    spot_glow: float = 0.01
    spot_bloom_dn: float = 1500.0
    depth_noise_per_m: float = 1.425e-3
    depth_disparity_step_px: float = 0.125
    depth_baseline_m: float = 0.075
    depth_hole_fraction: float = 0.003
    depth_min_m: float = 0.4
    depth_max_m: float = 5.0
    saturation_hole_dn: int = 250
    dark_hole_dn: int = 6
    noise_seed: int = 12345
    floor_sampling: FloorSampling = FloorSampling.EXACT

    def __post_init__(self) -> None:
        checks = {
            "exposure": self.exposure > 0,
            "exposure_jitter": self.exposure_jitter >= 0,
            "color_noise_std": self.color_noise_std >= 0,
            "psf_px": self.psf_px > 0,
            "spot_diameter_m": self.spot_diameter_m > 0,
            "spot_radiance_dn": self.spot_radiance_dn >= 0,
            "spot_glow": self.spot_glow >= 0,
            "spot_bloom_dn": self.spot_bloom_dn > 0,
            "spot_crosstalk": all(0 <= c <= 1 for c in self.spot_crosstalk),
            "depth_noise_per_m": self.depth_noise_per_m >= 0,
            "depth_disparity_step_px": self.depth_disparity_step_px >= 0,
            "depth_hole_fraction": 0 <= self.depth_hole_fraction < 1,
            "depth range": 0 < self.depth_min_m < self.depth_max_m,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ConfigError(f"CameraConfig: out of range: {', '.join(bad)}")

    @classmethod
    def ideal(cls, **overrides: object) -> CameraConfig:
        """No colour or depth noise, no quantisation beyond 1 mm, no random holes."""
        values: dict[str, object] = {
            "exposure_jitter": 0.0,
            "color_noise_std": 0.0,
            "depth_noise_per_m": 0.0,
            "depth_disparity_step_px": 0.0,
            "depth_hole_fraction": 0.0,
        }
        values.update(overrides)
        return cls(**values)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class Rays:
    """Per-pixel constants of the rigid camera (float32 (H, W) unless noted)."""

    floor_xy: npt.NDArray[np.float32]  # (H, W, 2) floor point in base_link, metres
    floor_depth: npt.NDArray[np.float32]  # optical z of the floor point (inf: no floor)
    floor_dist: npt.NDArray[np.float32]  # horizontal metres from the camera to it
    inv_horiz: npt.NDArray[np.float32]  # optical z per horizontal metre along the ray
    slope: npt.NDArray[np.float32]  # height gained per horizontal metre
    no_floor: npt.NDArray[np.bool_]  # the ray never meets the floor
    bin_index: npt.NDArray[np.intp]  # azimuth bin of each pixel
    bin_map: npt.NDArray[np.float32]  # the same as a cv2.remap x map
    zero_map: npt.NDArray[np.float32]  # zeros, the remap y map
    bin_azimuth: FloatArray  # (n_bins,) azimuth in base_link, radians


def make_rays(info: CameraInfo, mount: CameraMount) -> Rays:
    u, v = np.meshgrid(np.arange(info.width), np.arange(info.height))
    opt = np.stack([(u - info.cx) / info.fx, (v - info.cy) / info.fy, np.ones(u.shape)], -1)
    body = opt @ mount.rotation_optical_to_base.T
    horiz = np.maximum(np.hypot(body[..., 0], body[..., 1]), 1e-9)
    down = body[..., 2] < -1e-6
    t = np.where(down, -mount.z_m / np.where(down, body[..., 2], -1.0), np.inf)
    floor_xy = np.where(down[..., None], mount.translation[:2] + t[..., None] * body[..., :2], 0)
    az = np.arctan2(body[..., 1], body[..., 0])
    n_bins = info.width
    lo, hi = float(az.min()), float(az.max())
    bin_az = np.linspace(lo, hi, n_bins)
    index = np.clip(np.round((az - lo) / max(hi - lo, 1e-9) * (n_bins - 1)), 0, n_bins - 1)
    return Rays(
        floor_xy=floor_xy.astype(np.float32),
        floor_depth=t.astype(np.float32),
        floor_dist=(t * horiz).astype(np.float32),
        inv_horiz=(1.0 / horiz).astype(np.float32),
        slope=(body[..., 2] / horiz).astype(np.float32),
        no_floor=~down,
        bin_index=index.astype(np.intp),
        bin_map=index.astype(np.float32),
        zero_map=np.zeros(index.shape, dtype=np.float32),
        bin_azimuth=bin_az,
    )


def floor_homography(info: CameraInfo, mount: CameraMount) -> FloatArray:
    """The 3x3 map from pixel (u, v, 1) to its floor point in ``base_link`` (x, y, 1), up to
    scale: the pixel's ray ``r = R K^-1 (u, v, 1)`` meets the floor at ``t - t_z / r_z r``,
    homogeneously ``(t_x r_z - t_z r_x, t_y r_z - t_z r_y, r_z)`` (the pinhole of
    :func:`make_rays`, no distortion, so the map is exact; rows whose ray points up have
    ``r_z >= 0`` and no floor)."""
    rot, t = mount.rotation_optical_to_base, mount.translation
    k_inv = np.array(
        [
            [1.0 / info.fx, 0.0, -info.cx / info.fx],
            [0.0, 1.0 / info.fy, -info.cy / info.fy],
            [0.0, 0.0, 1.0],
        ]
    )
    base = np.stack([t[0] * rot[2] - t[2] * rot[0], t[1] * rot[2] - t[2] * rot[1], rot[2]])
    out: FloatArray = base @ k_inv
    return out


class RendererBase:
    """What both renderers share: the world, the camera, the rays, the noise banks.

    ``render(true_pose, spot_xy, rng)`` (in the subclasses) gives a BGR uint8 (H, W, 3)
    image and a uint16 (H, W) depth image in millimetres; ``spot_xy`` is the laser spot on
    the floor in map metres, or None when the pointer is off.
    """

    def __init__(self, world: World | Scenario, config: CameraConfig | None = None) -> None:
        self.world = world if isinstance(world, World) else World(world)
        self.config = config or CameraConfig()
        self.info: CameraInfo = self.config.info
        self._rays = make_rays(self.info, self.config.mount)
        bank_rng = np.random.default_rng(self.config.noise_seed)
        h, w = self.info.height + BANK_PAD, self.info.width + BANK_PAD
        self._color_bank = np.round(
            bank_rng.standard_normal((h, w, 3)) * self.config.color_noise_std
        ).astype(np.int16)
        self._depth_bank = bank_rng.standard_normal((h, w)).astype(np.float32)
        self._hole_bank = bank_rng.random((h, w)) < self.config.depth_hole_fraction
        self._tex_affine = self.world.map_to_texture()
        scene = self.world.scenario
        self._wall_height = scene.wall_height_m
        self._ambient = scene.lighting.ambient
        self._leds: list[Distractor] = [d for d in scene.distractors if d.kind == "standby_led"]

    @property
    def mount(self) -> CameraMount:
        """The camera's pose on the robot."""
        return self.config.mount

    def project_floor_point(
        self, true_pose: Pose2D, xy: tuple[float, float], z_m: float = 0.0
    ) -> tuple[float, float, float] | None:
        """Pixel (u, v) and optical depth z (m) of map point (x, y, z_m), or None behind."""
        base_xy = true_pose.inverse_transform_points([xy])[0]
        opt = self.mount.base_to_optical([[base_xy[0], base_xy[1], z_m]])
        if opt[0, 2] <= 1e-6:
            return None
        ((u, v),) = self.info.project(opt)
        return float(u), float(v), float(opt[0, 2])

    def _camera_xy(self, pose: Pose2D) -> tuple[float, float]:
        return self.world.camera_pose(pose, self.mount.x_m, self.mount.y_m)
