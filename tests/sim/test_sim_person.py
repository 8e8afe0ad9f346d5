"""The simulated person: blink codes, buttons, repeats, mistakes, aiming, profiles."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.borders.model import BorderKind
from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.runs import RunSpec, teach
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import BlinkCodeConfig, Event, blink_schedule
from virtual_borders.interaction.feedback import TeachingState
from virtual_borders.sim.person import PersonPhase, PersonProfile, SimulatedPerson
from virtual_borders.sim.person.view import RobotView, relative
from virtual_borders.sim.scenario import GroundTruthBorder, Scenario

SCENE = room()
START = Pose2D(1.0, 1.0, 0.0)  # the square's first vertex
STEADY = replace(PersonProfile.expert(), tremor_rad=0.0)
VIEW = RobotView()


def _runs(samples: list[tuple[float, bool]]) -> list[tuple[bool, float, float]]:
    """(on?, start s, duration s) of each run of equal pointer states."""
    runs: list[tuple[bool, float, float]] = []
    start_t, state = samples[0][0], samples[0][1]
    for t, on in samples[1:]:
        if on != state:
            runs.append((state, start_t, t - start_t))
            start_t, state = t, on
    runs.append((state, start_t, samples[-1][0] - start_t))
    return runs


def _watch(
    person: SimulatedPerson,
    seconds: float,
    pose: Pose2D = START,
    state: TeachingState = TeachingState.START,
    dt: float = 0.01,
) -> list[tuple[float, bool]]:
    out = []
    for k in range(round(seconds / dt) + 1):
        t = k * dt
        out.append((t, person.update(t, pose, state).spot_xy is not None))
    return out


def test_next_code_matches_blink_schedule_and_is_repeated_when_not_understood() -> None:
    cfg = BlinkCodeConfig()
    person = SimulatedPerson(SCENE, STEADY, np.random.default_rng(0))
    runs = _runs(_watch(person, 8.0))
    offs = [r for r in runs if not r[0]]
    nominal = blink_schedule(Event.NEXT, cfg)
    expected_off = [d for on, d in nominal if not on]
    expected_gap = [d for on, d in nominal[:-1] if on]
    assert [d for _, _, d in offs[:2]] == pytest.approx(expected_off, abs=0.011)
    first, second = offs[0], offs[1]
    gap = second[1] - (first[1] + first[2])
    assert [gap] == pytest.approx(expected_gap, abs=0.011)
    # the spot was on long enough before the first pulse
    lead = next(r for r in runs if r[0] and r[1] + r[2] == pytest.approx(first[1]))
    assert lead[2] >= cfg.lead_in_s
    # the LED stayed blue: the code is made again after repeat_after_s
    assert len(offs) == 4
    end_of_code = second[1] + second[2] + nominal[-1][1]
    assert offs[2][1] - end_of_code == pytest.approx(
        STEADY.repeat_after_s + cfg.lead_in_s + 0.1, abs=0.02
    )
    assert [e for _, e, _ in person.codes] == [Event.NEXT, Event.NEXT]


def test_blink_jitter_stays_within_the_decoders_limits() -> None:
    cfg = BlinkCodeConfig()
    profile = replace(STEADY, blink_jitter_s=0.2)
    person = SimulatedPerson(SCENE, profile, np.random.default_rng(1))
    offs = [r for r in _runs(_watch(person, 30.0)) if not r[0]]
    assert len(offs) >= 8
    off_lengths_s = [d for _, _, d in offs]  # simulated seconds of each off-pulse
    assert min(off_lengths_s) > cfg.off_min_s and max(off_lengths_s) < cfg.off_max_s
    assert len({round(d, 2) for d in off_lengths_s}) > 2


def test_buttons_instead_of_codes_and_acting_on_the_led() -> None:
    profile = replace(STEADY, uses_buttons=True)
    person = SimulatedPerson(SCENE, profile, np.random.default_rng(0))
    pressed = []
    for k in range(300):
        t = k * 0.01
        action = person.update(t, START, TeachingState.START)
        pressed += [(t, e) for e in action.buttons]
        assert action.spot_xy is not None  # no blinking with buttons
    assert [e for _, e in pressed] == [Event.NEXT]
    assert person.phase.in_start
    for k in range(300, 400):
        person.update(k * 0.01, START, TeachingState.RECORD)
    assert person.phase is PersonPhase.RECORD  # after the reaction time


def test_an_early_start_is_undone_with_previous() -> None:
    profile = replace(STEADY, uses_buttons=True, early_next_rate=1.0)
    person = SimulatedPerson(SCENE, profile, np.random.default_rng(0))
    pose = Pose2D(0.2, 0.5, 0.0)  # about 0.94 m from the border's first point
    state = TeachingState.START
    events = []
    for k in range(800):
        action = person.update(k * 0.01, pose, state)
        for e in action.buttons:
            events.append(e)
            state = TeachingState.RECORD if e is Event.NEXT else TeachingState.START
    assert events == [Event.NEXT, Event.PREVIOUS]
    assert person.phase.in_start


def test_recording_aims_lead_ahead_and_does_not_let_the_robot_cut_corners() -> None:
    person = SimulatedPerson(SCENE, STEADY, np.random.default_rng(0))
    person.start_in(PersonPhase.RECORD)
    pose = Pose2D(1.3, 1.0, 0.0)  # on the first edge, 0.3 m along, 0.7 m before the corner
    spot = person.update(0.0, pose, TeachingState.RECORD).spot_xy
    assert spot is not None
    # straight on past the corner (2, 1), at least lead_m from the robot
    assert spot[1] == pytest.approx(1.0) and 2.2 < spot[0] < 2.45
    assert math.dist(spot, (1.3, 1.0)) >= STEADY.lead_m
    at_corner = Pose2D(1.95, 1.0, 0.0)
    spot = person.update(0.1, at_corner, TeachingState.RECORD).spot_xy
    assert spot is not None
    # the corner is reached, but the second edge is out of the camera's view: the spot goes
    # 0.4 rad to the left (the shorter way round), 0.7 m out, so that the robot turns nearly
    # on the spot
    assert spot == pytest.approx((1.95 + 0.7 * math.cos(0.4), 1.0 + 0.7 * math.sin(0.4)))
    turned = Pose2D(1.95, 1.0, math.pi / 2)
    spot = person.update(0.2, turned, TeachingState.RECORD).spot_xy
    assert spot is not None
    # facing up the second edge (x = 2): the spot is on it, lead_m away
    assert spot[0] == pytest.approx(2.0) and spot[1] > 1.8
    assert math.dist(spot, (1.95, 1.0)) >= STEADY.lead_m - 0.05


def test_tremor_scatters_the_spot_by_the_expected_amount() -> None:
    # the robot stands still: a person would try something else, but not in this test
    profile = replace(STEADY, tremor_rad=0.01, stuck_after_s=1e6)
    person = SimulatedPerson(SCENE, profile, np.random.default_rng(4))
    person.start_in(PersonPhase.RECORD)
    pose = Pose2D(1.3, 1.0, 0.0)
    spots = []
    for k in range(2000):
        a = person.update(k * 0.05, pose, TeachingState.RECORD)
        if a.spot_xy is not None and person.phase is PersonPhase.RECORD and person._code is None:
            spots.append(a.spot_xy)
    xy = np.array(spots)
    reach = math.hypot(profile.standoff_m, profile.hand_height_m)
    spread = float(np.std(xy[:, 0]))
    assert 0.4 * 0.01 * reach < spread < 1.6 * 0.01 * reach


def _turning_robot(
    person: SimulatedPerson, pose: Pose2D, seconds: float, dt: float = 0.1
) -> tuple[list[float], list[tuple[float, float]]]:
    """A robot that only turns towards the spot (Keep Off): its yaw (rad) and the spot's
    (distance m, bearing rad) from it at every step."""
    yaws, rel = [], []
    for k in range(round(seconds / dt)):
        spot = person.update(k * dt, pose, TeachingState.KEEP_OFF).spot_xy
        yaws.append(pose.yaw)
        if spot is None:
            continue
        d = math.dist(spot, (pose.x, pose.y))
        b = (math.atan2(spot[1] - pose.y, spot[0] - pose.x) - pose.yaw + math.pi) % (
            2 * math.pi
        ) - math.pi
        rel.append((d, b))
        pose = Pose2D(pose.x, pose.y, pose.yaw + max(-1.0, min(1.0, 1.5 * b)) * dt)
    return yaws, rel


def test_keep_off_sweeps_to_the_keep_off_point_within_the_robots_view() -> None:
    person = SimulatedPerson(SCENE, STEADY, np.random.default_rng(0))
    person.start_in(PersonPhase.KEEP_OFF)
    pose = Pose2D(1.0, 0.6, 0.0)
    first = person.update(0.0, pose, TeachingState.KEEP_OFF).spot_xy
    assert first is not None and first[1] == pytest.approx(0.6)  # starts in front of the robot
    _, rel = _turning_robot(person, pose, 6.0)
    assert person.held_spot is not None
    assert math.dist(person.held_spot, (1.5, 1.5)) < 0.02
    assert all(abs(b) <= 0.45 for _, b in rel) and min(d for d, _ in rel) >= 0.65


def test_keep_off_sweeps_the_way_round_that_has_floor() -> None:
    # by the bottom wall, facing it (yaw -1.0): the short way to the keep-off point (1.5, 1.5)
    # (clockwise) is through the wall, so the person sweeps counter-clockwise, on the floor
    person = SimulatedPerson(SCENE, STEADY, np.random.default_rng(0))
    person.start_in(PersonPhase.KEEP_OFF)
    yaws, rel = _turning_robot(person, Pose2D(2.6, 0.5, -1.0), 12.0)
    assert person.held_spot is not None
    assert math.dist(person.held_spot, (1.5, 1.5)) < 0.02
    assert any(abs(y) < 0.2 for y in yaws)  # turned counter-clockwise, past facing +x
    assert all(VIEW.contains(d, b) for d, b in rel)


def test_profiles() -> None:
    expert, novice = PersonProfile.expert(), PersonProfile.novice()
    assert novice.tremor_rad > expert.tremor_rad
    assert novice.miscount_rate > expert.miscount_rate == 0.0
    a = PersonProfile.sample(np.random.default_rng(5))
    b = PersonProfile.novice_population(np.random.default_rng(5))
    c = PersonProfile.sample(np.random.default_rng(6))
    assert a == b and a != c


@pytest.mark.parametrize(
    "kwargs",
    [{"lead_m": 0.0}, {"miscount_rate": 1.5}, {"tremor_rad": -0.1}, {"spot_loss_duration_s": 0.3}],
)
def test_bad_profiles(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        PersonProfile(**kwargs)  # type: ignore[arg-type]


def test_unknown_border_names() -> None:
    with pytest.raises(ConfigError, match="square"):
        SimulatedPerson(SCENE, borders=["triangle"])


def test_a_robot_that_ignores_the_spot_gets_another_one_in_its_view() -> None:
    # the robot never moves: every stuck_after_s the person tries a new spot, in the
    # camera's view, on the floor, and away from every spot the robot ignored before
    person = SimulatedPerson(SCENE, STEADY, np.random.default_rng(0))
    person.start_in(PersonPhase.RECORD)
    pose = Pose2D(1.3, 1.0, 0.0)
    shown: list[tuple[float, float]] = []
    for k in range(141):
        spot = person.update(k * 0.1, pose, TeachingState.RECORD).spot_xy
        assert spot is not None
        if not shown or spot != shown[-1]:
            shown.append(spot)
    assert shown[0] == pytest.approx((2.35, 1.0))  # lead_m past the corner, straight on
    assert len(shown) >= 4
    # the first new spot comes after stuck_after_s, nearer the robot, away from the first
    assert math.dist(shown[1], (1.3, 1.0)) <= 0.95 and math.dist(shown[1], shown[0]) >= 0.3
    for x, y in shown:
        assert VIEW.contains(*relative((x, y), pose))
        assert 0.05 <= x <= 3.95 and 0.05 <= y <= 2.95  # on the floor
    assert (
        person.phase is PersonPhase.RECORD and person._code is None
    )  # still trying, not giving up


def test_profiles_document_their_adaptation() -> None:
    assert PersonProfile.novice().stuck_after_s > PersonProfile.expert().stuck_after_s
    with pytest.raises(ConfigError):
        PersonProfile(code_retries=-1)
    with pytest.raises(ConfigError):
        PersonProfile(stuck_after_s=0.0)


def _bay_scene() -> Scenario:
    """The room with a separating curve cutting off its bottom-left corner (keep-off side:
    x + y < 0.9)."""
    bay = GroundTruthBorder(
        "bay", BorderKind.SEPARATING, np.array([[0.0, 0.9], [0.9, 0.0]]), (0.15, 0.15)
    )
    return replace(room(), ground_truth=(bay,))


def _still_robot(
    person: SimulatedPerson, pose: Pose2D, seconds: float, dt: float = 0.1
) -> list[tuple[float, float] | None]:
    """A robot in Keep Off that does not turn (a wall is in the way): every spot shown."""
    return [
        person.update(k * dt, pose, TeachingState.KEEP_OFF).spot_xy
        for k in range(round(seconds / dt))
    ]


def test_keep_off_settles_for_a_spot_on_the_keep_off_side_when_the_robot_stops_turning() -> None:
    # facing the bottom wall from (0.5, 0.5): the keep-off point (0.15, 0.15) is out of view
    # and the robot does not turn after the sweep; once it has stood still stuck_after_s the
    # person takes a spot it sees on the keep-off side, holds it keep_off_dwell_s and makes
    # next (facing the corner, the keep-off point would be in view 0.5 m ahead)
    person = SimulatedPerson(_bay_scene(), STEADY, np.random.default_rng(0))
    person.start_in(PersonPhase.KEEP_OFF)
    pose = Pose2D(0.5, 0.5, -1.75)
    _still_robot(person, pose, 8.0)
    assert [e for _, e, _ in person.codes] == [Event.NEXT]
    t_code = person.codes[0][0]
    assert STEADY.stuck_after_s + STEADY.keep_off_dwell_s <= t_code <= 7.0
    spot = person.held_spot
    assert spot is not None and spot[0] + spot[1] < 0.9  # on the keep-off side
    assert min(spot) > 0.0  # on the floor
    assert VIEW.contains(*relative(spot, pose))


def test_keep_off_gives_up_after_max_wait_when_the_keep_off_side_is_never_in_view() -> None:
    # the square's inside is behind the robot and it never turns: the person still makes
    # next, once, after max_wait_s, rather than sweeping for ever
    person = SimulatedPerson(SCENE, STEADY, np.random.default_rng(0))
    person.start_in(PersonPhase.KEEP_OFF)
    _still_robot(person, Pose2D(0.5, 0.5, -0.75 * math.pi), STEADY.max_wait_s + 4.0)
    assert [e for _, e, _ in person.codes] == [Event.NEXT]
    assert (
        STEADY.max_wait_s <= person.codes[0][0] <= STEADY.max_wait_s + STEADY.keep_off_dwell_s + 0.2
    )


def test_keep_off_dot_lies_well_inside_a_small_area_near_the_robot() -> None:
    # lab-10's square: the robot ends its recording on the border, the keep-off point is
    # nearer than the camera sees; the dot used to go 0.8 m out, past the small square's far
    # side (the keep-off side came out inverted). Now it is held at least 0.15 m inside.
    small = GroundTruthBorder(
        "small",
        BorderKind.POLYGON,
        np.array([[1.0, 1.0], [1.6, 1.0], [1.6, 1.45], [1.0, 1.45]]),
        (1.3, 1.22),
    )
    person = SimulatedPerson(
        replace(room(), ground_truth=(small,)), STEADY, np.random.default_rng(0)
    )
    person.start_in(PersonPhase.KEEP_OFF)
    _turning_robot(person, Pose2D(1.05, 1.0, 0.0), 6.0)
    assert [e for _, e, _ in person.codes] == [Event.NEXT]
    spot = person.held_spot
    assert spot is not None
    assert 1.15 <= spot[0] <= 1.45 and 1.15 <= spot[1] <= 1.30


def test_the_start_code_is_acknowledged_where_the_robot_faced_a_wall() -> None:
    # lab-06 from start 3 (evaluation run 3): the robot is led to the bay's start by the
    # left wall and ends up facing the wall; the person used to make ~50 codes on a dot
    # behind the wall, never acknowledged. Now the robot is turned onto the bay and the
    # first code is taken up within 35 s (simulated).
    run = teach(RunSpec("lab-06", seed=23824134, start_index=3, max_duration_s=35.0))
    first = run.session.transitions[0]
    assert first[0] <= 35.0
    assert (first[1].source, first[1].target) == (TeachingState.START, TeachingState.RECORD)
    assert len(run.simulation.person.codes) <= 2
