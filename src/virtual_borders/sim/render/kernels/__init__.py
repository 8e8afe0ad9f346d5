"""Compiled (numba) loops of the fast renderer, each one pass over its rays or pixels, in
modules by concern: ``walls`` (the ray march), ``floor`` (the scene pass), ``depth`` (the
sensor pass), ``lights`` (spot and LED windows), ``common`` (what they share).

The arithmetic is the reference renderer's (:mod:`virtual_borders.sim.render.reference`) in
the same order and precision, so that frames agree to the last digit almost everywhere:

- ``cast_rays`` is :meth:`World.cast` per ray (sphere tracing on the clearance map, then 8
  bisections), float64, and :meth:`World.face_shade` of the hit point;
- ``scene_pass`` classifies each pixel (floor, wall face, nothing) from the ray of its
  azimuth bin, shades the wall as ``_shade_walls`` (float32, rounded half to even as
  ``cv2.convertScaleAbs``) and samples the floor texture as ``cv2.remap`` with
  ``INTER_LINEAR`` and a constant border does in OpenCV 5 (float32 weights, ``p00 + a (p01 -
  p00)`` along x, then along y, rounded half to even); the texture coordinates are
  ``cv2.transform``'s, ``fma(m0, x, m1 y) + m2`` in float32;
- ``finish_pass`` applies the exposure gain, the colour noise (saturating add) and turns the
  geometric depth into the sensor's (noise, disparity steps, range, random holes, holes at
  saturated or dark pixels, millimetres), float32 as the reference;
- ``first_floor_row`` finds the first row with a floor pixel (``FloorSampling.WARP`` warps
  the floor from there on; ``scene_pass`` then only paints walls and background there);
- ``laser_light`` and ``splat`` add the spot's and an LED's light to a window (float64, as the
  reference), and ``redepth`` recomputes the depth holes of a window after that.

``scene_pass`` and ``finish_pass`` take a pixel rectangle (the whole frame, or a part of it
for region rendering, :mod:`virtual_borders.sim.render.region`); a pixel's values do not
depend on the rectangle.

Flags per pixel: ``FLOOR`` (0), ``WALL`` (1), ``NOTHING`` (2: above the walls or no surface).
"""

from virtual_borders.sim.render.kernels.common import FLOOR, NOTHING, WALL, compiled
from virtual_borders.sim.render.kernels.depth import finish_pass, redepth
from virtual_borders.sim.render.kernels.floor import first_floor_row, scene_pass
from virtual_borders.sim.render.kernels.lights import laser_light, splat
from virtual_borders.sim.render.kernels.walls import cast_rays, wall_bins

__all__ = [
    "FLOOR",
    "NOTHING",
    "WALL",
    "cast_rays",
    "compiled",
    "finish_pass",
    "first_floor_row",
    "laser_light",
    "redepth",
    "scene_pass",
    "splat",
    "wall_bins",
]
