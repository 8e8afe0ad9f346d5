"""The teach node's interaction device as parameters: ``-p device:=marker``.

``device`` is ``pointer`` (the laser pointer, the default) or ``marker`` (the paper's ArUco
marker cards, :class:`~virtual_borders.teaching.devices.MarkerDevice`). The cards are the
``marker.*`` parameters, every leaf of
:class:`~virtual_borders.teaching.devices.MarkerDeviceConfig` by its dotted name, generated
as the other config parameters are (:mod:`virtual_borders.ros.params`):
``marker.markers.follow_id`` / ``next_id`` / ``previous_id`` (0 / 1 / 2), ``marker.markers.side_m``
(the printed marker's side, 0.15 m), ``marker.markers.dictionary`` (``DICT_4X4_50``),
``marker.events.hold_s`` (how long an event card must be shown, 1.0 s), and so on. They are
declared whatever the device, so a parameters file may carry both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rclpy.node import Node

from virtual_borders.ros.params import declare_config, read_config
from virtual_borders.teaching.devices import (
    DeviceKind,
    GuidanceDevice,
    MarkerDevice,
    MarkerDeviceConfig,
)

__all__ = ["DEVICE_PREFIX", "DeviceSettings", "NodeDevice", "read_device"]

#: the prefix of the marker cards' parameters
DEVICE_PREFIX = "marker."


@dataclass(frozen=True)
class NodeDevice:
    """The node's ``device`` parameter.

    Attributes:
        device: the interaction device: ``pointer`` (laser pointer and blink codes) or
            ``marker`` (ArUco cards: one to follow, one for ``next``, one for ``previous``).
    """

    device: DeviceKind = DeviceKind.POINTER


@dataclass(frozen=True)
class DeviceSettings:
    """The device the node's parameters chose, and the marker cards' settings."""

    kind: DeviceKind = DeviceKind.POINTER
    marker: MarkerDeviceConfig = field(default_factory=MarkerDeviceConfig)

    def make(self) -> GuidanceDevice | None:
        """A fresh device for a teaching session (None: the session's built-in pointer)."""
        if self.kind is DeviceKind.MARKER:
            return MarkerDevice(self.marker)
        return None

    def describe(self) -> str:
        """One line for the node's log."""
        if self.kind is DeviceKind.POINTER:
            return "device pointer (laser spot and blink codes)"
        m = self.marker.markers
        return (
            f"device marker ({m.dictionary.value}, follow {m.follow_id}, next {m.next_id}, "
            f"previous {m.previous_id}, side {m.side_m} m, hold {self.marker.events.hold_s} s)"
        )


def read_device(node: Node) -> DeviceSettings:
    """Declare ``device`` and ``marker.*`` on ``node`` and read them."""
    declare_config(node, NodeDevice())
    declare_config(node, MarkerDeviceConfig(), DEVICE_PREFIX)
    kind = read_config(node, NodeDevice()).device
    marker = read_config(node, MarkerDeviceConfig(), DEVICE_PREFIX)
    return DeviceSettings(kind, marker)
