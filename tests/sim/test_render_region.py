"""Region rendering: a rectangle of a frame, then the rest, equals the whole frame to the bit.

- :func:`~virtual_borders.sim.render.region.subtract` covers exactly the pixels asked for and
  not done, with disjoint rectangles;
- ``RgbdRenderer.begin`` + ``RegionFrame.ensure`` renders the rectangle (and the windows of
  the spot and the LEDs) equal to ``render``'s pixels, leaves the rest untouched, and
  ``complete`` gives ``render``'s frame; over scenarios, poses, rectangles at and beyond the
  image's edges, rectangles cutting the spot's and an LED's window, the scene reused for a
  standing robot (partly rendered by the frame before), a frame completed after another
  frame was rendered, and the warped floor;
- the random draws are ``render``'s (the streams after a frame are the same).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import numpy.typing as npt
import pytest

from tests.sim.helpers import room
from virtual_borders.frames import Pose2D
from virtual_borders.sim import load_scenario
from virtual_borders.sim.render import CameraConfig, FloorSampling, RgbdRenderer
from virtual_borders.sim.render.region import Rect, RegionFrame, area, subtract
from virtual_borders.sim.scenario import Distractor, Scenario
from virtual_borders.sim.world import World
from virtual_borders.teaching.protocols import PixelRect

H, W = 480, 640
POISON_BGR, POISON_DEPTH = 77, 4321  # what an unrendered pixel holds in these tests


def _mask(rects: list[Rect], h: int = 70, w: int = 80) -> npt.NDArray[np.bool_]:
    m = np.zeros((h, w), bool)
    for r in rects:
        m[max(r[0], 0) : max(r[1], 0), max(r[2], 0) : max(r[3], 0)] = True
    return m


def test_subtract_known_answer() -> None:
    assert subtract([(0, 10, 0, 10)], []) == [(0, 10, 0, 10)]
    assert subtract([(0, 10, 0, 10)], [(0, 10, 0, 10)]) == []
    out = subtract([(0, 10, 0, 10)], [(2, 5, 3, 6)])
    assert area(out) == 100 - 9
    assert out == [(0, 2, 0, 10), (2, 5, 0, 3), (2, 5, 6, 10), (5, 10, 0, 10)]


def test_subtract_covers_exactly_the_difference_with_disjoint_rects() -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        wanted = [_random_rect(rng) for _ in range(int(rng.integers(1, 4)))]
        done = [_random_rect(rng) for _ in range(int(rng.integers(0, 4)))]
        out = subtract(wanted, done)
        expected = _mask(wanted) & ~_mask(done)
        assert np.array_equal(_mask(out), expected)
        assert area(out) == int(expected.sum())  # disjoint: no pixel counted twice
        assert all(r[0] < r[1] and r[2] < r[3] for r in out)


def _random_rect(rng: np.random.Generator) -> Rect:
    v, u = int(rng.integers(0, 40)), int(rng.integers(0, 50))
    return (v, v + int(rng.integers(1, 20)), u, u + int(rng.integers(1, 25)))


def _led_room() -> Scenario:
    leds = (Distractor("standby_led", (2.0, 1.5), 0.01, 0.1),)
    return replace(room(appearance="wood"), distractors=leds)


def _renderers(
    scene: Scenario, floor: FloorSampling = FloorSampling.EXACT
) -> tuple[RgbdRenderer, RgbdRenderer]:
    """A renderer of whole frames and one of regions (poisoned where unrendered)."""
    world = World(scene)
    config = CameraConfig(floor_sampling=floor)
    full, region = RgbdRenderer(world, config), RgbdRenderer(world, config)
    region.unrendered = (
        np.full((H, W, 3), POISON_BGR, np.uint8),
        np.full((H, W), POISON_DEPTH, np.uint16),
    )
    return full, region


def _walk(scene: Scenario, n: int) -> list[Pose2D]:
    """The first start pose turning and moving, with two standing frames (scene reuse)."""
    s = scene.start_poses[0]
    poses = [
        Pose2D(s.x + 0.03 * k * math.cos(s.yaw), s.y + 0.03 * k * math.sin(s.yaw), s.yaw + 0.2 * k)
        for k in range(n)
    ]
    poses[2] = poses[1]
    poses[5] = poses[4] = poses[3]
    return poses


def _spot_pixel(renderer: RgbdRenderer, pose: Pose2D, spot: tuple[float, float]) -> Rect | None:
    p = renderer.project_floor_point(pose, spot)
    if p is None or not (0 <= p[0] < W and 0 <= p[1] < H):
        return None
    u, v = round(p[0]), round(p[1])
    return (v, v + 1, u, u + 1)


def _rects(rng: np.random.Generator, spot_px: Rect | None) -> list[PixelRect]:
    """Rectangles: the corners and edges (partly outside), random ones, and one whose edge
    cuts through the spot's pixel (the spot half inside)."""
    out = [
        PixelRect(-30, 60, -30, 60),
        PixelRect(H - 60, H + 30, W - 60, W + 30),
        PixelRect(0, H, W - 5, W + 100),
        PixelRect(-5, 3, 0, W),
    ]
    for _ in range(2):  # (one may lie wholly outside)
        v, u = int(rng.integers(-100, H)), int(rng.integers(-100, W))
        size = int(rng.integers(1, 200))
        out.append(PixelRect(v, v + size, u, u + size))
    if spot_px is not None:
        v, u = spot_px[0], spot_px[2]
        out += [PixelRect(v - 90, v + 1, u - 40, u + 40), PixelRect(v - 40, v + 40, u, u + 90)]
    return out


def _check_region(
    frame: RegionFrame, full: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]], rect: PixelRect
) -> None:
    bgr, depth = full
    frame.ensure(rect)
    v0, u0 = min(max(rect.v_lo, 0), H), min(max(rect.u_lo, 0), W)
    v1, u1 = max(min(rect.v_hi, H), v0), max(min(rect.u_hi, W), u0)
    assert np.array_equal(frame.bgr[v0:v1, u0:u1], bgr[v0:v1, u0:u1])
    assert np.array_equal(frame.depth[v0:v1, u0:u1], depth[v0:v1, u0:u1])
    done = _mask(frame.done, H, W)
    assert bool(done[v0:v1, u0:u1].all())
    assert frame.rendered_px == int(done.sum())  # disjoint rectangles
    assert bool((frame.depth[~done] == POISON_DEPTH).all())  # the rest untouched
    assert bool((frame.bgr[~done] == POISON_BGR).all())


@pytest.mark.parametrize("name", ["lab-01", "lab-10", "house", "led-room"])
def test_regions_then_completion_equal_the_whole_frame(name: str) -> None:
    scene = _led_room() if name == "led-room" else load_scenario(name)
    full, region = _renderers(scene)
    rng_full, rng_region = np.random.default_rng(3), np.random.default_rng(3)
    pick = np.random.default_rng(len(name))
    partial = 0
    for k, pose in enumerate(_walk(scene, 7)):
        spot = None if k == 6 else (pose.x + math.cos(pose.yaw), pose.y + math.sin(pose.yaw))
        spot_px = None if spot is None else _spot_pixel(full, pose, spot)
        for j, rect in enumerate(_rects(pick, spot_px)):
            if j:  # the same frame again: the same draws
                rng_full, rng_region = np.random.default_rng(k), np.random.default_rng(k)
            whole = full.render(pose, spot, rng_full)
            frame = region.begin(pose, spot, rng_region)
            _check_region(frame, whole, rect)
            partial += frame.rendered_px < H * W
            frame.complete()
            assert frame.is_complete
            assert np.array_equal(frame.bgr, whole[0]) and np.array_equal(frame.depth, whole[1])
            assert rng_full.integers(1 << 30) == rng_region.integers(1 << 30)  # same streams
    assert partial > 20
    assert region.scene_reuses == full.scene_reuses > 0


def test_the_spot_and_an_led_half_inside_the_rectangle() -> None:
    scene = _led_room()
    full, region = _renderers(scene)
    pose = Pose2D(0.5, 1.5, 0.0)
    led = full.project_floor_point(pose, (2.0, 1.5), 0.1)
    assert led is not None
    lu, lv = round(led[0]), round(led[1])
    for spot in ((1.5, 1.5), (2.5, 1.2), (1.9, 1.55)):
        spot_px = _spot_pixel(full, pose, spot)
        assert spot_px is not None
        sv, su = spot_px[0], spot_px[2]
        for rect in (
            PixelRect(sv - 50, sv, su - 50, su + 50),  # the spot's upper half
            PixelRect(sv, sv + 50, su, su + 50),  # a quarter
            PixelRect(lv - 2, lv + 2, lu - 30, lu),  # through the LED
        ):
            whole = full.render(pose, spot, np.random.default_rng(1))
            frame = region.begin(pose, spot, np.random.default_rng(1))
            _check_region(frame, whole, rect)
            assert frame.rendered_px < H * W // 4
            frame.complete()
            assert np.array_equal(frame.bgr, whole[0]) and np.array_equal(frame.depth, whole[1])


def test_a_frame_completed_after_the_next_frame_was_rendered() -> None:
    scene = load_scenario("lab-01")
    full, region = _renderers(scene)
    a, b = _walk(scene, 7)[0], _walk(scene, 7)[6]
    spot = (a.x + 1.0, a.y)
    first = region.begin(a, spot, np.random.default_rng(0))
    first.ensure(PixelRect(100, 260, 200, 360))
    second = region.begin(b, spot, np.random.default_rng(1))
    second.ensure(PixelRect(0, 50, 0, 50))
    first.complete()  # the scene cache holds b's pose now: a's is made again
    second.complete()
    for frame, pose, seed in ((first, a, 0), (second, b, 1)):
        bgr, depth = full.render(pose, spot, np.random.default_rng(seed))
        assert np.array_equal(frame.bgr, bgr) and np.array_equal(frame.depth, depth)


def test_the_warped_floor_renders_its_scene_whole() -> None:
    scene = load_scenario("lab-01")
    full, region = _renderers(scene, FloorSampling.WARP)
    for k, pose in enumerate(_walk(scene, 6)[2:]):
        spot = (pose.x + 1.0, pose.y)
        whole = full.render(pose, spot, np.random.default_rng(k))
        frame = region.begin(pose, spot, np.random.default_rng(k))
        _check_region(frame, whole, PixelRect(200, 360, 100, 260))
        frame.complete()
        assert np.array_equal(frame.bgr, whole[0]) and np.array_equal(frame.depth, whole[1])
