"""The border layer as topics: the posterior on ``virtual_borders/map``, the keep-out mask on
``keepout_filter_mask`` (both transient local, so Nav2's costmap filter and RViz get the last
one whenever they start) and RViz markers on ``~/borders``. (The borders are kept by the border
store, :mod:`virtual_borders.ros.store_link`.)"""

from __future__ import annotations

from typing import TYPE_CHECKING

from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from virtual_borders.ros import conversions as conv
from virtual_borders.ros.qos import LATCHED_QOS

if TYPE_CHECKING:
    from virtual_borders.borders import BorderLayer

__all__ = ["MASK_TOPIC", "POSTERIOR_TOPIC", "LayerPublisher"]

#: relative names; Nav2's keepout_params.yaml uses /keepout_filter_mask (see docs/nav2/)
MASK_TOPIC = "keepout_filter_mask"
POSTERIOR_TOPIC = "virtual_borders/map"


class LayerPublisher:
    """Publishes a :class:`~virtual_borders.borders.BorderLayer` (see the module docstring)."""

    def __init__(self, node: Node, map_frame: str) -> None:
        self._node = node
        self._frame = map_frame
        self._posterior = node.create_publisher(OccupancyGridMsg, POSTERIOR_TOPIC, LATCHED_QOS)
        self._mask = node.create_publisher(OccupancyGridMsg, MASK_TOPIC, LATCHED_QOS)
        self._markers = node.create_publisher(MarkerArray, "~/borders", LATCHED_QOS)
        self.published = 0

    def publish(self, layer: BorderLayer) -> None:
        """Publish ``layer``'s posterior, mask and markers."""
        now = float(self._node.get_clock().now().nanoseconds) * 1e-9
        self._posterior.publish(conv.grid_to_msg(layer.posterior, self._frame, now))
        self._mask.publish(conv.grid_to_msg(layer.keepout_grid(), self._frame, now))
        self._markers.publish(conv.borders_to_markers(layer.borders, self._frame, now))
        self.published += 1
