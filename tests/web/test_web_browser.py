"""The page in headless Chromium at phone width: see, draw, rename, move, delete, undo, redo,
conflicts between two pages, and the live teaching view.

Runs against a real uvicorn server (tests/web/browser.py) over the AWS small-house map.
Screenshots (390 x 844 CSS px, 2x) go to ``artifacts/web/``; with ``VBORDERS_UPDATE_DOCS=1``
the README's ones are copied to ``docs/web-*.png``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import pytest

from tests.web.browser import (
    CHROMIUM,
    CHROMIUM_ARGS,
    HOUSE,
    PHONE,
    TIMEOUT_MS,
    chromium_or_skip,
    house_borders,
    screenshot,
    serve,
    tap_map,
)
from virtual_borders.borders import Border, BorderKind, BorderLayer, save_borders, save_path_csv
from virtual_borders.cli import main
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.feedback import STATE_LED, TeachingState
from virtual_borders.maps.io import load_map
from virtual_borders.store import read_store, store_path_for
from virtual_borders.web import CameraView, LiveUpdate, WebConfig

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

pytestmark = pytest.mark.browser

#: The page must follow a change made elsewhere within this time (the issue: two seconds).
FOLLOW_MS = 2000


@contextmanager
def browser() -> Iterator[Browser]:
    chromium_or_skip()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def phone_page(b: Browser, url: str, errors: list[str]) -> Page:
    page = b.new_page(viewport=PHONE, device_scale_factor=2, has_touch=True)
    page.set_default_timeout(TIMEOUT_MS)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(url)
    return page


def store_ids(borders: Path) -> list[str]:
    return [b.id for b in read_store(store_path_for(borders)).borders]


def test_page_shows_borders_and_deletes_with_confirmation_undo_redo(tmp_path: Path) -> None:
    from playwright.sync_api import expect

    with serve(tmp_path, house_borders()) as srv, browser() as b:
        errors: list[str] = []
        page = phone_page(b, srv.url, errors)
        expect(page.locator("#areas path.area")).to_have_count(2)
        expect(page.locator("#list li.item")).to_have_count(2)
        expect(page.locator("#count")).to_have_text("(2)")
        expect(page.locator("#status")).to_contain_text("Live")
        screenshot(page, "page-two-borders.png", "web-page.png")
        # Keyboard and screen-reader basics: controls are buttons with names, fields have labels.
        unnamed = page.evaluate(
            """() => [...document.querySelectorAll('button')]
                .filter((b) => !(b.getAttribute('aria-label') || b.textContent.trim()))
                .length"""
        )
        unlabelled = page.evaluate(
            """() => [...document.querySelectorAll('input:not([hidden]), textarea')]
                .filter((i) => i.labels.length === 0).map((i) => i.id)"""
        )
        assert (unnamed, unlabelled) == (0, [])
        assert page.locator("[onclick], div[role=button], span[role=button]").count() == 0

        page.locator("#labels circle[data-id='7be04c15']").tap()
        expect(page.locator("#info")).to_contain_text("Dividing line")
        expect(page.locator("#edit-card")).to_be_visible()

        # Delete asks first: Cancel keeps the border.
        page.get_by_role("button", name="Delete border a1f3c2d9").click()
        dialog = page.locator("#confirm")
        expect(dialog).to_be_visible()
        expect(dialog).to_contain_text("a1f3c2d9")
        screenshot(page, "page-confirm-delete.png", "web-confirm-delete.png", full_page=False)
        dialog.get_by_role("button", name="Cancel").click()
        expect(dialog).to_be_hidden()
        assert store_ids(srv.borders) == ["a1f3c2d9", "7be04c15"]
        page.get_by_role("button", name="Delete border a1f3c2d9").click()
        dialog.get_by_role("button", name="Delete").click()
        expect(page.locator("#list li.item")).to_have_count(1)
        expect(page.locator("#toast")).to_contain_text("Deleted border a1f3c2d9")
        assert store_ids(srv.borders) == ["7be04c15"]

        # Undo brings the removed border back at its place; redo removes it again.
        page.get_by_role("button", name="Undo", exact=True).click()
        expect(page.locator("#list li.item")).to_have_count(2)
        expect(page.locator("#list li.item").first).to_have_attribute("data-id", "a1f3c2d9")
        assert store_ids(srv.borders) == ["a1f3c2d9", "7be04c15"]
        page.get_by_role("button", name="Redo", exact=True).click()
        expect(page.locator("#list li.item")).to_have_count(1)
        assert store_ids(srv.borders) == ["7be04c15"]

        # The robot's view: the posterior picture replaces the prior one.
        prior_href = page.locator("#map-image").get_attribute("href") or ""
        page.get_by_role("button", name="Robot's view").click()
        expect(page.locator("#map-image")).not_to_have_attribute("href", prior_href)
        page.get_by_role("button", name="Map", exact=True).click()

        # A change made elsewhere (the file edited outside: imported) shows up.
        save_borders(srv.borders, house_borders(), prior=load_map(HOUSE))
        expect(page.locator("#list li.item")).to_have_count(2, timeout=FOLLOW_MS + 500)
        assert errors == []


def _teach_cli(
    tmp_path: Path,
    name: str,
    *,
    points: list[list[float]],
    keep_off: list[float],
    closed: bool,
    borders: Path | None = None,
) -> npt.NDArray[np.int8]:
    """The keep-out mask cells ``vborders teach`` makes of the same points."""
    path = np.array(points + (points[:1] if closed else []), dtype=np.float64)
    csv = tmp_path / f"{name}.csv"
    save_path_csv(csv, np.column_stack([np.arange(len(path)), path, np.zeros(len(path))]))
    out = tmp_path / f"{name}-cli"
    extra = ["--borders", str(borders)] if borders is not None else []
    args = [
        "teach",
        "--map",
        str(HOUSE),
        "--path",
        str(csv),
        "--keep-off",
        str(keep_off[0]),
        str(keep_off[1]),
        "--out",
        str(out),
        *extra,
    ]
    assert main(args) == 0
    return load_map(out / "keepout.yaml").cells


def test_draw_an_area_and_a_line_with_preview_warning_and_save(tmp_path: Path) -> None:
    from playwright.sync_api import expect

    with serve(tmp_path, []) as srv, browser() as b:
        errors: list[str] = []
        page = phone_page(b, srv.url, errors)
        expect(page.locator("#empty")).to_be_visible()
        page.locator("#map").scroll_into_view_if_needed()

        # A closed area by four finger taps, then a tap inside it.
        page.get_by_role("button", name="Draw area").click()
        expect(page.locator("#kb-help")).to_be_hidden()  # a pointer started it
        for x, y in [(-8.2, -2.8), (-5.5, -2.8), (-5.5, -5.25), (-8.2, -5.25)]:
            tap_map(page, x, y, touch=True)
        expect(page.locator("#sketch circle.sketch-point")).to_have_count(4)
        page.get_by_role("button", name="Done").click()
        expect(page.locator("#draw-hint")).to_contain_text("side the robot must keep off")
        tap_map(page, -7.725, -4.775)
        expect(page.locator("#preview-facts")).to_contain_text("Keeps off")
        expect(page.locator("#preview path.preview-area")).to_have_count(1)
        expect(page.locator("#preview-warning")).to_be_hidden()
        page.get_by_label("Name").first.fill("Dining table")
        page.get_by_role("button", name="Save border").click()
        expect(page.locator("#list li.item")).to_have_count(1)
        expect(page.locator("#list .name")).to_have_text("Dining table")

        snap = read_store(store_path_for(srv.borders))
        (area,) = snap.borders
        assert (area.kind.value, area.name) == ("polygon", "Dining table")
        web_cells = load_map(srv.store.paths()["keepout"]).cells
        cli_cells = _teach_cli(
            tmp_path, "area", points=area.points.tolist(), keep_off=list(area.keep_off), closed=True
        )
        assert np.array_equal(web_cells, cli_cells)
        assert np.count_nonzero(web_cells) > 0

        # A dividing line by taps; the first side picked takes most of the house: warning.
        page.get_by_role("button", name="Draw line").click()
        tap_map(page, -1.875, 2.875)
        tap_map(page, 4.275, 2.875)
        page.get_by_role("button", name="Done").click()
        tap_map(page, 1.0, 1.0)
        warning = page.locator("#preview-warning")
        expect(warning).to_be_visible()
        expect(warning).to_contain_text("of the map's free space")
        screenshot(page, "page-draw-warning.png", "web-draw-warning.png")
        tap_map(page, 1.0, 4.5)  # the other side: the top room, no warning
        expect(warning).to_be_hidden()
        expect(page.locator("#preview-facts")).to_have_text(
            re.compile(r"Keeps off [0-9.]+\u00a0m², [0-9]+\u00a0% of the free space\.")
        )
        page.get_by_role("button", name="Save border").click()
        expect(page.locator("#list li.item")).to_have_count(2)

        snap = read_store(store_path_for(srv.borders))
        line = snap.borders[1]
        assert line.kind.value == "separating" and line.keep_off[1] > 4.0
        (_, line_result) = BorderLayer(load_map(HOUSE), snap.borders).results
        assert line_result.free_share < 0.25  # why it got no warning
        first = tmp_path / "first.geojson"
        save_borders(first, [area], prior=load_map(HOUSE))
        cli_cells = _teach_cli(
            tmp_path,
            "line",
            points=line.points.tolist(),
            keep_off=list(line.keep_off),
            closed=False,
            borders=first,
        )
        assert np.array_equal(load_map(srv.store.paths()["keepout"]).cells, cli_cells)
        screenshot(page, "page-drawn.png")
        assert errors == []


def test_a_line_by_a_drag_and_a_keep_off_point_on_it_is_refused(tmp_path: Path) -> None:
    from playwright.sync_api import expect

    with serve(tmp_path, []) as srv, browser() as b:
        errors: list[str] = []
        page = phone_page(b, srv.url, errors)
        page.locator("#map").scroll_into_view_if_needed()
        page.get_by_role("button", name="Draw line").click()
        from tests.web.browser import screen_xy

        x0, y0 = screen_xy(page, -1.875, 2.875)
        x1, y1 = screen_xy(page, 4.275, 2.875)
        page.mouse.move(x0, y0)
        page.mouse.down()
        for i in range(1, 21):
            page.mouse.move(x0 + (x1 - x0) * i / 20, y0 + (y1 - y0) * i / 20)
        page.mouse.up()
        expect(page.locator("#draw-hint")).to_contain_text("side the robot must keep off")
        assert page.locator("#sketch circle.sketch-point").count() >= 3
        tap_map(page, 1.0, 2.875)  # on the line itself
        expect(page.locator("#preview-error")).to_contain_text("on the border itself")
        expect(page.locator("#save-border")).to_be_disabled()
        tap_map(page, 1.0, 4.5)
        expect(page.locator("#save-border")).to_be_enabled()
        page.get_by_role("button", name="Save border").click()
        expect(page.locator("#list li.item")).to_have_count(1)
        assert len(read_store(store_path_for(srv.borders)).borders) == 1
        assert errors == []


def test_rename_and_move_a_point(tmp_path: Path) -> None:
    from playwright.sync_api import expect

    with serve(tmp_path, house_borders()) as srv, browser() as b:
        errors: list[str] = []
        page = phone_page(b, srv.url, errors)
        page.get_by_role("button", name="Edit border a1f3c2d9").click()
        page.locator("#edit-name").fill("Dining table")
        page.locator("#edit-note").fill("chairs stick out")
        page.get_by_role("button", name="Save name").click()
        expect(page.locator("#list .name").first).to_have_text("Dining table")
        expect(page.locator("#list .hint").first).to_have_text("chairs stick out")
        snap = read_store(store_path_for(srv.borders))
        assert (snap.borders[0].name, snap.borders[0].note) == ("Dining table", "chairs stick out")
        screenshot(page, "page-edit.png", "web-edit.png")

        page.get_by_role("button", name="Move points").click()
        handles = page.locator("#handles circle.handle")
        expect(handles).to_have_count(4)
        page.locator("#map").scroll_into_view_if_needed()
        box = handles.nth(1).bounding_box()
        assert box is not None
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx + 10, cy - 10, steps=4)
        page.mouse.up()
        expect(page.locator("#toast")).to_contain_text("Moved a point")
        moved = read_store(store_path_for(srv.borders)).borders[0]
        assert moved.points[1][0] > -5.475 + 0.05  # dragged right (east) by ~0.3 m
        assert moved.points[1][1] > -2.775 + 0.05  # and up (north)
        assert np.array_equal(moved.points[0], [-8.225, -2.775])
        assert errors == []


def test_a_stale_edit_from_a_second_page_gets_the_conflict_message(tmp_path: Path) -> None:
    from playwright.sync_api import expect

    slow = WebConfig(poll_interval_s=60.0)  # the second page does not see the change by polling
    with serve(tmp_path, house_borders(), slow) as srv, browser() as b:
        errors: list[str] = []
        first = phone_page(b, srv.url, errors)
        second = phone_page(b, srv.url, errors)
        expect(second.locator("#list li.item")).to_have_count(2)
        first.get_by_role("button", name="Edit border a1f3c2d9").click()
        first.locator("#edit-name").fill("Table")
        first.get_by_role("button", name="Save name").click()
        expect(first.locator("#list .name").first).to_have_text("Table")

        second.get_by_role("button", name="Edit border a1f3c2d9").click()
        second.locator("#edit-name").fill("Kitchen")
        second.get_by_role("button", name="Save name").click()
        expect(second.locator("#banner")).to_contain_text("changed the borders meanwhile")
        screenshot(second, "page-conflict.png", "web-conflict.png")
        snap = read_store(store_path_for(srv.borders))
        assert snap.borders[0].name == "Table"  # not overwritten
        # ... and the second page now shows the latest version.
        expect(second.locator("#list .name").first).to_have_text("Table")
        assert errors == []


def _update(state: TeachingState, pose: Pose2D) -> LiveUpdate:
    """The robot came 1.5 m south to ``pose``; the spot is 1 m ahead of it."""
    path = np.array([[pose.x, pose.y + 1.5], [pose.x, pose.y + 0.75], [pose.x, pose.y]])
    return LiveUpdate(
        stamp_s=1.0,
        state=state,
        led=STATE_LED[state],
        pose=pose,
        path=path,
        last_spot=(pose.x, pose.y - 1.0),
        recording=path if state is TeachingState.RECORD else np.empty((0, 2)),
        borders=2,
    )


def _house_scene() -> tuple[list[Border], CameraView]:
    """The simulator's house (the same small-house map): its two ground-truth borders, and a
    camera frame from the robot at (4.25, -1.0) m looking south at the rug."""
    from virtual_borders.sim.renderer import RgbdRenderer
    from virtual_borders.sim.scenario import load_scenario
    from virtual_borders.sim.simulation import world_for

    scenario = load_scenario("house")
    borders = [
        Border(f"gt-{i}", BorderKind(gt.kind), np.asarray(gt.points), gt.keep_off, 1.7e9, gt.name)
        for i, gt in enumerate(scenario.ground_truth)
    ]
    renderer = RgbdRenderer(world_for(scenario))
    pose = Pose2D(4.25, -1.0, -np.pi / 2)
    bgr, _depth = renderer.render(pose, None, np.random.default_rng(0))
    return borders, CameraView(0.0, bgr, renderer.info, renderer.mount, pose)


def test_live_view_shows_each_state_change_the_server_pushes(tmp_path: Path) -> None:
    """The page follows the live feed without a reload; how fast (the issue's 0.5 s) is
    measured by benchmarks/bench_web.py (``page_state_latency_ms``), not asserted here."""
    from playwright.sync_api import expect

    borders, view = _house_scene()
    with serve(tmp_path, borders, live=True) as srv, browser() as b:
        assert srv.hub is not None
        errors: list[str] = []
        page = phone_page(b, srv.url, errors)
        expect(page.locator("#live")).to_be_visible()
        srv.hub.publish(_update(TeachingState.START, view.pose))
        srv.hub.publish_camera(view)
        expect(page.locator("#live-state")).to_have_attribute("data-state", "start")
        expect(page.locator("#eyes")).to_be_visible()
        for state in (TeachingState.RECORD, TeachingState.KEEP_OFF):
            srv.hub.publish(_update(state, view.pose))
            expect(page.locator("#live-state")).to_have_attribute("data-state", state.value)
        expect(page.locator("#live-state-text")).to_contain_text("LED red")
        expect(page.locator("#robot polygon.robot-pose")).to_have_count(1)
        expect(page.locator("#robot circle.robot-spot")).to_have_count(1)
        width = page.locator("#eyes").evaluate("img => img.naturalWidth")
        assert width == view.info.width
        screenshot(page, "page-live.png", "web-live.png")
        assert errors == []


def _tab_to(page: Page, element_id: str, limit: int = 60) -> None:
    """Press Tab until ``element_id`` has the focus (keyboard only)."""
    for _ in range(limit):
        if page.evaluate("() => document.activeElement && document.activeElement.id") == element_id:
            return
        page.keyboard.press("Tab")
    raise AssertionError(f"Tab never reached #{element_id}")


def _crosshair(page: Page) -> tuple[float, float]:
    g = page.locator("#crosshair")
    return float(g.get_attribute("data-x") or "nan"), float(g.get_attribute("data-y") or "nan")


def test_draw_an_area_by_keyboard_only_and_save_it(tmp_path: Path) -> None:
    from playwright.sync_api import expect

    with serve(tmp_path, []) as srv, browser() as b:
        errors: list[str] = []
        page = phone_page(b, srv.url, errors)
        expect(page.locator("#empty")).to_be_visible()
        _tab_to(page, "draw-polygon")
        page.keyboard.press("Enter")
        expect(page.locator("#map")).to_be_focused()
        expect(page.locator("#map")).to_have_attribute("role", "application")
        expect(page.locator("#kb-status")).to_contain_text("Crosshair at")
        expect(page.locator("#kb-help")).to_be_visible()
        assert page.locator("#map").get_attribute("aria-describedby") == "kb-help"
        step = page.evaluate("() => kb.step")
        x0, y0 = _crosshair(page)
        corners = []
        # a square of 4 x 4 steps, corner by corner: Enter, then arrows to the next corner
        for key in ("ArrowRight", "ArrowDown", "ArrowLeft", None):
            page.keyboard.press("Enter")
            corners.append(_crosshair(page))
            if key is not None:
                for _ in range(4):
                    page.keyboard.press(key)
        expect(page.locator("#sketch circle.sketch-point")).to_have_count(4)
        expect(page.locator("#kb-status")).to_contain_text("Point 4")
        page.keyboard.press("d")
        expect(page.locator("#kb-status")).to_contain_text("keep off")
        page.keyboard.press("Shift+ArrowLeft")  # 5 steps back west: outside the square
        page.keyboard.press("Shift+ArrowRight")
        for key in ("ArrowRight", "ArrowRight", "ArrowUp", "ArrowUp"):
            page.keyboard.press(key)  # the middle of the square
        assert _crosshair(page) == pytest.approx((x0 + 2 * step, y0 - 2 * step), abs=1e-3)
        page.keyboard.press("Enter")
        expect(page.locator("#preview path.preview-area")).to_have_count(1)
        expect(page.locator("#save-border")).to_be_enabled()
        page.locator("#map").scroll_into_view_if_needed()
        screenshot(page, "page-keyboard.png", "web-keyboard.png", full_page=False)
        _tab_to(page, "new-name")
        page.keyboard.type("Rug by keyboard")
        _tab_to(page, "save-border")
        page.keyboard.press("Enter")
        expect(page.locator("#list li.item")).to_have_count(1)
        expect(page.locator("#list .name")).to_have_text("Rug by keyboard")
        expect(page.locator("#map")).to_have_attribute("role", "img")

        (area,) = read_store(store_path_for(srv.borders)).borders
        assert (area.kind.value, area.name) == ("polygon", "Rug by keyboard")
        expected = [
            (x0, y0),
            (x0 + 4 * step, y0),
            (x0 + 4 * step, y0 - 4 * step),
            (x0, y0 - 4 * step),
        ]
        assert np.allclose(corners, expected, atol=1e-3)
        assert np.allclose(area.points, expected, atol=1e-3)
        assert area.keep_off == pytest.approx((x0 + 2 * step, y0 - 2 * step), abs=1e-3)
        cells = load_map(srv.store.paths()["keepout"]).cells
        side_cells = round(4 * step / load_map(HOUSE).resolution)
        assert np.count_nonzero(cells) >= (side_cells - 2) ** 2  # the square, kept off
        assert errors == []
