"""The "through the robot's eyes" picture: the borders drawn into the newest camera frame.

Each border's line as drawn into the map (a separating curve with its extended ends, a polygon
closed) and its keep-off area are projected onto the floor of the camera image with
:mod:`virtual_borders.borders.perspective` (pinhole model, camera mount, robot pose) and drawn
with OpenCV: the area blended at ``area_opacity``, the line opaque, without anti-aliasing (so
a projected border point has exactly the border's colour, which the tests check). Colours
follow the page's palette by the border's position in the layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
from shapely.geometry import Polygon

from virtual_borders.borders import BorderKind, BorderLayer
from virtual_borders.borders.perspective import project_floor_line, project_floor_ring
from virtual_borders.errors import ConfigError
from virtual_borders.web.live import CameraView
from virtual_borders.web.render import keep_off_polygons

__all__ = ["PALETTE_BGR", "EyesStyle", "draw_borders", "eyes_jpeg"]

#: The page's border colours (app.js PALETTE), as OpenCV BGR.
PALETTE_BGR: tuple[tuple[int, int, int], ...] = tuple(
    (int(h[5:7], 16), int(h[3:5], 16), int(h[1:3], 16))
    for h in (
        "#d62728",
        "#1f6fd1",
        "#e67e00",
        "#8e44ad",
        "#138a36",
        "#a0522d",
        "#c2185b",
        "#00838f",
    )
)

_SUBPIXEL_BITS = 4


@dataclass(frozen=True)
class EyesStyle:
    """How borders are drawn into a frame.

    Attributes:
        line_px: thickness of a border's line, pixels.
        area_opacity: opacity (0..1) of a keep-off area's shading.
    """

    line_px: int = 3
    area_opacity: float = 0.35

    def __post_init__(self) -> None:
        if self.line_px < 1 or not 0.0 <= self.area_opacity <= 1.0:
            raise ConfigError("line_px must be >= 1 and area_opacity in 0..1")


def _fixed(pixels: npt.NDArray[np.float64]) -> npt.NDArray[np.int32]:
    """Pixel coordinates to OpenCV's fixed point (``shift`` bits), clipped to a sane range."""
    scaled = np.clip(pixels * (1 << _SUBPIXEL_BITS), -(2**28), 2**28)
    return np.rint(scaled).astype(np.int32).reshape(-1, 1, 2)


def _rings(polygons: list[Polygon]) -> list[npt.NDArray[np.float64]]:
    rings: list[npt.NDArray[np.float64]] = []
    for polygon in polygons:
        rings.append(np.asarray(polygon.exterior.coords, dtype=np.float64))
    return rings


def draw_borders(
    view: CameraView, layer: BorderLayer, style: EyesStyle = EyesStyle()
) -> npt.NDArray[np.uint8]:
    """A copy of ``view.bgr`` with every border of ``layer`` drawn in perspective."""
    image = np.ascontiguousarray(view.bgr.copy())
    shade = image.copy()
    for index, result in enumerate(layer.results):
        colour = PALETTE_BGR[index % len(PALETTE_BGR)]
        for ring in _rings(keep_off_polygons(layer.prior, result.keep_off_mask)):
            pixels = project_floor_ring(ring, view.pose, view.mount, view.info)
            if len(pixels) >= 3:
                cv2.fillPoly(shade, [_fixed(pixels)], colour, cv2.LINE_8, _SUBPIXEL_BITS)
    alpha = style.area_opacity
    image = np.asarray(cv2.addWeighted(shade, alpha, image, 1.0 - alpha, 0.0), dtype=np.uint8)
    for index, result in enumerate(layer.results):
        colour = PALETTE_BGR[index % len(PALETTE_BGR)]
        border = result.border
        closed = border.kind is BorderKind.POLYGON
        points = border.points if closed else result.extended_points
        if closed:
            points = np.vstack([points, points[:1]])
        for line in project_floor_line(points, view.pose, view.mount, view.info):
            cv2.polylines(
                image, [_fixed(line)], False, colour, style.line_px, cv2.LINE_8, _SUBPIXEL_BITS
            )
    return np.asarray(image, dtype=np.uint8)


def eyes_jpeg(
    view: CameraView, layer: BorderLayer, quality: int = 80, style: EyesStyle = EyesStyle()
) -> bytes:
    """JPEG bytes of :func:`draw_borders`."""
    ok, data = cv2.imencode(
        ".jpg", draw_borders(view, layer, style), [cv2.IMWRITE_JPEG_QUALITY, quality]
    )
    if not ok:
        raise ConfigError("the camera frame cannot be encoded as JPEG")
    return bytes(data.tobytes())
