"""Light added in small windows: the laser spot and an LED."""

from __future__ import annotations

import numpy as np

from virtual_borders.sim.render.kernels.common import F64, I32, U8, compiled

__all__ = ["laser_light", "splat"]


@compiled
def laser_light(
    img: U8,
    window: I32,
    u0: float,
    v0: float,
    inv_cov: F64,
    inv_halo: F64,
    peak: float,
    params: F64,
) -> None:  # pragma: no cover - compiled
    """The reference's ``_laser_light`` in ``window`` = (v_lo, v_hi, u_lo, u_hi): red light of
    two Gaussians (inverse covariances ``inv_cov``, ``inv_halo``, row-major 2x2) scaled by the
    window's red reflectance, crosstalk into green and blue, whitening of the overflow.
    ``params`` = (glow, crosstalk green, crosstalk blue, bloom DN, white red DN, 0.25, 1.2)."""
    v_lo, v_hi, u_lo, u_hi = window[0], window[1], window[2], window[3]
    total = 0.0
    for v in range(v_lo, v_hi):
        for u in range(u_lo, u_hi):
            total += float(img[v, u, 2])
    mean = total / ((v_hi - v_lo) * (u_hi - u_lo))
    reflectance = min(max(mean / params[4], params[5]), params[6])
    glow, green, blue, bloom = params[0], params[1], params[2], params[3]
    a0, a1, a3 = inv_cov[0], inv_cov[1], inv_cov[3]
    h0, h1, h3 = inv_halo[0], inv_halo[1], inv_halo[3]
    for v in range(v_lo, v_hi):
        dv = v - v0
        for u in range(u_lo, u_hi):
            du = u - u0
            q = a0 * du * du + 2 * a1 * du * dv + a3 * dv * dv
            qh = h0 * du * du + 2 * h1 * du * dv + h3 * dv * dv
            red = peak * reflectance * (np.exp(-0.5 * q) + glow * np.exp(-0.5 * qh))
            wb = float(img[v, u, 0]) + red * blue
            wg = float(img[v, u, 1]) + red * green
            wr = float(img[v, u, 2]) + red * 1.0
            excess = max(wr - 255.0, 0.0)
            # 1 - exp(-0 / bloom) is 0 exactly: no exp where the red does not overflow
            whiten = 1.0 - np.exp(-excess / bloom) if excess > 0.0 else 0.0
            wb += (255.0 - min(wb, 255.0)) * whiten
            wg += (255.0 - min(wg, 255.0)) * whiten
            img[v, u, 0] = np.uint8(min(max(wb, 0.0), 255.0))
            img[v, u, 1] = np.uint8(min(max(wg, 0.0), 255.0))
            img[v, u, 2] = np.uint8(min(max(wr, 0.0), 255.0))


@compiled
def splat(
    img: U8,
    window: I32,
    u0: float,
    v0: float,
    inv_cov: F64,
    peak: float,
    bgr_gain: F64,
) -> None:  # pragma: no cover - compiled
    """The reference's ``_splat``: add a Gaussian (inverse covariance ``inv_cov``, row-major
    2x2) of peak ``peak`` DN times ``bgr_gain`` to ``window`` = (v_lo, v_hi, u_lo, u_hi)."""
    a0, a1, a3 = inv_cov[0], inv_cov[1], inv_cov[3]
    for v in range(window[0], window[1]):
        dv = v - v0
        for u in range(window[2], window[3]):
            du = u - u0
            q = a0 * du * du + 2 * a1 * du * dv + a3 * dv * dv
            energy = peak * np.exp(-0.5 * q)
            for c in range(3):
                x = float(img[v, u, c]) + energy * bgr_gain[c]
                img[v, u, c] = np.uint8(min(max(x, 0.0), 255.0))
