"""The plan figure: a PNG with one or two panels, the path drawn in its colour."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import numpy.typing as npt
from PIL import Image

from tests.navigation.nav_cases import GOAL, START, carpet, depot
from virtual_borders.borders import BorderLayer
from virtual_borders.frames import Pose2D
from virtual_borders.maps.grid import OccupancyGrid
from virtual_borders.navigation import (
    Outline,
    PlanPanel,
    build_costmap,
    plan_path,
    render_plan_png,
    save_plan_figure,
)
from virtual_borders.navigation.figure import legend_entries

PATH_RGB = np.array([0x1F, 0x4F, 0xD8])
BORDER_RGB = np.array([0xB0, 0x17, 0x9C])


def pixels(png: bytes) -> npt.NDArray[np.int16]:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def count_colour(img: npt.NDArray[np.int16], rgb: npt.NDArray[np.int_]) -> int:
    return int((np.abs(img - rgb).sum(axis=2) < 30).sum())


def test_one_panel_shows_the_path() -> None:
    cm = build_costmap(depot())
    result = plan_path(cm, START, GOAL)
    with_path = pixels(render_plan_png([PlanPanel("p", cm, result)], START, GOAL))
    without = pixels(render_plan_png([PlanPanel("p", cm, None)], START, GOAL))
    assert with_path.shape == without.shape
    assert count_colour(with_path, PATH_RGB) > 100
    assert count_colour(without, PATH_RGB) == 0


def test_two_panels_are_twice_as_wide_and_show_the_border(tmp_path: Path) -> None:
    layer = BorderLayer(depot(), [carpet()])
    prior_cm = build_costmap(depot())
    cm = build_costmap(layer.posterior, keep_off=layer.keep_off_mask())
    outline = Outline(layer.borders[0].points, closed=True)
    panels = [
        PlanPanel("without", prior_cm, plan_path(prior_cm, START, GOAL)),
        PlanPanel("with", cm, plan_path(cm, START, GOAL), [outline]),
    ]
    out = tmp_path / "sub" / "plan.png"
    save_plan_figure(out, panels, START, GOAL)
    two = pixels(out.read_bytes())
    one = pixels(render_plan_png(panels[:1], START, GOAL))
    assert two.shape[0] == one.shape[0]
    assert 1.8 < two.shape[1] / one.shape[1] < 2.2
    assert count_colour(two, BORDER_RGB) > 50 and count_colour(one, BORDER_RGB) == 0
    assert list(tmp_path.joinpath("sub").iterdir()) == [out]  # no temporary file left


def test_rotated_map_is_drawn_without_error() -> None:
    grid = OccupancyGrid(np.zeros((20, 30), np.int8), 0.1, Pose2D(1.0, -2.0, 0.5))
    cm = build_costmap(grid)
    a, b = cm.cell_to_world([[3, 3], [25, 15]])
    result = plan_path(cm, a, b)
    assert result.found
    img = pixels(render_plan_png([PlanPanel("rotated", cm, result)], a, b))
    assert count_colour(img, PATH_RGB) > 20


def _labels(panels: list[PlanPanel]) -> list[str]:
    return [str(e.get_label()) for e in legend_entries(panels)]


def test_the_legend_names_every_costmap_colour_shown() -> None:
    layer = BorderLayer(depot(), [carpet()])
    prior_cm = build_costmap(depot())
    cm = build_costmap(layer.posterior, keep_off=layer.keep_off_mask())
    outline = Outline(layer.borders[0].points, closed=True)
    before = PlanPanel("without", prior_cm, plan_path(prior_cm, START, GOAL))
    after = PlanPanel("with", cm, plan_path(cm, START, GOAL), [outline])
    costs = [
        "free (cost 0)",
        "inflated (cost 1..252)",
        "inscribed: robot touches (253)",
        "lethal: obstacle (254)",
        "unknown (255)",
    ]
    assert _labels([before]) == [*costs, "path", "start", "goal"]
    assert _labels([before, after]) == [
        *costs,
        "keep-off",
        "virtual border",
        "path",
        "start",
        "goal",
    ]
    assert "path" not in _labels([PlanPanel("p", prior_cm, None)])
    # the legend is drawn under the panels: the bottom strip, below the map and the axis
    # labels, holds the inscribed cells' light-blue swatch
    light_blue = np.array([140, 204, 242])
    img = pixels(render_plan_png([before], START, GOAL))
    assert count_colour(img[int(0.93 * img.shape[0]) :], light_blue) > 20
