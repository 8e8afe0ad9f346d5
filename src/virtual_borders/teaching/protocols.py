"""What the teaching run needs from a robot: frames with poses in, velocity commands out.

The simulator and the ROS 2 node both implement :class:`Robot`; the teaching core knows
nothing else of either.

**The read contract.** A frame may come with a :class:`FrameFill` (``SensorFrame.fill``):
its pixels are then made when they are asked for (the simulator renders only what the
teaching session reads). Whoever reads a frame's ``bgr`` or ``depth`` asks first:
:meth:`SensorFrame.ensure` for a rectangle it will read nothing outside of,
:meth:`SensorFrame.complete` for anything else; both do nothing on a frame without a fill
(every frame from a real robot, and the simulator's unless asked for region rendering).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraInfo, CameraMount
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event

__all__ = ["FrameFill", "PixelRect", "Robot", "SensorFrame"]


@dataclass(frozen=True, slots=True)
class PixelRect:
    """A rectangle of pixels: rows ``v_lo`` to ``v_hi`` and columns ``u_lo`` to ``u_hi``,
    half-open (a rectangle reaching beyond the image stands for its part inside)."""

    v_lo: int
    v_hi: int
    u_lo: int
    u_hi: int


class FrameFill(Protocol):
    """Makes a frame's pixels on demand (see the module docstring)."""

    def ensure(self, rect: PixelRect) -> None:
        """Make every pixel of ``rect`` (colour and depth) final."""
        ...

    def complete(self) -> None:
        """Make every pixel of the frame final."""
        ...


@dataclass(frozen=True, eq=False)
class SensorFrame:
    """One synchronised RGB-D observation.

    Attributes:
        stamp_s: time of the frame in seconds (sim time or ROS time).
        bgr: colour image, uint8 (H, W, 3), BGR order.
        depth: registered depth, uint16 millimetres or float32 metres (H, W); 0 or NaN is a
            hole. None when the robot has no depth camera.
        camera_info: the colour camera's intrinsics.
        mount: the camera's pose on the robot.
        pose: the robot's estimated pose in the ``map`` frame at ``stamp_s`` (what the
            localisation says, not the truth).
        fill: None for a complete frame; else what makes its pixels when they are asked
            for: read ``bgr`` and ``depth`` only where :meth:`ensure` or :meth:`complete`
            was called.
    """

    stamp_s: float
    bgr: npt.NDArray[np.uint8]
    depth: npt.NDArray[np.uint16] | npt.NDArray[np.float32] | None
    camera_info: CameraInfo
    mount: CameraMount
    pose: Pose2D
    fill: FrameFill | None = None

    def ensure(self, rect: PixelRect) -> None:
        """Make the pixels of ``rect`` final before reading them (nothing to do without a
        fill)."""
        if self.fill is not None:
            self.fill.ensure(rect)

    def complete(self) -> None:
        """Make every pixel final before reading beyond a rectangle passed to
        :meth:`ensure` (nothing to do without a fill)."""
        if self.fill is not None:
            self.fill.complete()


class Robot(Protocol):
    """A mobile robot as the teaching run sees it."""

    def sense(self) -> SensorFrame | None:
        """The newest frame, or None when none has arrived since the last call."""
        ...

    def drive(self, command: VelocityCommand) -> None:
        """Send a velocity command (the simulator advances its clock by one frame period)."""
        ...

    def button_events(self) -> Sequence[Event]:
        """Button presses since the last call, oldest first."""
        ...
