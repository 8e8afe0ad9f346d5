"""Speed of the ROS message conversions at a camera's and a map's real sizes.

Prints one line per conversion (milliseconds per call) and, last, one JSON object.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image

from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.ros import conversions as conv


def _ms_per_call(fn: Callable[[], object], repeat: int = 30) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat * 1e3


def main() -> None:
    rng = np.random.default_rng(0)
    bgr = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    depth = rng.integers(0, 5000, (480, 640), dtype=np.uint16)
    grid = OccupancyGrid(rng.choice([-1, 0, 100], (600, 600)).astype(np.int8), 0.05, Pose2D())
    color_msg = conv.color_to_image(bgr)
    depth_msg = conv.depth_to_image(depth)
    wire = serialize_message(color_msg)
    rgb_msg = conv.color_to_image(bgr)
    rgb_msg.encoding = "rgb8"
    grid_msg = conv.grid_to_msg(grid)
    figures = {
        "bgr8_640x480_to_msg_ms": _ms_per_call(lambda: conv.color_to_image(bgr)),
        "bgr8_640x480_from_msg_ms": _ms_per_call(lambda: conv.image_to_bgr(color_msg)),
        "rgb8_640x480_from_msg_ms": _ms_per_call(lambda: conv.image_to_bgr(rgb_msg)),
        "16uc1_640x480_from_msg_ms": _ms_per_call(lambda: conv.image_to_depth(depth_msg)),
        "image_640x480_deserialize_ms": _ms_per_call(lambda: deserialize_message(wire, Image)),
        "grid_600x600_to_msg_ms": _ms_per_call(lambda: conv.grid_to_msg(grid)),
        "grid_600x600_from_msg_ms": _ms_per_call(lambda: conv.grid_from_msg(grid_msg)),
    }
    for name, value in figures.items():
        print(f"{name:32s} {value:8.3f}")
    print(json.dumps({k: round(v, 4) for k, v in figures.items()}))


if __name__ == "__main__":
    main()
