"""What a simulated person believes of the robot's view and stop distance, and how they learn."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.feedback import TeachingState
from virtual_borders.sim.person import PersonPhase, PersonProfile, SimulatedPerson
from virtual_borders.sim.person.belief import Beliefs
from virtual_borders.sim.person.view import Floor, RobotView, polar
from virtual_borders.sim.person.watch import Patience

SCENE = room()
TRUE = RobotView()


def test_each_lesson_moves_every_belief_the_learning_rate_towards_the_truth() -> None:
    beliefs = Beliefs(0.8, 0.4, 0.3, 0.25, true_view=TRUE, true_stop_m=0.6)
    assert beliefs.view.max_reach_m == pytest.approx(1.6 + 0.8)
    assert beliefs.view.far_half_angle_rad == pytest.approx(0.45 + 0.4)
    assert beliefs.view.near_half_angle_rad == pytest.approx(0.55 + 0.4)
    assert beliefs.view.min_reach_m == TRUE.min_reach_m
    assert beliefs.stop_distance_m == pytest.approx(0.3)
    for n in (1, 2, 3):
        beliefs.learn()
        keep = 0.75**n
        assert beliefs.lessons == n
        assert beliefs.view.max_reach_m == pytest.approx(1.6 + 0.8 * keep)
        assert beliefs.view.far_half_angle_rad == pytest.approx(0.45 + 0.4 * keep)
        assert beliefs.stop_distance_m == pytest.approx(0.6 - 0.3 * keep)


def test_the_experts_beliefs_are_the_truth_and_never_change() -> None:
    beliefs = PersonProfile.expert().beliefs()
    assert beliefs.knows_view
    assert beliefs.view is beliefs.true_view
    assert beliefs.view == TRUE
    assert beliefs.stop_distance_m == PersonProfile().tuning.watch.learnt_stop_distance_m
    beliefs.learn()
    assert beliefs.view is beliefs.true_view
    assert beliefs.stop_distance_m == 0.6
    person = SimulatedPerson(SCENE, PersonProfile.expert(), np.random.default_rng(0))
    assert person.floor.view is person.floor.true_view
    cards = RobotView(max_reach_m=1.2, far_half_angle_rad=0.4)
    person.floor.true_view = cards  # the marker person's view: still known exactly
    assert person.floor.view is cards


def test_a_floor_plans_in_the_believed_view_and_a_new_true_view_keeps_the_excess() -> None:
    beliefs = Beliefs(0.6, 0.3, 0.0, 0.5, true_view=TRUE, true_stop_m=0.6)
    floor = Floor(SCENE, beliefs=beliefs)
    robot = Pose2D(0.5, 1.5, 0.0)
    far = polar(robot, 0.0, 2.0)  # beyond the true 1.6 m, within the believed 2.2 m
    wide = polar(robot, 0.65, 1.0)  # beyond the true 0.45 rad, within the believed 0.75
    assert not TRUE.contains(2.0, 0.0) and not TRUE.contains(1.0, 0.65)
    assert floor.sees(robot, far) and floor.sees(robot, wide)
    assert floor.true_view is TRUE
    cards = RobotView(max_reach_m=1.2, far_half_angle_rad=0.4)
    floor.true_view = cards
    assert floor.view.max_reach_m == pytest.approx(1.8)
    assert floor.view.far_half_angle_rad == pytest.approx(0.7)


def test_a_dot_the_robot_ignores_is_one_lesson() -> None:
    profile = replace(PersonProfile.novice(), believed_stop_short_m=0.4, learning_rate=0.5)
    patience = Patience(profile)
    robot = Pose2D(0.0, 0.0, 0.0)
    dot = (0.7, 0.0)  # the robot rightly stays (0.6 m stop), the person expects it to drive
    patience.update(1.0, robot, dot, shown=dot, still_since_s=0.0, turn_only=False)
    assert patience.beliefs.lessons == 0
    patience.update(
        profile.stuck_after_s + 0.1, robot, dot, shown=dot, still_since_s=0.0, turn_only=False
    )
    assert patience.ignored == 1
    assert patience.beliefs.lessons == 1
    assert patience.beliefs.stop_distance_m == pytest.approx(0.6 - 0.2)


def test_a_novice_who_believes_the_robot_stops_nearer_leads_it_by_less() -> None:
    profile = replace(PersonProfile.novice(), believed_stop_short_m=0.3)
    person = SimulatedPerson(SCENE, profile, np.random.default_rng(0))
    assert person.guide.lead_m == pytest.approx(profile.lead_m - 0.3)
    expert = SimulatedPerson(SCENE, PersonProfile.expert(), np.random.default_rng(0))
    assert expert.guide.lead_m == PersonProfile.expert().lead_m


def test_a_hesitation_never_extends_itself() -> None:
    # a hesitation starts almost every frame: each still ends duration_s after it began
    profile = replace(PersonProfile.expert(), hesitation_rate_hz=50.0, hesitation_duration_s=2.0)
    person = SimulatedPerson(SCENE, profile, np.random.default_rng(3))
    person.start_in(PersonPhase.RECORD)
    starts: list[float] = []
    robot = Pose2D(1.0, 1.0, 0.0)
    for k in range(1000):
        t = 0.05 * k
        person.update(t, robot, TeachingState.RECORD)
        hold = person.guide.hold_until_s
        if hold is not None and math.isfinite(hold):
            assert hold - t <= profile.hesitation_duration_s + 1e-9
            if not starts or hold != starts[-1]:
                starts.append(hold)
    assert len(starts) >= 10
    # consecutive holds are a whole duration apart: none began inside another
    gaps = np.diff(starts)
    assert float(gaps.min()) >= profile.hesitation_duration_s - 1e-9


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"believed_stop_short_m": 0.6}, "believed_stop_short_m"),
        ({"believed_reach_excess_m": -0.1}, "belief excesses"),
        ({"believed_angle_excess_rad": 2.0}, "pi/2"),
        ({"learning_rate": 1.2}, "learning rates"),
    ],
)
def test_bad_beliefs_are_refused(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        PersonProfile(**kwargs)  # type: ignore[arg-type]
