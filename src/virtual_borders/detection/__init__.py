"""Laser-spot detection in colour frames and its 3-D position.

The pipeline of Sprute et al. (IRC 2019, "Laser Point Detection & Following"): a colour mask
(HSV) AND a locally bright mask, blobs, size and circularity filters, the V threshold at the
blob centre, the brightest survivor wins; beyond the paper a metric size filter with depth, a
floor-height check with the camera mount and a search window around the last spot. Then the
pinhole back-projection into the optical, ``base_link`` and ``map`` frames. Optional: a
verification stage over the candidates (:mod:`.verify`, ``DetectorConfig.verified()``),
calibration to a camera and floor (:mod:`.calibrate`, files via :mod:`.config_io`) and the
teaching loop's rule against candidates fixed to the world (:mod:`.temporal`).
"""

from typing import TYPE_CHECKING

from virtual_borders._lazy import lazy_exports

if TYPE_CHECKING:
    from virtual_borders.detection.camera import (
        CameraInfo,
        CameraMount,
        camera_info_to_yaml,
        kinect_camera_info,
        load_camera_info,
        save_camera_info,
        undistort_points,
    )
    from virtual_borders.detection.config import COLOUR_HUES, DetectorConfig, SpotDetection
    from virtual_borders.detection.config_io import load_detector_config, save_detector_config
    from virtual_borders.detection.debug import debug_panel
    from virtual_borders.detection.depth import SpotLocation, locate_spot, spot_depth_m
    from virtual_borders.detection.detector import LaserSpotDetector
    from virtual_borders.detection.reference import ReferenceDetector
    from virtual_borders.detection.temporal import FixedPointFilter, TemporalConfig
    from virtual_borders.detection.verify import Verifier

__all__ = [
    "COLOUR_HUES",
    "CameraInfo",
    "CameraMount",
    "DetectorConfig",
    "FixedPointFilter",
    "LaserSpotDetector",
    "ReferenceDetector",
    "SpotDetection",
    "SpotLocation",
    "TemporalConfig",
    "Verifier",
    "camera_info_to_yaml",
    "debug_panel",
    "kinect_camera_info",
    "load_camera_info",
    "load_detector_config",
    "locate_spot",
    "save_camera_info",
    "save_detector_config",
    "spot_depth_m",
    "undistort_points",
]

_EXPORTS: dict[str, tuple[str, ...]] = {
    "camera": (
        "CameraInfo",
        "CameraMount",
        "camera_info_to_yaml",
        "kinect_camera_info",
        "load_camera_info",
        "save_camera_info",
        "undistort_points",
    ),
    "config": (
        "COLOUR_HUES",
        "DetectorConfig",
        "SpotDetection",
    ),
    "debug": ("debug_panel",),
    "depth": (
        "SpotLocation",
        "locate_spot",
        "spot_depth_m",
    ),
    "detector": ("LaserSpotDetector",),
    "reference": ("ReferenceDetector",),
    "config_io": ("load_detector_config", "save_detector_config"),
    "temporal": ("FixedPointFilter", "TemporalConfig"),
    "verify": ("Verifier",),
}

if not TYPE_CHECKING:
    __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
