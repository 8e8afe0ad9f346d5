"""A polygon's recording that ends too far from its start is warned about (issue 16): it
becomes a separating curve extended to the walls, and the person is told by a beep, the log
and the committed border's warning."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from tests.teaching.scripted import Recorder, ScriptedCamera, ahead, rectangle_poses
from virtual_borders.borders import BorderConfig, BorderKind
from virtual_borders.borders.model import open_loop_gap_m
from virtual_borders.frames import Pose2D
from virtual_borders.interaction import Beep, Event
from virtual_borders.teaching import TeachingSession


def test_the_gap_of_a_nearly_closed_chain() -> None:
    ring = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0], [0.0, 0.7]])
    assert open_loop_gap_m(ring) == pytest.approx(0.7)  # 0.7 of 4.7 m: meant to close
    assert open_loop_gap_m(ring[:-1]) is None  # a U 1 m wide: 2 close distances, a curve
    closed = np.vstack([ring[:-1], [[0.0, 0.3]]])
    assert open_loop_gap_m(closed) is None  # 0.3 m < close_distance_m: a polygon
    ell = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert open_loop_gap_m(ell) is None  # 1.41 m apart on 2 m: a curve, not a loop
    assert open_loop_gap_m(ring, BorderConfig(close_distance_m=0.8)) is None


def test_an_open_rectangle_is_committed_with_a_warning(caplog: pytest.LogCaptureFixture) -> None:
    camera = ScriptedCamera()
    feedback = Recorder()
    session = TeachingSession(camera.scenario.prior, feedback)
    heard: list[str] = []
    session.add_warning_listener(heard.append)
    # once round lab-01's rectangle, but stopping 0.7 m before the start
    path = [p for p in rectangle_poses(2.2, 1.3, 3.6, 2.1) if not (p.x < 2.21 and p.y < 2.0)]
    assert math.dist((path[-1].x, path[-1].y), (2.2, 1.3)) == pytest.approx(0.75, abs=0.06)
    session.process_frame(camera.frame(path[0], ahead(path[0], 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    for pose in path:
        session.process_frame(camera.frame(pose, ahead(pose, 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    last = path[-1]
    facing = Pose2D(last.x, last.y, math.atan2(1.7 - last.y, 2.9 - last.x))
    for _ in range(5):
        session.process_frame(camera.frame(facing, (2.9, 1.7)))
    with caplog.at_level(logging.WARNING, logger="virtual_borders.teaching.session"):
        session.handle_event(Event.NEXT, camera.clock_s)
    (committed,) = session.committed
    assert committed.border.kind is BorderKind.SEPARATING
    assert feedback.beeps[-2:] == [Beep.COMMIT, Beep.NOT_CLOSED]
    assert committed.warning is not None
    assert "from its start (a polygon must end within close_distance_m = 0.50 m)" in (
        committed.warning
    )
    assert "separating curve extended to the walls" in caplog.text
    assert heard == [committed.warning]  # the ROS node's logger hears it so


def _teach_rectangle(
    session: TeachingSession, camera: ScriptedCamera, spot: tuple[float, float]
) -> None:
    """Drive once round lab-01's rectangle (closed) in Record, then show ``spot`` in Keep Off
    and commit."""
    path = rectangle_poses(2.2, 1.3, 3.6, 2.1)
    session.process_frame(camera.frame(path[0], ahead(path[0], 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    for pose in path:
        session.process_frame(camera.frame(pose, ahead(pose, 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    last = path[-1]
    facing = Pose2D(last.x, last.y, math.atan2(spot[1] - last.y, spot[0] - last.x))
    for _ in range(5):
        session.process_frame(camera.frame(facing, spot))
    session.handle_event(Event.NEXT, camera.clock_s)


def test_keeping_off_the_outside_of_a_polygon_is_warned_about() -> None:
    camera = ScriptedCamera()
    session = TeachingSession(camera.scenario.prior, Recorder())
    heard: list[str] = []
    session.add_warning_listener(heard.append)
    _teach_rectangle(session, camera, (1.6, 1.7))  # outside the rectangle: the rest of the room
    (committed,) = session.committed
    assert committed.border.kind is BorderKind.POLYGON
    assert committed.warning is None  # it closed
    assert len(heard) == 1
    assert heard[0].startswith(f"border {committed.border.id}: this border keeps off ")
    assert "of the map's free space" in heard[0]


def test_keeping_off_the_inside_of_a_small_polygon_is_not() -> None:
    camera = ScriptedCamera()
    session = TeachingSession(camera.scenario.prior, Recorder())
    heard: list[str] = []
    session.add_warning_listener(heard.append)
    _teach_rectangle(session, camera, (2.9, 1.7))
    assert len(session.committed) == 1
    assert heard == []


def test_a_session_that_does_not_log_still_records_the_area_warning(
    caplog: pytest.LogCaptureFixture,
) -> None:
    camera = ScriptedCamera()
    session = TeachingSession(camera.scenario.prior, Recorder(), log_warnings=False)
    heard: list[str] = []
    session.add_warning_listener(heard.append)
    with caplog.at_level(logging.WARNING, logger="virtual_borders.teaching.session"):
        _teach_rectangle(session, camera, (1.6, 1.7))  # the rest of the room kept off
    (committed,) = session.committed
    assert committed.area_warning is not None
    assert committed.area_warning.free_share > 0.25
    assert heard == [f"border {committed.border.id}: {committed.area_warning.message}"]
    assert caplog.records == []  # batch runs count it in runs.csv instead


def test_a_small_keep_off_area_has_no_area_warning() -> None:
    camera = ScriptedCamera()
    session = TeachingSession(camera.scenario.prior, Recorder())
    _teach_rectangle(session, camera, (2.9, 1.7))
    (committed,) = session.committed
    assert committed.area_warning is None
