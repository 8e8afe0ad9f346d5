"""The simulated RGB-D camera (kept for imports; see :mod:`virtual_borders.sim.render`)."""

from virtual_borders.sim.render import (
    CameraConfig,
    ReferenceRenderer,
    RendererBase,
    RgbdRenderer,
    default_mount,
    warm_up_renderer,
)

__all__ = [
    "CameraConfig",
    "ReferenceRenderer",
    "RendererBase",
    "RgbdRenderer",
    "default_mount",
    "warm_up_renderer",
]
