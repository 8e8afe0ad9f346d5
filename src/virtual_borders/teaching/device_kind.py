"""The kinds of interaction device (:class:`DeviceKind`), apart from the devices themselves.

Plain Python: configs that only name a device (``vborders ros sim --device``, the evaluation's
``--device``) import this, not :mod:`.devices` and its OpenCV marker detector.
"""

from __future__ import annotations

import enum

__all__ = ["DeviceKind"]


class DeviceKind(enum.Enum):
    """The interaction devices a teaching run can use."""

    POINTER = "pointer"
    MARKER = "marker"
