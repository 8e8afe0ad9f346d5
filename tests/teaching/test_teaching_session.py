"""TeachingSession against scripted frames: known states, commands and borders."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.teaching.scripted import FRAME_PERIOD_S, Recorder, ScriptedCamera, ahead, rectangle_poses
from virtual_borders.borders import BorderKind
from virtual_borders.frames import Pose2D
from virtual_borders.interaction import Beep, Event, TeachingState
from virtual_borders.teaching import TeachingConfig, TeachingSession


@pytest.fixture
def camera() -> ScriptedCamera:
    return ScriptedCamera("lab-01")


def make_session(camera: ScriptedCamera, **config: object) -> tuple[TeachingSession, Recorder]:
    feedback = Recorder()
    session = TeachingSession(camera.scenario.prior, feedback, TeachingConfig(**config))  # type: ignore[arg-type]
    return session, feedback


def test_robot_drives_towards_a_spot_ahead_and_turns_towards_one_aside(
    camera: ScriptedCamera,
) -> None:
    session, _ = make_session(camera)
    pose = Pose2D(1.0, 1.7, 0.0)
    commands = [session.process_frame(camera.frame(pose, ahead(pose, 1.5))) for _ in range(15)]
    assert commands[-1].linear_mps > 0.1
    assert abs(commands[-1].angular_radps) < 0.1
    left = [session.process_frame(camera.frame(pose, ahead(pose, 1.2, 0.3))) for _ in range(15)]
    assert left[-1].angular_radps > 0.2


def test_spot_lost_stops_the_robot_within_the_timeout_and_following_resumes(
    camera: ScriptedCamera,
) -> None:
    session, _ = make_session(camera)
    timeout = session.config.follower.lost_timeout_s
    pose = Pose2D(1.0, 1.7, 0.0)
    for _ in range(20):
        moving = session.process_frame(camera.frame(pose, ahead(pose, 1.5)))
    assert moving.linear_mps > 0.1
    lost_at = camera.clock_s
    stopped_at = None
    for _ in range(20):
        command = session.process_frame(camera.frame(pose, None))
        if command.is_stop and stopped_at is None:
            stopped_at = camera.clock_s
    assert stopped_at is not None
    assert stopped_at - lost_at <= timeout + FRAME_PERIOD_S + 1e-9
    resumed = [session.process_frame(camera.frame(pose, ahead(pose, 1.5))) for _ in range(15)]
    assert resumed[-1].linear_mps > 0.1


def test_keep_off_rotates_in_place(camera: ScriptedCamera) -> None:
    session, _ = make_session(camera)
    pose = Pose2D(1.0, 1.7, 0.0)
    session.process_frame(camera.frame(pose, ahead(pose, 1.5)))
    session.handle_event(Event.NEXT, camera.clock_s)
    for p in rectangle_poses(2.2, 1.3, 3.6, 2.1)[:20]:
        session.process_frame(camera.frame(p, ahead(p, 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    assert session.state is TeachingState.KEEP_OFF
    commands = [session.process_frame(camera.frame(pose, ahead(pose, 1.3, 0.3))) for _ in range(15)]
    assert commands[-1].linear_mps == 0.0
    assert commands[-1].angular_radps > 0.1


def record_rectangle(session: TeachingSession, camera: ScriptedCamera) -> Pose2D:
    """Record a drive round lab-01's ground-truth rectangle and go to Keep Off; the last pose."""
    path = rectangle_poses(2.2, 1.3, 3.6, 2.1)
    session.process_frame(camera.frame(path[0], ahead(path[0], 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    for pose in path:
        session.process_frame(camera.frame(pose, ahead(pose, 1.0)))
    session.handle_event(Event.NEXT, camera.clock_s)
    return path[-1]


def teach_rectangle(session: TeachingSession, camera: ScriptedCamera) -> None:
    """Record a drive round lab-01's ground-truth rectangle, then point inside it."""
    last = record_rectangle(session, camera)
    facing = Pose2D(last.x, last.y, math.atan2(1.7 - last.y, 2.9 - last.x))
    for _ in range(5):
        session.process_frame(camera.frame(facing, (2.9, 1.7)))
    session.handle_event(Event.NEXT, camera.clock_s)


def test_a_recorded_rectangle_becomes_a_closed_border_with_the_known_area(
    camera: ScriptedCamera,
) -> None:
    session, feedback = make_session(camera)
    teach_rectangle(session, camera)
    assert session.state is TeachingState.START
    assert [b.kind for b in session.layer.borders] == [BorderKind.POLYGON]
    # 1.40 m x 0.80 m = 1.12 m²; the 8-connected line adds about half a cell of perimeter.
    area = session.layer.results[0].keep_off_area_m2
    assert area == pytest.approx(1.12, abs=4.4 * 0.025)
    assert feedback.states == [
        TeachingState.START,
        TeachingState.RECORD,
        TeachingState.KEEP_OFF,
        TeachingState.START,
    ]
    assert feedback.beeps == [Beep.START_RECORD, Beep.RECORD_KEEP_OFF, Beep.COMMIT]
    assert session.committed[0].record_time_s > 0


def test_previous_in_start_removes_the_last_border(camera: ScriptedCamera) -> None:
    session, feedback = make_session(camera)
    changes: list[int] = []
    session.add_listener(lambda layer: changes.append(len(layer.borders)))
    teach_rectangle(session, camera)
    assert len(session.layer.borders) == 1
    session.handle_event(Event.PREVIOUS, camera.clock_s)
    assert len(session.layer.borders) == 0
    assert session.posterior == camera.scenario.prior
    assert changes == [1, 0]
    assert feedback.beeps[-1] is Beep.UNDO
    assert session.refusal is None
    session.handle_event(Event.PREVIOUS, camera.clock_s)
    assert session.refusal == "there is no border to undo"
    assert feedback.beeps == [
        Beep.START_RECORD,
        Beep.RECORD_KEEP_OFF,
        Beep.COMMIT,
        Beep.UNDO,
        Beep.ERROR,
    ]


def test_next_with_a_too_short_recording_stays_in_record(camera: ScriptedCamera) -> None:
    session, feedback = make_session(camera)
    pose = Pose2D(1.0, 1.7, 0.0)
    session.process_frame(camera.frame(pose, ahead(pose, 1.5)))
    session.handle_event(Event.NEXT, camera.clock_s)
    for _ in range(3):
        session.process_frame(camera.frame(pose, ahead(pose, 1.5)))
    session.handle_event(Event.NEXT, camera.clock_s)
    assert session.state is TeachingState.RECORD
    assert feedback.beeps[-1] is Beep.ERROR
    assert session.refusal is not None
    assert session.refusal.startswith("the recording is 0.00 m long, shorter than 0.")


def test_keep_off_without_a_spot_cannot_commit(camera: ScriptedCamera) -> None:
    session, feedback = make_session(camera)
    path = rectangle_poses(2.2, 1.3, 3.6, 2.1)
    session.handle_event(Event.NEXT, camera.clock_s)
    for pose in path:
        session.process_frame(camera.frame(pose, None))
    session.handle_event(Event.NEXT, camera.clock_s)
    assert session.state is TeachingState.KEEP_OFF
    session.handle_event(Event.NEXT, camera.clock_s)
    assert session.state is TeachingState.KEEP_OFF
    assert feedback.beeps[-1] is Beep.ERROR
    assert session.refusal == "no keep-off spot seen in Keep Off yet"


def test_a_keep_off_spot_on_the_border_is_refused_with_the_reason(camera: ScriptedCamera) -> None:
    session, feedback = make_session(camera)
    record_rectangle(session, camera)
    on_edge = (3.6125, 1.7125)  # the centre of a cell of the rectangle's right edge
    facing = Pose2D(2.9, 0.6, math.atan2(on_edge[1] - 0.6, on_edge[0] - 2.9))
    for _ in range(5):
        session.process_frame(camera.frame(facing, on_edge))
    session.handle_event(Event.NEXT, camera.clock_s)
    assert session.state is TeachingState.KEEP_OFF
    assert feedback.beeps[-1] is Beep.ERROR
    assert session.refusal is not None
    assert session.refusal.startswith("the keep-off spot gives no border: ")
    assert "lies on the border itself" in session.refusal
    # a spot inside the rectangle then commits, and the reason is gone
    for _ in range(5):
        session.process_frame(camera.frame(facing, (2.9, 1.7)))
    done = session.handle_event(Event.NEXT, camera.clock_s)
    assert done.target is TeachingState.START
    assert session.refusal is None


def test_watchdog_stops_when_frames_stop(camera: ScriptedCamera) -> None:
    session, _ = make_session(camera)
    assert session.watchdog(0.0) is not None
    pose = Pose2D(1.0, 1.7, 0.0)
    session.process_frame(camera.frame(pose, ahead(pose, 1.5)))
    assert session.watchdog(camera.clock_s + 0.1) is None
    stop = session.watchdog(camera.clock_s + session.config.frame_timeout_s)
    assert stop is not None and stop.is_stop


def test_recording_holds_the_estimated_poses(camera: ScriptedCamera) -> None:
    session, _ = make_session(camera)
    session.handle_event(Event.NEXT, 0.0)
    poses = [Pose2D(1.0 + 0.1 * i, 1.7, 0.0) for i in range(5)]
    for pose in poses:
        session.process_frame(camera.frame(pose, None))
    np.testing.assert_allclose(session.recording[:, 1:3], [[p.x, p.y] for p in poses])
