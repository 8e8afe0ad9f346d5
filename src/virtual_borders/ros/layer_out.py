"""The border layer as topics: the posterior on ``virtual_borders/map``, the keep-out mask on
``keepout_filter_mask`` (both transient local, so Nav2's costmap filter and RViz get the last
one whenever they start) and RViz markers on ``~/borders``; optionally the borders saved to a
GeoJSON file."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from virtual_borders.errors import VirtualBordersError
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

    def publish(self, layer: BorderLayer, save_to: Path | None) -> None:
        """Publish ``layer``; save its borders to ``save_to`` (if given) atomically."""
        now = float(self._node.get_clock().now().nanoseconds) * 1e-9
        self._posterior.publish(conv.grid_to_msg(layer.posterior, self._frame, now))
        self._mask.publish(conv.grid_to_msg(layer.keepout_grid(), self._frame, now))
        self._markers.publish(conv.borders_to_markers(layer.borders, self._frame, now))
        self.published += 1
        if save_to is not None:
            from virtual_borders.borders import save_borders

            try:
                save_borders(save_to, layer.borders, prior=layer.prior)
            except VirtualBordersError as exc:
                self._node.get_logger().error(f"cannot save borders: {exc}")
