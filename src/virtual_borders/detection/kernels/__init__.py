"""Compiled (numba) loops of the fast detector, each a single pass over its pixels.

What OpenCV would do in several whole-array calls (each a pass over memory plus Python
overhead per call) is one loop here: the V channel and the hot cells in one read of the frame;
a rectangle's contrast, colour test and AND mask in one pass, the HSV conversion only at the
locally bright pixels; the blobs labelled and filtered from the AND mask's pixels alone. The
arithmetic is OpenCV's own where the reference uses OpenCV: the 8-bit BGR -> HSV conversion is
the integer code of ``cv2.COLOR_BGR2HSV`` (``RGB2HSV_b``: 12-bit fixed-point division tables),
the blob moments are exact integer sums, and the floating-point formulas are the reference's in
the same order (numba does not reassociate or fuse them), so results are bit-identical; tests
check every byte of the HSV conversion and each kernel against the code it replaces.

Every kernel is compiled once per argument types on first use and cached on disk.
"""

from virtual_borders.detection.kernels.blobs import (
    BLOB_FIELDS,
    SPOT_FIELDS,
    blob_rows,
    cell_groups,
    components,
    region_spots,
)
from virtual_borders.detection.kernels.depth import (
    DEPTH_PARAMS,
    depth_rows,
    metric_filter,
    spot_depths,
)
from virtual_borders.detection.kernels.forest import leaf_values
from virtual_borders.detection.kernels.frame import (
    DEPTH_M,
    DEPTH_MM,
    DETECTION_FIELDS,
    FRAME_FLOATS,
    FRAME_INTS,
    NO_DEPTH,
    frame_detections,
    frame_spots,
)
from virtual_borders.detection.kernels.pixels import (
    HDIV,
    HSV_SHIFT,
    SDIV,
    bgr_to_hsv,
    rect_stages,
    rect_stages_box,
    rect_stages_red,
    red_and_grey,
    reflect_101,
    seed_cells,
    seed_limits,
    value_and_cells,
)

__all__ = [
    "BLOB_FIELDS",
    "DEPTH_M",
    "DEPTH_MM",
    "DEPTH_PARAMS",
    "DETECTION_FIELDS",
    "FRAME_FLOATS",
    "FRAME_INTS",
    "HDIV",
    "HSV_SHIFT",
    "NO_DEPTH",
    "SDIV",
    "SPOT_FIELDS",
    "bgr_to_hsv",
    "blob_rows",
    "cell_groups",
    "components",
    "depth_rows",
    "frame_detections",
    "frame_spots",
    "leaf_values",
    "metric_filter",
    "rect_stages",
    "rect_stages_box",
    "rect_stages_red",
    "red_and_grey",
    "reflect_101",
    "region_spots",
    "seed_cells",
    "seed_limits",
    "spot_depths",
    "value_and_cells",
]
