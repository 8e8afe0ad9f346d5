"""The live teaching view without a browser: the eyes picture (pixel checks on a known frame),
the observer that feeds the hub from a teaching run, the event JSON and the SSE stream."""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import httpx
import numpy as np
import pytest

from tests.web.browser import house_borders, serve
from virtual_borders.borders import Border, BorderKind, BorderLayer
from virtual_borders.cli.serve_cmd import run_simulated_teaching
from virtual_borders.control.command import VelocityCommand
from virtual_borders.detection.camera import CameraMount, kinect_camera_info
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import STATE_LED, TeachingState
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.teaching import FeedbackTee, SensorFrame, TeachingSession
from virtual_borders.web import CameraView, LiveHub, LiveUpdate, TeachingObserver
from virtual_borders.web.eyes import PALETTE_BGR, EyesStyle, draw_borders
from virtual_borders.web.live import MAX_SENT_POINTS, update_json

INFO = kinect_camera_info()
HEIGHT_M, PITCH_RAD = 0.5, 0.6
MOUNT = CameraMount(z_m=HEIGHT_M, pitch_rad=PITCH_RAD)
GREY = 128


def _room() -> OccupancyGrid:
    """10 m x 10 m of 0.05 m cells, walls on the outer ring."""
    cells = np.zeros((200, 200), dtype=np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    return OccupancyGrid(cells, 0.05)


def _pixel(forward_m: float, left_m: float) -> tuple[float, float]:
    """Pinhole pixel of the floor point (forward, left) of the robot, worked out by hand."""
    c, s = math.cos(PITCH_RAD), math.sin(PITCH_RAD)
    z = forward_m * c + HEIGHT_M * s
    return (
        INFO.fx * -left_m / z + INFO.cx,
        INFO.fy * (HEIGHT_M * c - forward_m * s) / z + INFO.cy,
    )


def _view(pose: Pose2D) -> CameraView:
    frame = np.full((INFO.height, INFO.width, 3), GREY, dtype=np.uint8)
    return CameraView(0.0, frame, INFO, MOUNT, pose)


def test_a_taught_line_is_drawn_where_the_pinhole_model_puts_it() -> None:
    # The robot at (2, 5) facing +x; a dividing line x = 4 m across the room (2 m ahead),
    # keeping off everything beyond it.
    pose = Pose2D(2.0, 5.0, 0.0)
    line = Border("l", BorderKind.SEPARATING, np.array([[4.025, 3.0], [4.025, 7.0]]), (6.0, 5.0))
    layer = BorderLayer(_room(), [line])
    picture = draw_borders(_view(pose), layer, EyesStyle(line_px=3, area_opacity=0.5))
    colour = PALETTE_BGR[0]
    for left in (-0.5, 0.0, 0.4):
        u, v = _pixel(2.025, left)
        assert tuple(picture[round(v), round(u)]) == colour, (left, u, v)
    # beyond the line (2.6 m ahead): the keep-off area, shaded half-way to the colour
    u, v = _pixel(2.6, 0.0)
    shaded = picture[round(v), round(u)].astype(int)
    assert np.abs(shaded - (np.array(colour) + GREY) / 2).max() <= 1
    # in front of the line (1 m ahead): the frame as it was
    u, v = _pixel(1.0, 0.0)
    assert tuple(picture[round(v), round(u)]) == (GREY, GREY, GREY)


def test_a_border_behind_the_robot_leaves_the_frame_as_it_was() -> None:
    pose = Pose2D(6.0, 5.0, 0.0)  # past the line, looking away from it
    square = np.array([[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]])
    layer = BorderLayer(_room(), [Border("s", BorderKind.POLYGON, square, (2.0, 2.0))])
    picture = draw_borders(_view(pose), layer)
    assert np.all(picture == GREY)


class _FakeRobot:
    """Frames at 10 Hz while it drives forward at 0.6 m/s; a NEXT button after 3 frames."""

    def __init__(self) -> None:
        self.t = 0.0
        self.frames = 0

    def sense(self) -> SensorFrame | None:
        bgr = np.zeros((INFO.height, INFO.width, 3), dtype=np.uint8)
        return SensorFrame(self.t, bgr, None, INFO, MOUNT, Pose2D(1.0 + 0.6 * self.t, 5.0, 0.0))

    def drive(self, command: VelocityCommand) -> None:
        self.t = round(self.t + 0.1, 6)
        self.frames += 1

    def button_events(self) -> Sequence[Event]:
        return [Event.NEXT] if self.frames == 3 else []


def test_the_observer_publishes_state_pose_path_recording_and_frames() -> None:
    hub = LiveHub()
    robot = _FakeRobot()
    observer = TeachingObserver(robot, hub)
    session = TeachingSession(_room(), FeedbackTee(observer))
    observer.attach(session)
    first = hub.latest()[1]  # the session shows its first state at once
    assert first is not None and first.state is TeachingState.START and first.pose is None
    states: list[TeachingState] = []
    for _ in range(10):
        for event in observer.button_events():
            session.handle_event(event, robot.t)
        frame = observer.sense()
        assert frame is not None
        observer.drive(session.process_frame(frame))
        update = hub.latest()[1]
        assert update is not None
        states.append(update.state)
    assert states[:3] == [TeachingState.START] * 3
    assert states[-1] is TeachingState.RECORD
    assert update is not None
    assert update.led == STATE_LED[TeachingState.RECORD]
    assert update.pose == Pose2D(1.0 + 0.6 * 0.9, 5.0, 0.0)
    assert len(update.recording) == 7  # the frames after the button, one pose each
    assert np.allclose(np.diff(update.path[:, 0]), 0.06)  # 6 cm a frame: every pose kept
    camera_sequence, view = hub.latest_camera()
    assert camera_sequence == 10 and view is not None and view.stamp_s == pytest.approx(0.9)


def test_event_json_names_the_state_and_thins_long_paths() -> None:
    long_path = np.column_stack([np.arange(5000.0), np.zeros(5000)])
    update = LiveUpdate(
        1.5,
        TeachingState.KEEP_OFF,
        STATE_LED[TeachingState.KEEP_OFF],
        Pose2D(1.0, 2.0, 0.5),
        long_path,
        (3.0, 4.0),
        np.empty((0, 2)),
        2,
    )
    body = update_json(update, 7)
    assert (body["seq"], body["state"], body["borders"]) == (7, "keep_off", 2)
    assert body["led"] == {"name": "red", "rgb": [1.0, 0.0, 0.0]}
    assert body["pose"] == {"x": 1.0, "y": 2.0, "yaw_rad": 0.5}
    path = body["path"]
    assert isinstance(path, list) and len(path) == MAX_SENT_POINTS
    assert path[0] == [0.0, 0.0] and path[-1] == [4999.0, 0.0]  # both ends kept
    assert json.loads(json.dumps(body)) == body


def test_the_stream_sends_each_new_update_as_an_event(tmp_path: Path) -> None:
    with serve(tmp_path, house_borders(), live=True) as srv:
        assert srv.hub is not None
        hub = srv.hub
        with httpx.stream("GET", srv.url + "api/live", timeout=5.0) as resp:
            assert resp.status_code == 200
            assert resp.headers["content-type"].startswith("text/event-stream")
            lines = resp.iter_lines()
            seen: list[str] = []
            start = TeachingState.START
            hub.publish(
                LiveUpdate(
                    0.0, start, STATE_LED[start], None, np.empty((0, 2)), None, np.empty((0, 2))
                )
            )
            for line in lines:
                if line.startswith("data: "):
                    seen.append(json.loads(line[6:])["state"])
                    if len(seen) == 1:
                        record = TeachingState.RECORD
                        hub.publish(
                            LiveUpdate(
                                0.1,
                                record,
                                STATE_LED[record],
                                None,
                                np.empty((0, 2)),
                                None,
                                np.empty((0, 2)),
                            )
                        )
                    else:
                        break
        assert seen == ["start", "record"]
        assert httpx.get(srv.url + "api/live/eyes.jpg").status_code == 404  # no frame yet


@pytest.mark.slow
def test_the_simulator_drives_the_live_feed_into_record() -> None:
    from virtual_borders.sim.scenario import load_scenario

    hub = LiveHub()
    stop = threading.Event()
    scenario = load_scenario("carpet")
    runner = threading.Thread(
        target=run_simulated_teaching,
        args=(scenario, hub, None, stop),
        kwargs={"speed": math.inf, "max_duration_s": 120.0},
    )
    runner.start()
    deadline = time.monotonic() + 120.0
    seen: set[TeachingState] = set()
    try:
        while runner.is_alive() and time.monotonic() < deadline:
            update = hub.latest()[1]
            if update is not None:
                seen.add(update.state)
                if TeachingState.RECORD in seen:
                    break
            time.sleep(0.05)
    finally:
        stop.set()
        runner.join(timeout=30.0)
    assert TeachingState.RECORD in seen
    assert hub.latest_camera()[1] is not None


def test_a_node_that_runs_the_session_itself_feeds_the_hub_without_a_robot() -> None:
    hub = LiveHub()
    observer = TeachingObserver(None, hub)
    session = TeachingSession(_room(), FeedbackTee(observer))
    observer.attach(session)
    robot = _FakeRobot()
    for _ in range(4):
        frame = robot.sense()
        assert frame is not None
        observer.frame_seen(frame)
        session.process_frame(frame)
        observer.frame_processed()
        robot.drive(VelocityCommand(0.0, 0.0))
    update = hub.latest()[1]
    assert update is not None and update.pose == Pose2D(1.0 + 0.6 * 0.3, 5.0, 0.0)
    assert hub.latest_camera()[0] == 4
    assert observer.sense() is None and observer.button_events() == ()


def test_the_stream_coalesces_a_steady_producer_in_order_up_to_its_newest_update(
    tmp_path: Path,
) -> None:
    """A producer at 20 Hz (a camera's rate) for 60 updates: the stream sends newer updates
    only, in order, never more than were published, and ends with the newest one (an update
    is coalesced into a newer one, never lost at the end). How many a second reach a page
    (the issue's >= 5, the cap of ``stream_rate_hz``) is measured by benchmarks/bench_web.py
    (``live_events_per_s``), not asserted here."""
    published = 60
    with serve(tmp_path, house_borders(), live=True) as srv:
        assert srv.hub is not None
        hub = srv.hub
        stop = threading.Event()

        def produce() -> None:
            record = TeachingState.RECORD
            for i in range(1, published + 1):
                if stop.wait(0.05):
                    return
                pose = Pose2D(0.05 * i, 0.0, 0.0)
                path = np.empty((0, 2))
                hub.publish(LiveUpdate(float(i), record, STATE_LED[record], pose, path, None, path))

        producer = threading.Thread(target=produce, daemon=True)
        producer.start()
        stamps: list[float] = []
        try:
            with httpx.stream("GET", srv.url + "api/live", timeout=30.0) as resp:
                for line in resp.iter_lines():
                    if line.startswith("data: "):
                        stamps.append(json.loads(line[6:])["stamp_s"])
                        if stamps[-1] == published:
                            break
        finally:
            stop.set()
            producer.join(timeout=5.0)
        assert stamps[-1] == published
        assert stamps == sorted(set(stamps))  # newer only, in order
        assert 2 <= len(stamps) <= published
