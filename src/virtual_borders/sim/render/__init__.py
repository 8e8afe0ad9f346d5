"""The simulated RGB-D camera: its configuration, the fast renderer the simulator uses
(:class:`RgbdRenderer`, compiled loops) and the reference it is tested against
(:class:`ReferenceRenderer`, numpy and OpenCV). The compiled kernels are imported when the
first fast renderer is made; :func:`warm_up_renderer` compiles them ahead of time."""

from virtual_borders.sim.render.camera import (
    CameraConfig,
    FloorSampling,
    RendererBase,
    default_mount,
)
from virtual_borders.sim.render.fast import RgbdRenderer, warm_up_renderer
from virtual_borders.sim.render.reference import ReferenceRenderer

__all__ = [
    "CameraConfig",
    "FloorSampling",
    "ReferenceRenderer",
    "RendererBase",
    "RgbdRenderer",
    "default_mount",
    "warm_up_renderer",
]
