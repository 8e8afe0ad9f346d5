"""The whole simulation: the Robot and Feedback protocols, seeds, a full taught run."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from tests.sim.helpers import room
from virtual_borders.control.command import VelocityCommand
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import STATE_LED, Beep, TeachingState
from virtual_borders.sim.person import PersonProfile
from virtual_borders.sim.render import CameraConfig, RgbdRenderer
from virtual_borders.sim.scenario import load_scenario
from virtual_borders.sim.simulation import Simulation, renderer_for, world_for
from virtual_borders.teaching.protocols import SensorFrame

SCENE = room()
NEXT_STATE = {
    TeachingState.START: TeachingState.RECORD,
    TeachingState.RECORD: TeachingState.KEEP_OFF,
    TeachingState.KEEP_OFF: TeachingState.START,
}


def _chase(sim: Simulation, state: TeachingState) -> VelocityCommand:
    """A follower that knows where the spot is (no camera): stop 0.6 m short of it."""
    spot, p = sim.spot, sim.true_pose
    if spot is None:
        return VelocityCommand()
    bearing = math.atan2(spot[1] - p.y, spot[0] - p.x) - p.yaw
    bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
    d = math.dist(spot, (p.x, p.y))
    v = 0.0 if state is TeachingState.KEEP_OFF else min(0.25, max(0.0, 0.6 * (d - 0.6)))
    return VelocityCommand(v * max(0.0, math.cos(bearing)), 1.5 * bearing)


def test_frames_carry_the_estimated_pose_and_the_camera() -> None:
    sim = Simulation(SCENE, seed=3)
    frame = sim.sense()
    assert isinstance(frame, SensorFrame)
    assert frame.pose == sim.estimated_pose != sim.true_pose
    assert frame.bgr.shape == (480, 640, 3) and frame.depth is not None
    assert frame.camera_info is sim.renderer.info and frame.stamp_s == 0.0


def test_same_seed_same_frames_and_path() -> None:
    runs = []
    for seed in (5, 5, 6):
        sim = Simulation(SCENE, PersonProfile.novice(), seed=seed, start_index=1)
        frames = []
        for k in range(20):
            frames.append(sim.sense().bgr)
            sim.drive(VelocityCommand(0.2, 0.3 if k < 10 else -0.3))
        runs.append((np.stack(frames), sim.true_path, sim.estimated_path, sim.spot_history))
    assert np.array_equal(runs[0][0], runs[1][0])
    assert np.array_equal(runs[0][1], runs[1][1]) and np.array_equal(runs[0][2], runs[1][2])
    assert runs[0][3] == runs[1][3]
    assert np.array_equal(runs[0][1], runs[2][1])  # the true path only depends on commands
    assert not np.array_equal(runs[0][2], runs[2][2])
    assert not np.array_equal(runs[0][0], runs[2][0])


def test_clock_paths_and_buttons() -> None:
    profile = replace(PersonProfile.expert(), uses_buttons=True)
    sim = Simulation(SCENE, profile, seed=0, start_index=0, frame_rate_hz=10.0)
    for _ in range(25):
        sim.drive(VelocityCommand())
    assert sim.clock_s == pytest.approx(2.5)
    assert sim.true_path.shape == (26, 3) and sim.true_path[-1, 0] == pytest.approx(2.5)
    assert len(sim.spot_history) == 26
    sim.show_state(TeachingState.START, STATE_LED[TeachingState.START])
    sim.beep(Beep.COMMIT)
    assert sim.states[-1][1] is TeachingState.START and sim.beeps == [(2.5, Beep.COMMIT)]
    assert list(sim.button_events()) in ([], [Event.NEXT])
    assert list(sim.button_events()) == []


def test_a_whole_run_with_buttons_teaches_every_border() -> None:
    scenario = load_scenario("lab-05")
    profile = replace(PersonProfile.expert(), uses_buttons=True)
    sim = Simulation(scenario, profile, seed=1, start_index=2)
    state = TeachingState.START
    sim.show_state(state, STATE_LED[state])
    changes = []
    while not sim.done:
        for event in sim.button_events():
            assert event is Event.NEXT
            state = NEXT_STATE[state]
            sim.show_state(state, STATE_LED[state])
            changes.append(state)
        sim.drive(_chase(sim, state))
    assert not sim.timed_out and sim.collisions == 0
    assert changes == [TeachingState.RECORD, TeachingState.KEEP_OFF, TeachingState.START] * 2
    # the robot went round each polygon: every vertex lies near its path
    path = LineString(sim.true_path[:, 1:])
    for border in scenario.ground_truth:
        for x, y in border.points:
            assert path.distance(Point(x, y)) < 0.3, (border.name, x, y)
    assert sim.clock_s < 200.0


def test_time_limit_and_bad_rate() -> None:
    sim = Simulation(SCENE, seed=0, max_duration_s=1.0)
    while not sim.done:
        sim.drive(VelocityCommand())
    assert sim.timed_out and sim.clock_s == pytest.approx(1.0, abs=0.07)
    with pytest.raises(ConfigError):
        Simulation(SCENE, frame_rate_hz=0.0)


def test_renderers_from_one_template_render_as_new_ones_even_side_by_side() -> None:
    world = world_for(SCENE)
    a, b = renderer_for(world), renderer_for(world)
    assert a is not b and a._rays is b._rays  # the tables are made once
    assert world_for(SCENE) is world and Simulation(SCENE).renderer._rays is a._rays
    camera = CameraConfig(exposure=1.1)
    assert renderer_for(world, camera)._rays is not a._rays
    assert renderer_for(world, camera).config is camera
    fresh = RgbdRenderer(world)
    rngs = [np.random.default_rng(7) for _ in range(3)]
    start = SCENE.start_poses[0]
    for k in range(6):
        # b stands still (its scene is reused) while a turns: each keeps its own last scene
        pose_a = Pose2D(start.x + 0.02 * k, start.y, 0.3 * k)
        pose_b = Pose2D(start.x, start.y, 0.5)
        spot = (start.x + 1.0, start.y + 0.1)
        got_a, got_b = a.render(pose_a, spot, rngs[0]), b.render(pose_b, spot, rngs[1])
        want_a = fresh.render(pose_a, spot, rngs[2])
        assert np.array_equal(got_a[0], want_a[0]) and np.array_equal(got_a[1], want_a[1])
        if k == 0:
            first_b = (got_b[0].copy(), got_b[1].copy())
    assert b.scene_reuses == 5 and a.scene_reuses == 0
    assert renderer_for(world).scene_reuses == 0
    rng = np.random.default_rng(7)
    again = RgbdRenderer(world).render(Pose2D(start.x, start.y, 0.5), spot, rng)
    assert np.array_equal(again[0], first_b[0]) and np.array_equal(again[1], first_b[1])
