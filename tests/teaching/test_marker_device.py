"""TeachingSession with the marker device: the follow card is followed, event cards switch
states after the hold time, and the pointer path is untouched."""

from __future__ import annotations

import math

import numpy as np

from tests.teaching.scripted import Recorder
from virtual_borders.detection.aruco import MarkerConfig
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.frames import Pose2D
from virtual_borders.interaction import TeachingState
from virtual_borders.interaction.markers import MarkerEventConfig
from virtual_borders.maps import OccupancyGrid
from virtual_borders.sim.marker_card import CardConfig, card_facing_camera, draw_card
from virtual_borders.teaching import SensorFrame, TeachingSession
from virtual_borders.teaching.devices import MarkerDevice, MarkerDeviceConfig

INFO = kinect_camera_info()
MOUNT = CameraMount(z_m=0.5, pitch_rad=0.6)
CARD = CardConfig(0.12, 0.16)
DT = 1 / 15
POSE = Pose2D(2.0, 2.0, 0.0)


def _frame(t: float, marker_id: int | None, xy: tuple[float, float] = (1.2, 0.0)) -> SensorFrame:
    bgr = np.full((480, 640, 3), 110, np.uint8)
    depth = np.full((480, 640), 1500, np.uint16)
    if marker_id is not None:
        pose = card_facing_camera(xy, 0.12, MOUNT, tilt_rad=0.3)
        draw_card(bgr, depth, INFO, MOUNT, pose, marker_id=marker_id, config=CARD)
    return SensorFrame(t, bgr, depth, INFO, MOUNT, POSE)


def _session() -> TeachingSession:
    prior = OccupancyGrid(np.zeros((120, 120), np.int8), 0.05)
    config = MarkerDeviceConfig(MarkerConfig(side_m=0.12), MarkerEventConfig(1.0, 0.3))
    return TeachingSession(prior, Recorder(), device=MarkerDevice(config))


def test_follow_card_is_followed_and_located() -> None:
    session = _session()
    for i in range(15):
        command = session.process_frame(_frame(i * DT, 0, (1.4, 0.2)))
    assert command.linear_mps > 0.05 and command.angular_radps > 0.05
    spot = session.last_spot
    assert spot is not None
    assert math.dist(spot.base_xyz[:2], (1.4, 0.2)) < 0.02
    assert math.dist(spot.map_xyz[:2], (3.4, 2.2)) < 0.02


def test_next_card_switches_to_record_after_the_hold_time_once() -> None:
    session = _session()
    states = []
    for i in range(40):
        session.process_frame(_frame(i * DT, 1))
        states.append(session.state)
    first = states.index(TeachingState.RECORD)
    assert first == 15  # 1.0 s after the first frame showing the card
    assert all(s is TeachingState.RECORD for s in states[first:])  # one event per showing
    assert len(session.transitions) == 1


def test_no_card_no_motion() -> None:
    session = _session()
    for i in range(10):
        command = session.process_frame(_frame(i * DT, None))
    assert command.is_stop and session.last_spot is None
