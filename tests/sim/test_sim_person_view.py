"""What the simulated person knows of the robot's view and of the room (person/view.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.sim.helpers import room
from virtual_borders.detection import LaserSpotDetector, locate_spot
from virtual_borders.frames import Pose2D
from virtual_borders.sim.person.view import Floor, RobotView, polar
from virtual_borders.sim.renderer import RgbdRenderer
from virtual_borders.sim.scenario import Lighting, Scenario, SunPatch
from virtual_borders.sim.world import World
from virtual_borders.teaching import TeachingConfig

VIEW = RobotView()
SQUARE = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])


def _sunny() -> Scenario:
    """The test room with a bright sun patch (gain 1.8) on the square x, y in 1..2 m."""
    return replace(room(), lighting=Lighting(0.9, (SunPatch(SQUARE, 1.8),)))


def _detected(scenario: Scenario, pose: Pose2D, xy: tuple[float, float], frames: int = 3) -> int:
    """In how many of ``frames`` rendered frames the detector finds the dot at ``xy``."""
    renderer = RgbdRenderer(World(scenario))
    detector = LaserSpotDetector(TeachingConfig().detector)
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(frames):
        bgr, depth = renderer.render(pose, xy, rng)
        found = detector.detect(bgr, depth, renderer.info)
        if found is None:
            continue
        where = locate_spot(found, depth, renderer.info, renderer.mount, pose)
        hits += int(where is not None and math.dist(where.map[:2], xy) < 0.05)
    return hits


def test_every_dot_in_the_learnt_view_is_detected_on_open_floor() -> None:
    # the view a trained user knows is no wider than what the camera and detector see
    pose = Pose2D(1.6, 1.5, 0.0)
    for reach in (VIEW.min_reach_m, VIEW.near_reach_m, 1.0, VIEW.max_reach_m):
        half = VIEW.half_angle_rad(reach)
        for bearing in (-half, 0.0, half):
            assert VIEW.contains(reach, bearing)
            xy = polar(pose, bearing, reach)
            assert _detected(room(), pose, xy) == 3, (reach, bearing)


def test_the_view_is_wider_close_in_and_ends_at_its_reach() -> None:
    assert VIEW.contains(0.5, 0.55) and not VIEW.contains(1.0, 0.55)
    assert not VIEW.contains(0.4, 0.0) and not VIEW.contains(1.7, 0.0)


def test_sunlit_floor_washes_the_dot_out_and_the_person_keeps_it_outside() -> None:
    scenario = _sunny()
    pose = Pose2D(1.5, 0.2, math.pi / 2)
    assert _detected(scenario, pose, (1.5, 1.3)) == 0  # in the sun: the robot never sees it
    assert _detected(scenario, pose, (1.5, 0.85)) == 3  # 15 cm outside: it does
    floor = Floor(scenario, sun_margin_m=0.08)
    inside, margin, outside = floor.sunlit([[1.5, 1.5], [1.5, 0.95], [1.5, 0.9]])
    assert inside and margin and not outside
    assert floor.out_of_sun((1.5, 1.1)) == pytest.approx((1.5, 0.91))
    assert floor.out_of_sun((1.9, 1.5)) == pytest.approx((2.09, 1.5))
    assert floor.out_of_sun((0.5, 0.5)) == (0.5, 0.5)  # already out of the sun
    assert not floor.sees(pose, (1.5, 1.3)) and floor.sees(pose, (1.5, 0.85))


def test_the_robot_sees_no_dot_on_or_behind_a_wall_or_too_near() -> None:
    floor = Floor(room())
    pose = Pose2D(3.5, 1.5, 0.0)  # 0.5 m from the right wall (x = 4)
    assert floor.clearance_at(3.5, 1.5) == pytest.approx(0.5, abs=0.02)
    assert floor.clearance_at(4.1, 1.5) == 0.0
    assert not floor.sees(pose, (4.2, 1.5))  # behind the wall
    assert not floor.sees(pose, (3.8, 1.5))  # 0.3 m: under the camera
    assert floor.sees(pose, (3.96, 1.5))  # 0.46 m, 4 cm from the wall
    assert floor.along_ray(pose, 0.0, 1.5) == pytest.approx((3.95, 1.5))


def _clear_line_by_arrays(floor: Floor, a: tuple[float, float], b: tuple[float, float]) -> bool:
    """``Floor.clear_line`` as it was written with arrays (np.linspace, ``clearance``)."""
    n = max(int(math.dist(a, b) / floor.tuning.line_step_m), 1)
    f = np.linspace(0.0, 1.0, n + 1)[:, None]
    pts = np.asarray(a) + f * (np.asarray(b) - np.asarray(a))
    return bool(np.all(floor.clearance(pts) > 0.0))


@pytest.mark.parametrize("name", ["lab-01", "lab-10", "house"])
def test_the_scalar_sight_line_is_the_array_one(name: str) -> None:
    from virtual_borders.sim.scenario import load_scenario

    scenario = load_scenario(name)
    floor = Floor(scenario)
    grid = scenario.prior
    rng = np.random.default_rng(11)
    lo = np.array([grid.origin.x, grid.origin.y]) - 0.2
    hi = lo + np.array([grid.width, grid.height]) * grid.resolution + 0.4
    outcomes = set()
    for _ in range(400):
        a = rng.uniform(lo, hi)
        b = a + rng.normal(0.0, 1.0, 2) if rng.random() < 0.8 else a  # some of no length
        pa, pb = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
        want = _clear_line_by_arrays(floor, pa, pb)
        assert floor.clear_line(pa, pb) is want
        outcomes.add(want)
    assert outcomes == {True, False}
    assert floor.clear_line((1.0, 1.0), (1.0, 1.0)) is _clear_line_by_arrays(floor, (1, 1), (1, 1))


def test_the_scalar_sun_test_is_the_array_one() -> None:
    from virtual_borders.sim.scenario import load_scenario

    scenario = load_scenario("lab-10")
    floor = Floor(scenario, sun_margin_m=0.08)
    (patch,) = scenario.lighting.sun_patches
    lo, hi = patch.polygon.min(axis=0) - 0.3, patch.polygon.max(axis=0) + 0.3
    rng = np.random.default_rng(2)
    pts = rng.uniform(lo, hi, (3000, 2))
    # points on the patch's corners and edges, and just off them by the margin
    corners = np.asarray(patch.polygon, dtype=np.float64)
    mids = (corners + np.roll(corners, -1, axis=0)) / 2
    off = np.array([0.08, 0.0])
    pts = np.concatenate([pts, corners, mids, mids + off, mids - off[::-1]])
    want = floor.sunlit(pts)
    got = [floor.sunlit_at(float(x), float(y)) for x, y in pts]
    assert got == want.tolist() and 0 < want.sum() < len(pts)
    assert floor.sunlit_at(math.nan, 1.0) is bool(floor.sunlit([[math.nan, 1.0]])[0]) is False
    for x, y in pts[:200]:
        assert floor.usable_at((x, y)) is bool(floor.usable([[x, y]])[0])
