"""The session keeps the read contract (``teaching.protocols``): before it reads a frame it
asks for the pixels it will read, the search window and the depth windows round it, and for
the whole frame before anything else (no window yet, a window without the spot, another
device, a detector that reads more). Frames without a fill behave as before."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from tests.teaching.scripted import Recorder
from virtual_borders.detection import DetectorConfig
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.detection.depth import MAX_RADIUS_PX
from virtual_borders.frames import Pose2D
from virtual_borders.maps import OccupancyGrid
from virtual_borders.teaching import PixelRect, SensorFrame, TeachingConfig, TeachingSession

INFO = kinect_camera_info()
MOUNT = CameraMount(z_m=0.5, pitch_rad=0.6)
POSE = Pose2D(2.0, 2.0, 0.0)
DT = 1 / 15
WINDOW = DetectorConfig().search_window_px or 0


@dataclass
class Calls:
    """A :class:`FrameFill` that records what it was asked for."""

    asked: list[PixelRect | None] = field(default_factory=list)  # None: the whole frame

    def ensure(self, rect: PixelRect) -> None:
        self.asked.append(rect)

    def complete(self) -> None:
        self.asked.append(None)


def _frame(t: float, spot: tuple[int, int] | None, fill: Calls | None) -> SensorFrame:
    bgr = np.full((480, 640, 3), 60, np.uint8)
    if spot is not None:
        cv2.circle(bgr, spot, 4, (40, 40, 250), -1)
        cv2.circle(bgr, spot, 1, (255, 255, 255), -1)
    depth = np.full((480, 640), 1500, np.uint16)
    return SensorFrame(t, bgr, depth, INFO, MOUNT, POSE, fill=fill)


def _session(config: TeachingConfig | None = None) -> TeachingSession:
    return TeachingSession(OccupancyGrid(np.zeros((120, 120), np.int8), 0.05), Recorder(), config)


def test_the_session_asks_for_its_window_and_for_the_whole_frame_before_anything_else() -> None:
    session = _session()
    calls = [Calls() for _ in range(4)]
    session.process_frame(_frame(0.0, (300, 330), calls[0]))  # no window yet
    assert calls[0].asked == [None]
    detection = session.last_detection
    assert detection is not None
    session.process_frame(_frame(DT, (304, 332), calls[1]))  # found in the window
    cu, cv = round(detection.u), round(detection.v)
    half, m = WINDOW // 2, MAX_RADIUS_PX
    assert calls[1].asked == [
        PixelRect(cv - half - m, cv - half + WINDOW + m, cu - half - m, cu - half + WINDOW + m)
    ]
    session.process_frame(_frame(2 * DT, (600, 60), calls[2]))  # far off: the fallback
    assert calls[2].asked[0] is not None and calls[2].asked[1:] == [None]
    session.process_frame(_frame(10.0, (300, 330), calls[3]))  # the last spot too old
    assert calls[3].asked == [None]


def test_a_detector_that_reads_more_gets_whole_frames() -> None:
    verified = replace(TeachingConfig().detector, peak_offset=40.0)
    session = _session(TeachingConfig(detector=verified))
    for k in range(3):
        calls = Calls()
        session.process_frame(_frame(k * DT, (300, 330), calls))
        assert calls.asked[:1] == [None]


def test_frames_without_a_fill_give_the_same_commands() -> None:
    with_fill, without = _session(), _session()
    spots = [(300, 330), (306, 333), (312, 336), None, (320, 340), (600, 60)]
    for k, spot in enumerate(spots):
        a = with_fill.process_frame(_frame(k * DT, spot, Calls()))
        b = without.process_frame(_frame(k * DT, spot, None))
        assert a == b
        assert with_fill.last_detection == without.last_detection


def test_another_device_gets_the_whole_frame() -> None:
    from virtual_borders.detection.aruco import MarkerConfig
    from virtual_borders.interaction.markers import MarkerEventConfig
    from virtual_borders.teaching.devices import MarkerDevice, MarkerDeviceConfig

    config = MarkerDeviceConfig(MarkerConfig(side_m=0.12), MarkerEventConfig(1.0, 0.3))
    session = TeachingSession(
        OccupancyGrid(np.zeros((120, 120), np.int8), 0.05),
        Recorder(),
        device=MarkerDevice(config),
    )
    calls = Calls()
    session.process_frame(_frame(0.0, None, calls))
    assert calls.asked == [None]
