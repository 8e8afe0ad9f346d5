"""Where the fast renderer adds light: the laser spot's and the standby LEDs' windows.

The geometry only (no pixel is read): :func:`spot_light` gives the spot's window, centre,
inverse covariances and peak as the reference's ``_spot`` computes them, so that a frame
rendered by region (:mod:`.region`) can render these windows with its first rectangle
before the light is added (the spot's red reflectance is its window's mean)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.camera import CameraInfo
from virtual_borders.sim.render.camera import HALO_SCALE, CameraConfig

__all__ = ["Lights", "SpotLight", "light_window", "spot_light"]

EPS_M = 1e-3  # finite-difference step of the spot's Jacobian (as the reference)
Window = npt.NDArray[np.int32]  # (v_lo, v_hi, u_lo, u_hi)


@dataclass(frozen=True, slots=True)
class SpotLight:
    """The laser spot's light as ``laser_light`` adds it."""

    window: Window
    centre: tuple[float, float]
    inv: npt.NDArray[np.float64]
    inv_halo: npt.NDArray[np.float64]
    peak: float


@dataclass(frozen=True, slots=True)
class Lights:
    """What light a frame adds: each visible standby LED's window and centre, the spot."""

    leds: list[tuple[Window, tuple[float, float]]]
    spot: SpotLight | None

    def windows(self) -> list[tuple[int, int, int, int]]:
        windows = [w for w, _ in self.leds] + ([] if self.spot is None else [self.spot.window])
        return [(int(w[0]), int(w[1]), int(w[2]), int(w[3])) for w in windows]


def light_window(info: CameraInfo, u0: float, v0: float, half: int) -> Window | None:
    """The window of half-size ``half`` round pixel (u0, v0), clipped (None: outside)."""
    u_lo, u_hi = max(round(u0) - half, 0), min(round(u0) + half + 1, info.width)
    v_lo, v_hi = max(round(v0) - half, 0), min(round(v0) + half + 1, info.height)
    if u_lo >= u_hi or v_lo >= v_hi:
        return None
    return np.array([v_lo, v_hi, u_lo, u_hi], dtype=np.int32)


Projection = Callable[[float, float], "tuple[float, float, float] | None"]


def spot_light(
    config: CameraConfig, xy: tuple[float, float], project: Projection
) -> SpotLight | None:
    """The light of the laser spot at ``xy`` (map metres; as the reference's ``_spot``), or
    None when it is out of view; ``project(x, y)`` gives a floor point's pixel and depth
    (None: behind the camera). Whether a wall hides it is the scene's to say."""
    info = config.info
    centre = project(xy[0], xy[1])
    if centre is None:
        return None
    u0, v0, _ = centre
    if not (0 <= u0 < info.width - 0.5 and 0 <= v0 < info.height - 0.5):
        return None
    pu, pv = project(xy[0] + EPS_M, xy[1]), project(xy[0], xy[1] + EPS_M)
    if pu is None or pv is None:
        return None
    j00, j10 = (pu[0] - u0) / EPS_M, (pu[1] - v0) / EPS_M
    j01, j11 = (pv[0] - u0) / EPS_M, (pv[1] - v0) / EPS_M
    var_f = (config.spot_diameter_m / 2.3548) ** 2
    s00 = var_f * (j00 * j00 + j01 * j01)
    s01 = var_f * (j00 * j10 + j01 * j11)
    s11 = var_f * (j10 * j10 + j11 * j11)
    psf2 = config.psf_px**2
    c00, c11 = s00 + psf2, s11 + psf2
    det_spot, det = s00 * s11 - s01 * s01, c00 * c11 - s01 * s01
    peak = config.spot_radiance_dn * math.sqrt(max(det_spot, 0.0) / det)
    h2 = HALO_SCALE**2
    half = math.ceil(4.0 * math.sqrt(max(c00 * h2, c11 * h2))) + 1
    window = light_window(info, u0, v0, half)
    if window is None:
        return None
    inv = np.array([c11, -s01, -s01, c00]) / det
    return SpotLight(window, (u0, v0), inv, inv / h2, peak)
