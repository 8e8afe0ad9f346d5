"""The pipeline figure: the frame and each stage's mask side by side (``detect --debug``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.atomic import write_bytes_atomic
from virtual_borders.detection.config import SpotDetection
from virtual_borders.errors import DetectionError

__all__ = ["debug_panel", "write_png"]

_LABELS = {
    "colour": "colour (HSV + white core)",
    "bright": "locally bright",
    "combined": "AND",
    "red": "red path (red excess)",
    "accepted": "blobs passing all filters",
}


def debug_panel(
    bgr: npt.NDArray[np.uint8],
    masks: Mapping[str, npt.NDArray[np.uint8]],
    detection: SpotDetection | None = None,
    origin: tuple[int, int] = (0, 0),
) -> npt.NDArray[np.uint8]:
    """One BGR image: the searched area of ``bgr`` (the winner circled in green) and then each
    mask of ``masks`` (same size, 0/255), left to right, each with its name on top.

    ``origin`` (x, y) is where the masks start in ``bgr`` (the search window's corner).
    """
    if not masks:
        raise DetectionError("debug_panel needs at least one mask")
    first = next(iter(masks.values()))
    h, w = first.shape
    x0, y0 = origin
    view = np.ascontiguousarray(bgr[y0 : y0 + h, x0 : x0 + w]).copy()
    if detection is not None:
        centre = (math.floor(detection.u - x0 + 0.5), math.floor(detection.v - y0 + 0.5))
        radius = max(6, math.ceil(math.sqrt(detection.area_px / math.pi)) + 4)
        cv2.circle(view, centre, radius, (0, 255, 0), 1, cv2.LINE_AA)
    tiles = [_titled(view, "frame")]
    for name, mask in masks.items():
        if mask.shape != (h, w):
            raise DetectionError(f"mask {name!r} is {mask.shape}, expected {(h, w)}")
        tile = np.repeat(mask[:, :, None], 3, axis=2)
        tiles.append(_titled(tile, _LABELS.get(name, name)))
    gap = np.full((h + 20, 4, 3), 128, dtype=np.uint8)
    parts: list[npt.NDArray[np.uint8]] = []
    for tile in tiles:
        parts.extend([tile, gap])
    panel: npt.NDArray[np.uint8] = np.hstack(parts[:-1])
    return panel


def _titled(image: npt.NDArray[np.uint8], title: str) -> npt.NDArray[np.uint8]:
    bar = np.zeros((20, image.shape[1], 3), dtype=np.uint8)
    cv2.putText(bar, title, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    out: npt.NDArray[np.uint8] = np.vstack([bar, image])
    return out


def write_png(path: Path | str, image: npt.NDArray[np.uint8]) -> None:
    """Encode ``image`` as PNG and write it atomically."""
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise DetectionError(f"{path}: cannot encode the image as PNG")
    write_bytes_atomic(path, data.tobytes())
