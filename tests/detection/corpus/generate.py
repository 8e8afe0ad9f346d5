"""Frames of a camera looking at a floor plane, rendered from physics rather than for one room.

Scene radiance is built in linear units (1.0 = the exposure's clip level) per BGR channel:
floor albedo x illumination (ambient, optional sun patch, glossy window reflections) plus
distractors and the laser spot. The spot is a 650 nm irradiance peak on the floor plane
(Gaussian core of 1.5-4 mm sigma with a faint exponential scatter halo, optionally elongated
along the beam), many times brighter than the ambient light in red; the sensor's green and
blue pixels see it only through their small spectral crosstalk, and through blooming when the
red pixels saturate. The camera: defocus / motion blur (optical, linear), vignetting, white
balance gains, auto-exposure, shot + read noise, a Bayer mosaic demosaiced by OpenCV, a
response curve (gamma or filmic), 8-bit quantisation, optional JPEG.

The class fixes what the frame is about; the floor, the camera and secondary distractors are
random. ``TUNING_SEEDS`` may be looked at while tuning; ``HELD_BACK_SEEDS`` are only for the
final report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection import CameraInfo, CameraMount, kinect_camera_info

__all__ = [
    "CAMERA",
    "CLASSES",
    "FRESH_SEEDS",
    "HELD_BACK_SEEDS",
    "NEGATIVE_CLASSES",
    "SPOT_CLASSES",
    "TUNING_SEEDS",
    "CorpusFrame",
    "make_frame",
    "make_session",
]

F32 = npt.NDArray[np.float32]
W, H = 640, 480
CAMERA = kinect_camera_info(W, H)
_UU, _VV = np.meshgrid(np.linspace(-1, 1, W), np.linspace(-0.75, 0.75, H))
_R2 = (_UU * _UU + _VV * _VV).astype(np.float32)
_U, _V = np.meshgrid(np.arange(W, dtype=np.float32), np.arange(H, dtype=np.float32))

SPOT_CLASSES = (
    "core_rim",  # white core, red rim
    "red_no_core",  # saturated red, no core
    "pale_pink",  # on a bright white / speckled floor: low saturation
    "far_small",  # 3-5 m away: 1-2 px core
    "elongated",  # grazing beam: stretched 2-4x
    "edge_half",  # straddling a floor edge (dark / light materials)
    "sunlit",  # on a sun patch
    "jpeg",  # strong JPEG compression
    "blurred",  # motion blur or defocus
    "with_clutter",  # an ordinary spot among several distractors
)
NEGATIVE_CLASSES = (
    "neg_glint",  # specular glint on a glossy red object
    "neg_led",  # red standby LEDs on furniture
    "neg_red_objects",  # red objects of every size
    "neg_red_rug",  # red-white striped / patterned rug
    "neg_sunlit",  # sun patches, glossy floor with window reflections
    "neg_robot",  # the robot's own red parts at the bottom of the view
    "neg_plain",  # nothing but the floor
)
CLASSES = SPOT_CLASSES + NEGATIVE_CLASSES
TUNING_SEEDS = range(0, 1020)
HELD_BACK_SEEDS = range(500_000, 500_680)
#: a second held-back set (session 6), evaluated once, at the end, never looked at before
FRESH_SEEDS = range(700_000, 700_680)

FLOORS = ("wood", "tiles", "terrazzo", "carpet", "rug_stripes", "rug_pattern", "white", "dark")


@dataclass(frozen=True, eq=False)
class CorpusFrame:
    """One frame: BGR uint8, depth (float32 m, 0 = none), the camera and its mount, the class,
    the floor, and the true spot pixel (None without a spot)."""

    seed: int
    kind: str
    floor: str
    bgr: npt.NDArray[np.uint8]
    depth: F32
    camera: CameraInfo
    mount: CameraMount
    spot: tuple[float, float] | None
    spot_sigma_px: float


@dataclass
class _Scene:
    rng: np.random.Generator
    mount: CameraMount
    xb: F32  # floor x (base_link, m) per pixel
    yb: F32
    depth: F32
    floor_mask: npt.NDArray[np.bool_]
    albedo: F32  # (H, W, 3) BGR
    light: F32  # (H, W) illumination factor
    extra: F32  # (H, W, 3) emitted / specular radiance (relative units)
    ray_down: F32  # (H, W) downward (base_link -z) component of each pixel's ray at optical z 1
    geo_rng: np.random.Generator  # the depth-only draws (object heights, sensor noise, holes)
    #: neg_glint frames only: the draws of their glint (dome or flat object; session 9), a
    #: stream of its own, so that no other class's frame changes
    glint_rng: np.random.Generator | None = None
    edge_point: tuple[float, float] | None = None  # floor (x, y) on a material edge
    sun_point: tuple[float, float] | None = None  # centre of the sun patch
    vignette: F32 | None = None  # the camera's vignetting, once rendered


def make_frame(seed: int) -> CorpusFrame:
    """The frame of ``seed`` (its class is ``CLASSES[seed % len(CLASSES)]``)."""
    kind = CLASSES[seed % len(CLASSES)]
    for attempt in range(20):
        frame = _attempt(seed, kind, np.random.default_rng([seed, 19, attempt]))
        if frame is not None:
            return frame
    raise RuntimeError(f"seed {seed}: no visible spot in 20 attempts")


def make_session(seed: int, n: int, kind: str) -> list[CorpusFrame]:
    """``n`` frames of one scene and camera (floor, light, distractors, exposure, white
    balance, response fixed by ``seed`` and ``kind``) with the spot elsewhere in each frame
    and fresh sensor noise: what a user records to calibrate the detector."""
    frames: list[CorpusFrame] = []
    k = 0
    while len(frames) < n:
        k += 1
        frame = _attempt(
            seed,
            kind,
            np.random.default_rng([seed, 19, 0]),
            spot_rng=np.random.default_rng([seed, 23, k]),
            noise_rng=np.random.default_rng([seed, 29, k]),
        )
        if frame is not None:
            frames.append(frame)
        if k > 20 * n:
            raise RuntimeError(f"session {seed}: too few visible spots")
    return frames


def _attempt(
    seed: int,
    kind: str,
    rng: np.random.Generator,
    spot_rng: np.random.Generator | None = None,
    noise_rng: np.random.Generator | None = None,
) -> CorpusFrame | None:
    """One draw of the frame; None when its spot would be invisible (the floor's red channel
    already clipped there and no channel rising by a tenth of its range: no red-channel
    detector, nor a person, can see it)."""
    scene = _scene(rng, rng.spawn(1)[0])
    if kind == "neg_glint":  # a second child: spawning leaves ``rng``'s own draws as they were
        scene.glint_rng = rng.spawn(1)[0]
    floor = _pick_floor(kind, rng)
    scene.albedo = _floor_albedo(floor, scene)
    if kind == "edge_half" or rng.random() < 0.1:
        _material_edge(scene)
    _lighting(kind, scene)
    _distractors(kind, scene)
    spot: tuple[float, float] | None = None
    sigma_px = 0.0
    radiance = scene.albedo * scene.light[..., None] + scene.extra
    gain = np.zeros(3, np.float32)
    if kind in SPOT_CLASSES:
        before = radiance.copy()
        scene_rng, scene.rng = scene.rng, spot_rng or scene.rng
        spot, sigma_px = _add_spot(kind, scene, radiance)
        scene.rng = scene_rng
        iu, iv = int(spot[0] + 0.5), int(spot[1] + 0.5)
        win = np.s_[max(0, iv - 1) : iv + 2, max(0, iu - 1) : iu + 2]
        gain = _visible_gain(before[win], radiance[win])
    bgr, scale = _camera(kind, scene, radiance, noise_rng or rng)
    depth = _depth_sensor(scene, noise_rng or scene.geo_rng)
    if spot is not None:
        assert scene.vignette is not None
        scale = scale * scene.vignette[int(spot[1] + 0.5), int(spot[0] + 0.5)]
        lifted = np.clip(gain[1] * scale, 0, 1) - np.clip(gain[0] * scale, 0, 1)
        if float(lifted.max()) < 0.1:
            return None
    return CorpusFrame(seed, kind, floor, bgr, depth, CAMERA, scene.mount, spot, sigma_px)


# -- geometry -------------------------------------------------------------------------------
def _scene(rng: np.random.Generator, geo_rng: np.random.Generator) -> _Scene:
    mount = CameraMount(z_m=float(rng.uniform(0.25, 0.8)), pitch_rad=float(rng.uniform(0.35, 0.9)))
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    rays = np.stack([(u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy, np.ones_like(u)], -1)
    base = rays @ mount.rotation_optical_to_base.T
    dz = base[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < -1e-6, -mount.z_m / dz, np.inf)
    floor = t < 6.0
    wall_z = float(rng.uniform(3.0, 6.0))
    depth = np.where(floor, t, wall_z).astype(np.float32)
    xb = np.where(floor, base[..., 0] * t, 0.0).astype(np.float32)
    yb = np.where(floor, base[..., 1] * t, 0.0).astype(np.float32)
    zeros = np.zeros((H, W, 3), np.float32)
    down = np.maximum(-dz, 0.0).astype(np.float32)
    ones = np.ones((H, W), np.float32)
    return _Scene(rng, mount, xb, yb, depth, floor, zeros, ones, zeros, down, geo_rng)


def _pixel_of(scene: _Scene, x: float, y: float, z: float = 0.0) -> tuple[float, float, float]:
    p = scene.mount.base_to_optical([[x, y, z]])[0]
    return (
        float(CAMERA.fx * p[0] / p[2] + CAMERA.cx),
        float(CAMERA.fy * p[1] / p[2] + CAMERA.cy),
        float(p[2]),
    )


def _random_floor_pixel(
    scene: _Scene, margin: int = 12, rng: np.random.Generator | None = None
) -> tuple[int, int]:
    rng = scene.rng if rng is None else rng
    for _ in range(200):
        u, v = int(rng.integers(margin, W - margin)), int(rng.integers(margin, H - margin))
        if scene.floor_mask[v, u] and scene.depth[v, u] < 5.0 and _bare(scene, u, v):
            return u, v
    return W // 2, H - 40


def _bare(s: _Scene, u: int, v: int) -> bool:
    """Whether pixel (u, v) sees the floor itself (no solid object or device in front)."""
    return bool(s.depth[v, u] * s.ray_down[v, u] >= 0.999 * s.mount.z_m)


# -- floors ---------------------------------------------------------------------------------
def _pick_floor(kind: str, rng: np.random.Generator) -> str:
    if kind == "pale_pink":
        return str(rng.choice(["white", "terrazzo", "tiles"]))
    if kind == "neg_red_rug":
        return str(rng.choice(["rug_stripes", "rug_pattern"]))
    return str(rng.choice(FLOORS))


def _hash_noise(x: F32, y: F32, cell_m: float, seed: int) -> F32:
    """Value noise in [0, 1) fixed to the floor: one random value per cell of ``cell_m``."""
    ix = np.floor(x / cell_m).astype(np.int64)
    iy = np.floor(y / cell_m).astype(np.int64)
    h = (ix * 73856093) ^ (iy * 19349663) ^ (seed * 83492791)
    h = (h ^ (h >> 13)) * 1274126177
    out: F32 = (h & 0xFFFF).astype(np.float32) / np.float32(65536.0)
    return out


def _colour(rng: np.random.Generator, base: tuple[float, float, float], spread: float) -> F32:
    return np.clip(np.array(base, np.float32) * rng.uniform(1 - spread, 1 + spread, 3), 0.01, 0.95)


def _floor_albedo(floor: str, s: _Scene) -> F32:
    rng, x, y = s.rng, s.xb, s.yb
    k = int(rng.integers(1 << 30))
    out = np.empty((H, W, 3), np.float32)
    if floor == "wood":
        plank = float(rng.uniform(0.08, 0.2))
        base = _colour(rng, (0.12, 0.25, 0.45), 0.35)  # BGR
        tone = 0.75 + 0.5 * _hash_noise(x, y * 0 + 1, plank, k)
        grain = 0.9 + 0.1 * np.sin(y * rng.uniform(60, 200) + 3 * _hash_noise(x, y, 0.01, k))
        out[:] = base * (tone * grain)[..., None]
    elif floor == "tiles":
        size = float(rng.uniform(0.2, 0.6))
        base = _colour(rng, (0.6, 0.62, 0.65), 0.3)
        tone = 0.9 + 0.2 * _hash_noise(x, y, size, k)
        grout = (np.mod(x, size) < 0.006) | (np.mod(y, size) < 0.006)
        out[:] = base * tone[..., None]
        out[grout] = base * 0.5
    elif floor == "terrazzo":
        base = _colour(rng, (0.7, 0.7, 0.72), 0.15)
        chips = _hash_noise(x, y, float(rng.uniform(0.003, 0.008)), k)
        out[:] = base
        palette = np.array(
            [[0.2, 0.2, 0.25], [0.1, 0.15, 0.6], [0.85, 0.85, 0.85], [0.3, 0.4, 0.5]]
        )
        for i, col in enumerate(palette):
            sel = (chips > 0.8 + 0.05 * i) & (chips <= 0.85 + 0.05 * i)
            out[sel] = col
    elif floor == "carpet":
        base = _colour(rng, tuple(rng.uniform(0.1, 0.6, 3)), 0.1)
        fibre = 0.75 + 0.5 * _hash_noise(x, y, 0.002, k)
        out[:] = base * fibre[..., None]
    elif floor in ("rug_stripes", "rug_pattern"):
        width = float(rng.uniform(0.03, 0.15))
        red = _colour(rng, (0.06, 0.06, 0.6), 0.3)
        white = _colour(rng, (0.8, 0.8, 0.82), 0.1)
        if floor == "rug_stripes":
            ang = rng.uniform(0, math.pi)
            sel = np.mod((x * math.cos(ang) + y * math.sin(ang)) / width, 2.0) < 1.0
        else:
            sel = (np.mod(x / width, 2.0) < 1.0) ^ (np.mod(y / width, 2.0) < 1.0)
            sel |= np.abs(np.mod(x + y, 3 * width) - 1.5 * width) < 0.1 * width
        out[:] = white
        out[sel] = red
        out *= (0.85 + 0.3 * _hash_noise(x, y, 0.003, k))[..., None]
    elif floor == "white":
        out[:] = _colour(rng, (0.85, 0.85, 0.85), 0.08)
        out *= (0.95 + 0.1 * _hash_noise(x, y, 0.004, k))[..., None]
    else:  # dark
        out[:] = _colour(rng, (0.05, 0.05, 0.06), 0.4)
        out *= (0.8 + 0.4 * _hash_noise(x, y, 0.003, k))[..., None]
    wall = _colour(rng, (0.7, 0.72, 0.75), 0.25)
    out[~s.floor_mask] = wall
    return out


def _material_edge(s: _Scene) -> None:
    """A straight edge on the floor (a rug's border) with another material beyond it."""
    rng = s.rng
    u, v = _random_floor_pixel(s, 60)
    x0, y0 = float(s.xb[v, u]), float(s.yb[v, u])
    ang = rng.uniform(0, math.pi)
    side = (s.xb - x0) * math.cos(ang) + (s.yb - y0) * math.sin(ang) > 0
    other = _colour(rng, tuple(rng.uniform(0.03, 0.8, 3)), 0.05)
    s.albedo[side & s.floor_mask] = other
    s.extra = s.extra.copy()
    s.edge_point = x0, y0


# -- lighting and distractors ---------------------------------------------------------------
def _lighting(kind: str, s: _Scene) -> None:
    rng = s.rng
    s.light = (1.0 + 0.3 * rng.uniform(-1, 1) * (s.xb / 5.0)).astype(np.float32)
    if kind in ("sunlit", "neg_sunlit") or rng.random() < 0.15:
        u, v = _random_floor_pixel(s, 40)
        cx, cy = float(s.xb[v, u]), float(s.yb[v, u])
        a, b = rng.uniform(0.2, 0.8, 2)
        ang = rng.uniform(0, math.pi)
        dx, dy = s.xb - cx, s.yb - cy
        p = (dx * math.cos(ang) + dy * math.sin(ang)) / a
        q = (-dx * math.sin(ang) + dy * math.cos(ang)) / b
        inside = np.clip((1.0 - np.maximum(np.abs(p), np.abs(q))) * 20.0, 0.0, 1.0)
        s.light = s.light + float(rng.uniform(2.0, 6.0)) * inside.astype(np.float32) * s.floor_mask
        s.sun_point = cx, cy
    if kind == "neg_sunlit" or rng.random() < 0.1:  # glossy floor: window reflections
        extra = s.extra.copy()
        for _ in range(int(rng.integers(1, 3))):
            u0, v0 = int(rng.integers(0, W - 80)), int(rng.integers(H // 3, H - 60))
            w, h = int(rng.integers(30, 160)), int(rng.integers(40, 200))
            patch = np.zeros((H, W), np.float32)
            patch[v0 : v0 + h, u0 : u0 + w] = 1.0
            patch = np.asarray(
                cv2.GaussianBlur(patch, (0, 0), float(rng.uniform(2, 8))), np.float32
            )
            extra += (
                patch[..., None]
                * np.float32(rng.uniform(0.3, 1.5))
                * np.array([1.0, 0.98, 0.95], np.float32)
            )
        s.extra = extra


def _distractors(kind: str, s: _Scene) -> None:
    rng = s.rng
    plan: list[str] = []
    mapping = {
        "neg_glint": ["neg_glint"],
        "neg_led": ["led", "led"],
        "neg_red_objects": ["red_object"] * int(rng.integers(2, 6)),
        "neg_robot": ["robot"],
        "with_clutter": ["red_object", "glint", "led"],
    }
    plan += mapping.get(kind, [])
    if kind not in ("neg_plain",) and rng.random() < 0.35:
        plan.append(str(rng.choice(["glint", "led", "red_object", "robot"])))
    for item in plan:
        if item == "red_object":
            _red_object(s)
        else:
            {"glint": _glint, "neg_glint": _neg_glint, "led": _led, "robot": _robot}[item](s)


def _red_albedo(rng: np.random.Generator) -> F32:
    return _colour(rng, (0.04, 0.05, float(rng.uniform(0.35, 0.8))), 0.4)


def _blob_mask(s: _Scene, u: float, v: float, ru: float, rv: float, ang: float) -> F32:  # noqa: PLR0917
    return _blob(s, u, v, ru, rv, ang)[0]


def _blob(s: _Scene, u: float, v: float, ru: float, rv: float, ang: float) -> tuple[F32, F32]:  # noqa: PLR0917
    """A soft-edged disc or rectangle (0..1 coverage per pixel), and the normalised distance
    from its centre (1 on its outline)."""
    uu, vv = np.meshgrid(np.arange(W, dtype=np.float32), np.arange(H, dtype=np.float32))
    c, si = math.cos(ang), math.sin(ang)
    p = ((uu - u) * c + (vv - v) * si) / max(ru, 0.5)
    q = (-(uu - u) * si + (vv - v) * c) / max(rv, 0.5)
    rect = s.rng.random() < 0.4
    d = np.maximum(np.abs(p), np.abs(q)) if rect else np.sqrt(p * p + q * q)
    mask = np.clip((1.0 - d) * max(ru, rv, 1.0), 0.0, 1.0).astype(np.float32)
    return mask, d.astype(np.float32)


def _depth_at_height(s: _Scene, height_m: F32 | float) -> F32:
    """Optical depth (m) at which each pixel's ray reaches ``height_m`` above the floor (the
    floor's depth at height 0; inf for a ray that never gets there)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(
            s.ray_down > 1e-6, (s.mount.z_m - height_m) / np.maximum(s.ray_down, 1e-6), np.inf
        )
    return np.asarray(z, np.float32)


def _red_object(s: _Scene, glint: bool = False) -> tuple[float, float, float]:
    rng = s.rng
    u, v = _random_floor_pixel(s, 20)
    size_m = float(np.exp(rng.uniform(math.log(0.004), math.log(0.5))))
    if glint:
        size_m = max(size_m, 0.03)
    r_px = size_m * CAMERA.fx / float(s.depth[v, u]) / 2
    mask, dist = _blob(s, u, v, r_px, r_px * rng.uniform(0.4, 1.0), rng.uniform(0, math.pi))
    s.albedo = s.albedo * (1 - mask[..., None]) + _red_albedo(rng) * mask[..., None]
    # Depth: a flat thing (a sheet, a mat) lies on the floor; a solid one (a toy, a cup, a
    # ball; always, for a glossy one with a glint) is a dome as high as 0.3-1 times its size,
    # and its surface is nearer than the floor behind it (the rays meet it at its height).
    geo = s.geo_rng
    if glint or geo.random() < 0.5:
        top_m = size_m * float(geo.uniform(0.3, 1.0))
        height = top_m * np.sqrt(np.clip(1.0 - dist * dist, 0.0, 1.0))
        solid = mask > 0.5
        s.depth = np.where(solid, np.minimum(s.depth, _depth_at_height(s, height)), s.depth)
    return float(u), float(v), r_px


def _glint(s: _Scene) -> None:
    """A specular highlight (white, small, very bright) on a glossy red object."""
    rng = s.rng
    u, v, r_px = _red_object(s, glint=True)
    gu, gv = u + rng.uniform(-0.4, 0.4) * r_px, v + rng.uniform(-0.4, 0.4) * r_px
    sigma = float(rng.uniform(0.6, 2.5))
    _add_peak(s, gu, gv, sigma, float(rng.uniform(1.5, 20.0)), np.array([1.0, 1.0, 1.0]))


def _neg_glint(s: _Scene) -> None:
    """The glint of a neg_glint frame: on a dome as before (:func:`_glint`, the same frame as
    before session 9) or on a flat glossy red thing lying on the floor, half and half; the
    choice and every draw of a flat one come from the frame's own glint stream."""
    g = s.glint_rng
    assert g is not None
    if g.random() < 0.5:
        _glint(s)
        return
    _flat_glint(s, g)
    if g.random() < 0.3:
        _flat_glint(s, g)


#: flat glossy red things: half length (m), width / length, corner radius (m; None: round)
#: and thickness above the floor (m)
FLAT_THINGS: dict[
    str, tuple[tuple[float, float], tuple[float, float], float | None, tuple[float, float]]
] = {
    "tray": ((0.15, 0.25), (0.6, 0.9), 0.02, (0.003, 0.02)),
    "book": ((0.08, 0.16), (0.65, 0.8), 0.002, (0.005, 0.03)),
    "plate": ((0.09, 0.14), (1.0, 1.0), None, (0.008, 0.02)),
    "lid": ((0.025, 0.08), (1.0, 1.0), None, (0.002, 0.012)),
    "mat": ((0.1, 0.22), (0.6, 1.0), 0.005, (0.0, 0.0)),
}
GLINT_LOOKS = ("white", "pink", "small", "elongated")


def _flat_glint(s: _Scene, g: np.random.Generator) -> None:
    """A glossy red tray, book cover, plate, lid or mat lying flat on the floor (drawn on the
    floor plane, so seen in perspective; its top 0-3 cm above the floor, a third of them at
    the floor itself), with one or two specular highlights where a light or a window would
    reflect: a white clipped core, a pinkish one, a tiny one or a streak."""
    u, v = _random_floor_pixel(s, 30, g)
    x0, y0 = float(s.xb[v, u]), float(s.yb[v, u])
    thing = str(g.choice(list(FLAT_THINGS)))
    length, aspect, corner, thick = FLAT_THINGS[thing]
    a = float(g.uniform(*length))
    b = a * float(g.uniform(*aspect))
    ang = float(g.uniform(0, math.pi))
    c, si = math.cos(ang), math.sin(ang)
    dx, dy = s.xb - x0, s.yb - y0
    p, q = dx * c + dy * si, -dx * si + dy * c
    if corner is None:
        sdf = (np.sqrt((p / a) ** 2 + (q / b) ** 2) - 1.0) * b  # metres outside the outline
    else:
        qx, qy = np.abs(p) - (a - corner), np.abs(q) - (b - corner)
        out = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0))
        sdf = out + np.minimum(np.maximum(qx, qy), 0) - corner
    px_per_m = CAMERA.fx / np.maximum(s.depth, 0.05)
    mask = (np.clip(0.5 - sdf * px_per_m, 0.0, 1.0) * s.floor_mask).astype(np.float32)
    albedo = np.broadcast_to(_red_albedo(g), (H, W, 3)).copy()
    if thing in ("tray", "plate"):  # a rim of another shade
        rim = (sdf > -float(g.uniform(0.1, 0.2)) * b)[..., None]
        albedo = np.where(rim, albedo * np.float32(g.uniform(0.6, 1.3)), albedo)
    elif thing == "book" and g.random() < 0.4:  # a pale title band across the cover
        band = (np.abs(p - float(g.uniform(-0.5, 0.5)) * a) < 0.12 * a)[..., None]
        albedo = np.where(band, _colour(g, (0.8, 0.82, 0.85), 0.1), albedo)
    albedo = np.clip(albedo, 0.01, 0.95).astype(np.float32)
    s.albedo = s.albedo * (1 - mask[..., None]) + albedo * mask[..., None]
    top_m = 0.0 if g.random() < 1 / 3 else float(g.uniform(*thick))
    if top_m > 0:
        top = np.minimum(s.depth, _depth_at_height(s, top_m))
        s.depth = np.where(mask > 0.5, top, s.depth).astype(np.float32)
    if g.random() < 0.5:  # the broad, soft sheen of a lamp or window on the glossy surface
        su, sv, _ = _pixel_of(s, x0, y0, top_m)
        sigma = float(g.uniform(5.0, 25.0))
        sheen = np.exp(-((_U - su) ** 2 + (_V - sv) ** 2) / (2 * sigma * sigma)) * mask
        s.extra = s.extra + (np.float32(g.uniform(0.05, 0.4)) * sheen)[..., None]
    for _ in range(1 + int(g.random() < 0.25)):
        if corner is None:  # anywhere within 0.7 of the radius
            r, t = 0.7 * math.sqrt(float(g.random())), float(g.uniform(0, 2 * math.pi))
            gp, gq = r * math.cos(t) * a, r * math.sin(t) * b
        else:
            gp, gq = float(g.uniform(-0.75, 0.75)) * a, float(g.uniform(-0.75, 0.75)) * b
        gu, gv, _ = _pixel_of(s, x0 + gp * c - gq * si, y0 + gp * si + gq * c, top_m)
        _flat_highlight(s, g, gu, gv)


def _flat_highlight(s: _Scene, g: np.random.Generator, u: float, v: float) -> None:
    """One specular highlight of :data:`GLINT_LOOKS`, drawn from ``g``."""
    look = str(g.choice(GLINT_LOOKS))
    white = np.ones(3)
    if look == "white":
        _add_peak(s, u, v, float(g.uniform(0.6, 2.5)), float(g.uniform(1.5, 20.0)), white)
    elif look == "pink":  # the highlight tinted by the red lacquer under it
        w = float(g.uniform(0.45, 0.85))
        colour = np.array([w, w * float(g.uniform(0.9, 1.1)), 1.0])
        _add_peak(s, u, v, float(g.uniform(0.8, 2.5)), float(g.uniform(0.8, 8.0)), colour)
    elif look == "small":
        colour = np.array([float(g.uniform(0.7, 1.0))] * 2 + [1.0])
        _add_peak(s, u, v, float(g.uniform(0.4, 0.8)), float(g.uniform(1.0, 10.0)), colour)
    else:  # a streak: a window's or a tube lamp's reflection
        major, minor = float(g.uniform(2.0, 6.0)), float(g.uniform(0.5, 1.5))
        _add_streak(
            s, u, v, (major, minor, float(g.uniform(0, math.pi))), float(g.uniform(1.5, 15.0))
        )


def _add_streak(
    s: _Scene, u: float, v: float, shape: tuple[float, float, float], peak: float
) -> None:
    """Add an elongated white Gaussian (sigma along, sigma across in px, angle) at (u, v)."""
    major, minor, ang = shape
    r = int(4 * major + 3)
    x0, x1 = max(0, int(u) - r), min(W, int(u) + r + 1)
    y0, y1 = max(0, int(v) - r), min(H, int(v) + r + 1)
    if x1 <= x0 or y1 <= y0:
        return
    uu, vv = np.meshgrid(np.arange(x0, x1) - u, np.arange(y0, y1) - v)
    c, si = math.cos(ang), math.sin(ang)
    a, b = (uu * c + vv * si) / major, (-uu * si + vv * c) / minor
    gauss = (peak * np.exp(-0.5 * (a * a + b * b))).astype(np.float32)
    extra = s.extra.copy()
    extra[y0:y1, x0:x1] += gauss[..., None]
    s.extra = extra


def _led(s: _Scene) -> None:
    """A red standby LED 0.2-0.9 m above the floor on the front of a device (a TV, a charger,
    a router: a box 5-40 cm wide in front of the floor), which the depth camera sees at the
    device's own depth. A camera pitched down sees only what is lower than itself, so the LED
    is at most 0.9 of the camera's height up."""
    rng = s.rng
    zc = s.mount.z_m
    height = float(rng.uniform(0.2, 0.9))
    if height > 0.9 * zc:
        height = zc * float(rng.uniform(0.45, 0.9))
    pu, pv, z = W / 2.0, H / 2.0, 1.0
    for _ in range(100):
        pu, pv = float(rng.uniform(8, W - 8)), float(rng.uniform(8, H - 8))
        down = float(s.ray_down[int(pv), int(pu)])
        z = (zc - height) / down if down > 1e-6 else math.inf
        if 0.3 <= z <= 5.0:
            break
    else:
        return
    half_w = float(rng.uniform(0.025, 0.2)) * CAMERA.fx / z
    half_h = float(rng.uniform(0.015, 0.1)) * CAMERA.fy / z
    cu = pu + float(rng.uniform(-0.8, 0.8)) * half_w
    cv = pv + float(rng.uniform(-0.8, 0.8)) * half_h
    uu, vv = np.meshgrid(np.arange(W, dtype=np.float32), np.arange(H, dtype=np.float32))
    box = (np.abs(uu - cu) <= half_w) & (np.abs(vv - cv) <= half_h)
    box |= (np.abs(uu - pu) <= 3) & (np.abs(vv - pv) <= 3)  # the LED is on the device
    face = np.float32(np.exp(rng.uniform(math.log(0.03), math.log(0.7))))
    s.albedo = np.where(box[..., None], face * _colour(rng, (1.0, 1.0, 1.0), 0.1), s.albedo)
    s.depth = np.where(box, np.float32(z), s.depth).astype(np.float32)
    housing = _blob_mask(s, pu, pv, 6, 4, 0.0)
    s.albedo = s.albedo * (1 - housing[..., None]) + np.float32(0.05) * housing[..., None]
    colour = np.array([0.03, 0.08, 1.0]) if rng.random() < 0.7 else np.array([0.2, 0.3, 1.0])
    _add_peak(s, pu, pv, float(rng.uniform(0.6, 2.0)), float(rng.uniform(2.0, 40.0)), colour)


def _robot(s: _Scene) -> None:
    """The robot's red bumper / body at the bottom of the view, sometimes with a glint."""
    rng = s.rng
    top = int(rng.integers(H - 120, H - 25))
    mask = np.zeros((H, W), np.float32)
    left, right = int(rng.integers(0, 200)), int(rng.integers(440, W))
    mask[top:, left:right] = 1.0
    mask = np.asarray(cv2.GaussianBlur(mask, (0, 0), 1.5), np.float32)
    s.albedo = s.albedo * (1 - mask[..., None]) + _red_albedo(rng) * mask[..., None]
    s.depth = np.where(mask > 0.5, np.float32(rng.uniform(0.15, 0.3)), s.depth).astype(np.float32)
    if rng.random() < 0.6:
        gu = float(rng.uniform(left + 10, right - 10))
        gv = float(rng.uniform(top + 5, H - 5))
        _add_peak(
            s, gu, gv, float(rng.uniform(0.7, 2.5)), float(rng.uniform(1.5, 15.0)), np.ones(3)
        )


def _add_peak(  # noqa: PLR0917
    s: _Scene, u: float, v: float, sigma_px: float, peak: float, bgr: npt.NDArray[np.float64]
) -> None:
    """Add a Gaussian radiance peak (relative to the clip level) at pixel (u, v)."""
    r = int(6 * sigma_px + 3)
    x0, x1 = max(0, int(u) - r), min(W, int(u) + r + 1)
    y0, y1 = max(0, int(v) - r), min(H, int(v) + r + 1)
    if x1 <= x0 or y1 <= y0:
        return
    uu, vv = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
    g = np.exp(-((uu - u) ** 2 + (vv - v) ** 2) / (2 * sigma_px**2)).astype(np.float32)
    extra = s.extra.copy()
    extra[y0:y1, x0:x1] += (peak * g)[..., None] * bgr.astype(np.float32)
    s.extra = extra


def _depth_sensor(s: _Scene, rng: np.random.Generator) -> F32:
    """What a structured-light RGB-D camera (Kinect-like) reports for the scene's depth:
    axial noise of 1.2 mm + 1.9 mm (z - 0.4 m)^2 (Nguyen, Izadi, Lovell 2012), millimetre
    steps, a sprinkle of missing pixels, holes where the scene is specular and very bright
    (glints, window reflections: the projected pattern is lost there) and nothing beyond 8 m."""
    z = s.depth
    sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
    noisy = z + rng.standard_normal(z.shape, dtype=np.float32) * sigma
    noisy = np.asarray(np.round(noisy * np.float32(1000.0)) / np.float32(1000.0), np.float32)
    holes = rng.random(z.shape) < float(rng.uniform(0.0, 0.03))
    shiny = s.extra.max(axis=-1) > 1.0
    if rng.random() < 0.5:
        holes |= shiny
    holes |= ~np.isfinite(z) | (z > 8.0)
    out: F32 = np.where(holes, np.float32(0.0), noisy).astype(np.float32)
    return out


# -- the spot -------------------------------------------------------------------------------
def _spot_pixel(kind: str, s: _Scene) -> tuple[int, int]:
    rng = s.rng
    if kind == "far_small":
        bare = s.depth * s.ray_down >= 0.999 * s.mount.z_m
        far = np.argwhere(s.floor_mask & bare & (s.depth > 3.0) & (s.depth < 5.5))
        far = far[(far[:, 0] > 8) & (far[:, 0] < H - 8) & (far[:, 1] > 8) & (far[:, 1] < W - 8)]
        if len(far):
            v, u = far[rng.integers(len(far))]
            return int(u), int(v)
    for name in ("edge_point", "sun_point"):
        point = getattr(s, name, None)
        if point is not None and (
            (kind, name) in (("edge_half", "edge_point"), ("sunlit", "sun_point"))
        ):
            pu, pv, _ = _pixel_of(s, *point)
            if 10 <= pu < W - 10 and 10 <= pv < H - 10:
                return int(pu), int(pv)
    return _random_floor_pixel(s)


def _add_spot(kind: str, s: _Scene, radiance: F32) -> tuple[tuple[float, float], float]:
    """Add the laser spot's radiance in place; its true pixel and its sigma in pixels."""
    rng = s.rng
    u, v = _spot_pixel(kind, s)
    u_f, v_f = u + float(rng.uniform(-0.5, 0.5)), v + float(rng.uniform(-0.5, 0.5))
    z = float(s.depth[v, u])
    p = s.mount.optical_to_base(
        [[(u_f - CAMERA.cx) / CAMERA.fx * z, (v_f - CAMERA.cy) / CAMERA.fy * z, z]]
    )[0]
    x0, y0 = float(p[0]), float(p[1])
    sigma_m = float(rng.uniform(1.2, 3.5)) * 1e-3
    stretch = float(rng.uniform(2.0, 4.0)) if kind == "elongated" else float(rng.uniform(1.0, 1.3))
    ang = rng.uniform(0, math.pi)
    dx, dy = s.xb - x0, s.yb - y0
    a = (dx * math.cos(ang) + dy * math.sin(ang)) / stretch
    b = -dx * math.sin(ang) + dy * math.cos(ang)
    r2 = (a * a + b * b) / (sigma_m * sigma_m)
    # irradiance relative to ambient: a 1 mW pointer on a 3 mm spot is ~100x room light
    ratio = {"red_no_core": (15, 60), "pale_pink": (2, 8), "far_small": (20, 200)}.get(
        kind, (8, 250)
    )
    peak = float(np.exp(rng.uniform(math.log(ratio[0]), math.log(ratio[1]))))
    profile = np.exp(-0.5 * np.minimum(r2, 80.0)) + 0.01 * np.exp(-np.sqrt(r2) / 3.0)
    near = (r2 < 900.0) & s.floor_mask
    irr = np.where(near, peak * profile, 0.0).astype(np.float32)
    # the floor reflects the red laser with its red albedo; small spectral crosstalk to G, B
    cross = np.array([rng.uniform(0.005, 0.03), rng.uniform(0.02, 0.08), 1.0], np.float32)
    if kind == "red_no_core":
        cross[:2] *= 0.3
    radiance += (irr * s.albedo[..., 2])[..., None] * cross
    sigma_px = sigma_m * CAMERA.fx / z * math.sqrt(stretch)
    return (u_f, v_f), sigma_px


# -- the camera -----------------------------------------------------------------------------
def _visible_gain(before: F32, after: F32) -> npt.NDArray[np.float32]:
    """(2, 3): the brightest radiance per channel around the spot without and with it."""
    return np.stack([before.reshape(-1, 3).max(0), after.reshape(-1, 3).max(0)])


def _camera(
    kind: str, s: _Scene, radiance: F32, noise_rng: np.random.Generator
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32]]:
    """The 8-bit frame, and the linear gain per channel (white balance x exposure) at the
    frame's worst vignetting, for the visibility check."""
    rng = s.rng
    img = radiance
    if kind == "blurred" or rng.random() < 0.15:
        if rng.random() < 0.5:
            length = int(rng.integers(3, 12))
            kernel = np.zeros((length, length), np.float32)
            kernel[length // 2, :] = 1.0 / length
            rot = cv2.getRotationMatrix2D(
                (length / 2 - 0.5, length / 2 - 0.5), rng.uniform(0, 180), 1
            )
            kernel = np.asarray(cv2.warpAffine(kernel, rot, (length, length)), np.float32)
            img = np.asarray(cv2.filter2D(img, -1, kernel / max(kernel.sum(), 1e-6)), np.float32)
        else:
            img = np.asarray(
                cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.8, 2.0))), np.float32
            )
    vignette = 1.0 - np.float32(rng.uniform(0.0, 0.45)) * _R2
    wb = rng.uniform(0.85, 1.2, 3).astype(np.float32)
    floor_level = (
        float(np.median(radiance[s.floor_mask].max(axis=-1))) if s.floor_mask.any() else 0.3
    )
    exposure = float(rng.uniform(0.25, 0.75)) / max(floor_level, 1e-3)
    if kind in ("red_no_core",):
        exposure *= 0.7
    lin = img * vignette[..., None] * wb * np.float32(exposure)
    full_well = float(rng.uniform(2000, 20000))  # electrons at clip
    read = np.float32(rng.uniform(0.002, 0.01))
    raw = _bayer(lin)
    noise = noise_rng.standard_normal(raw.shape, dtype=np.float32)
    raw = raw + noise * np.sqrt(np.maximum(raw, 0) / np.float32(full_well) + read * read)
    overflow = np.maximum(raw - 1.0, 0.0)  # blooming: charge spills into neighbours
    raw = raw + cv2.GaussianBlur(overflow, (0, 0), 1.0) * np.float32(rng.uniform(0.05, 0.3))
    raw16 = (np.clip(raw, 0.0, 1.0) * 65535.0).astype(np.uint16)
    code = [cv2.COLOR_BayerBG2BGR, cv2.COLOR_BayerBG2BGR_EA][int(rng.integers(2))]
    demosaiced = cv2.cvtColor(raw16, code).astype(np.float32) / np.float32(65535.0)
    gamma = float(rng.uniform(1.8, 2.6))
    out = cv2.pow(np.clip(demosaiced, 0, 1), 1.0 / gamma)
    if rng.random() < 0.4:  # filmic S-curve
        out = out * out * (3.0 - 2.0 * out) * 0.5 + out * 0.5
    bgr = np.clip(out * 255.0 + 0.5, 0, 255).astype(np.uint8)
    quality = (
        int(rng.integers(25, 55))
        if kind == "jpeg"
        else (int(rng.integers(60, 96)) if rng.random() < 0.5 else 0)
    )
    if quality:
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        if ok:
            bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    scale = (wb * np.float32(exposure)).astype(np.float32)
    s.vignette = vignette
    return np.ascontiguousarray(bgr), scale


def _bayer(lin: F32) -> F32:
    """The BG Bayer mosaic of a linear BGR image: one colour per pixel (R at even rows and
    even columns, B at odd ones: what cv2's ``BayerBG`` expects)."""
    raw = np.empty((H, W), np.float32)
    raw[0::2, 0::2] = lin[0::2, 0::2, 2]
    raw[0::2, 1::2] = lin[0::2, 1::2, 1]
    raw[1::2, 0::2] = lin[1::2, 0::2, 1]
    raw[1::2, 1::2] = lin[1::2, 1::2, 0]
    return raw
