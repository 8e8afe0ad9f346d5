"""Scenario files: the shipped set, ground-truth borders, and errors for bad files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from tests.paths import SHARED_MAPS
from virtual_borders.borders.model import BorderKind
from virtual_borders.errors import ScenarioError
from virtual_borders.sim.scenario import (
    BORDER_KINDS,
    DATA_DIR,
    GroundTruthBorder,
    load_scenario,
    resolve_scenario,
    scenario_names,
    shared_scenario,
)
from virtual_borders.sim.world import World

LABS = [f"lab-{i:02d}" for i in range(1, 11)]

MINIMAL = """
name: tiny
map:
  room: {width_m: 2.0, height_m: 1.5, resolution_m: 0.05, wall_thickness_m: 0.05}
borders:
  - {name: box, kind: polygon, points: [[0.5, 0.5], [1.0, 0.5], [1.0, 1.0]], keep_off: [0.8, 0.6]}
start_poses: [[0.3, 0.3, 0], [1.7, 0.3, 0], [1.7, 1.2, 0], [0.3, 1.2, 0], [1.5, 0.8, 1]]
"""


def test_shipped_names_include_carpet_labs_and_the_real_map() -> None:
    names = scenario_names()
    assert {"carpet", "house", *LABS} <= set(names)
    assert names == sorted(names)


@pytest.mark.parametrize("name", LABS)
def test_lab_maps_are_the_papers_room_with_4_to_13_m_of_borders(name: str) -> None:
    sc = load_scenario(name)
    assert sc.prior.resolution == 0.025
    free = sc.prior.free_mask()
    # interior 6.1 m x 3.5 m = 244 x 140 free cells, minus the cupboard (24 x 20 cells)
    assert int(free.sum()) == 244 * 140 - 24 * 20
    assert 4.0 <= sc.total_border_length_m <= 13.0
    assert len(sc.start_poses) >= 5


def test_lab_maps_grow_in_complexity_and_mix_kinds() -> None:
    lengths = [load_scenario(n).total_border_length_m for n in LABS]
    assert lengths[0] < lengths[-1]
    kinds = {b.kind for n in LABS for b in load_scenario(n).ground_truth}
    assert kinds == set(BorderKind)


def test_carpet_is_two_by_one_and_a_quarter_metres() -> None:
    sc = load_scenario("carpet")
    (carpet,) = sc.ground_truth
    assert carpet.kind is BorderKind.POLYGON
    assert Polygon(carpet.points).area == pytest.approx(2.5, abs=1e-9)
    assert carpet.length_m == pytest.approx(6.5, abs=1e-9)


def test_real_map_scenario_matches_the_shared_map() -> None:
    from virtual_borders.maps.io import load_map

    sc = load_scenario("house")
    shared = load_map(SHARED_MAPS / "aws_small_house" / "map.yaml")
    assert sc.prior == shared
    assert (DATA_DIR / "maps" / "LICENSE.md").is_file()


@pytest.mark.parametrize("name", ["carpet", "house", *LABS])
def test_borders_and_starts_are_reachable(name: str) -> None:
    sc = load_scenario(name)
    world = World(sc)
    for border in sc.ground_truth:
        for x, y in border.path():
            assert world.clearance_at(x, y) >= 0.25, (border.name, x, y)
        if border.closed:
            assert Polygon(border.points).contains(Point(border.keep_off))
    for pose in sc.start_poses:
        assert world.clearance_at(pose.x, pose.y) >= 0.3


def test_ground_truth_length_of_a_separating_curve() -> None:
    b = GroundTruthBorder(
        "l", BorderKind.SEPARATING, np.array([[0, 0], [3, 4], [3, 5]]), (1.0, 0.0)
    )
    assert b.length_m == pytest.approx(6.0)
    assert b.path().shape == (3, 2)


@given(st.floats(0.1, 10), st.floats(0.1, 10), st.floats(-50, 50), st.floats(-50, 50))
def test_rectangle_perimeter(w: float, h: float, x: float, y: float) -> None:
    pts = np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
    b = GroundTruthBorder("r", BorderKind.POLYGON, pts, (x + w / 2, y + h / 2))
    assert math.isclose(b.length_m, 2 * (w + h), rel_tol=1e-9)
    assert b.path()[0].tolist() == b.path()[-1].tolist()


@pytest.mark.parametrize(
    ("kind", "points"),
    [("polygon", [[0, 0], [1, 0]]), ("line", [[0, 0], [1, 0]]), ("separating", [[0, 0]])],
)
def test_bad_ground_truth(kind: str, points: list[list[float]]) -> None:
    with pytest.raises(ScenarioError):
        real = BorderKind(kind) if kind in BORDER_KINDS else kind
        GroundTruthBorder("b", real, np.array(points, dtype=float), (0.5, 0.5))  # type: ignore[arg-type]


def test_minimal_file_loads(tmp_path: Path) -> None:
    path = tmp_path / "tiny.yaml"
    path.write_text(MINIMAL)
    sc = load_scenario(path)
    assert sc.name == "tiny"
    assert sc.prior.width == 42 and sc.prior.height == 32
    assert sc.floor_appearance == "wood"
    assert sc.source == path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("kind: polygon", "kind: circle", "kind"),
        (
            "start_poses: [[0.3, 0.3, 0], [1.7, 0.3, 0], [1.7, 1.2, 0], [0.3, 1.2, 0], [1.5, 0.8, 1]]",  # noqa: E501
            "start_poses: []",
            r"at least one start pose: start_poses: \[\[x, y, yaw\], ...\]",
        ),
        ("[0.3, 0.3, 0],", "[-0.02, 0.3, 0],", "not on a free cell"),
        ("name: tiny", "name: tiny\nfloor: {appearance: marble}", "appearance"),
        ("name: tiny", "name: tiny\ndistractors: [{kind: cat, xy: [1, 1]}]", "distractor"),
        ("  room:", "  file: nowhere.yaml\n  xroom:", "nowhere.yaml"),
        ("width_m: 2.0", "width_m: -2.0", "width_m"),
        ("keep_off: [0.8, 0.6]", "keep_off: [0.8]", "keep_off"),
    ],
)
def test_malformed_files_raise(tmp_path: Path, old: str, new: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    assert old in MINIMAL
    path.write_text(MINIMAL.replace(old, new, 1))
    with pytest.raises(ScenarioError, match=message):
        load_scenario(path)


@pytest.mark.parametrize("text", ["{{{not yaml", "- a list", ""])
def test_not_a_scenario(tmp_path: Path, text: str) -> None:
    path = tmp_path / "x.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=str(path)):
        load_scenario(path)


def test_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(ScenarioError, match="lab-01"):
        load_scenario("lab-99")


def test_missing_file() -> None:
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(Path("/nonexistent/dir/x.yaml"))


def test_one_start_pose_is_enough(tmp_path: Path) -> None:
    path = tmp_path / "one.yaml"
    text = MINIMAL.replace(
        "[[0.3, 0.3, 0], [1.7, 0.3, 0], [1.7, 1.2, 0], [0.3, 1.2, 0], [1.5, 0.8, 1]]",
        "[[0.3, 0.3, 0]]",
    )
    path.write_text(text)
    sc = load_scenario(path)
    assert [(p.x, p.y, p.yaw) for p in sc.start_poses] == [(0.3, 0.3, 0.0)]


def test_a_folder_named_like_a_scenario_does_not_hide_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # what "vborders demo --out demo" leaves behind in the current folder
    (tmp_path / "demo").mkdir()
    (tmp_path / "carpet").mkdir()
    monkeypatch.chdir(tmp_path)
    assert resolve_scenario("demo") == DATA_DIR / "demo.yaml"
    assert load_scenario("carpet").name == load_scenario(DATA_DIR / "carpet.yaml").name
    # named as a path, the folder is what was meant: a clear error, not "cannot read"
    with pytest.raises(ScenarioError, match="is a folder, not a scenario YAML; shipped"):
        load_scenario(Path("demo"))
    with pytest.raises(ScenarioError, match="is a folder"):
        load_scenario("./demo")


def test_a_file_beside_a_shipped_name_is_loaded_by_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "mine.yaml").write_text(MINIMAL)
    monkeypatch.chdir(tmp_path)
    assert load_scenario("mine.yaml").name == "tiny"
    with pytest.raises(ScenarioError, match="unknown scenario 'mine'"):
        load_scenario("mine")


def test_the_readmes_minimal_custom_scenario_loads_on_a_users_map(tmp_path: Path) -> None:
    import shutil

    from tests.paths import REPO_ROOT

    readme = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    block = "# my-room.yaml" + readme.split("```yaml\n# my-room.yaml", 1)[1].split("```", 1)[0]
    for name in ("map.yaml", "map.pgm"):
        shutil.copy(SHARED_MAPS / "aws_small_house" / name, tmp_path / name)
    (tmp_path / "my-room.yaml").write_text(block, encoding="utf-8")
    sc = load_scenario(tmp_path / "my-room.yaml")
    assert sc.name == "my-room" and len(sc.start_poses) == 1
    (rug,) = sc.ground_truth
    assert rug.kind is BorderKind.POLYGON and rug.length_m == pytest.approx(5.4)
    World(sc)  # the simulator builds its world from it


def test_a_shared_scenario_is_loaded_once_while_its_files_are_unchanged(tmp_path: Path) -> None:
    path = tmp_path / "tiny.yaml"
    path.write_text(MINIMAL)
    first = shared_scenario(path)
    assert shared_scenario(path) is first and shared_scenario(str(path)) is first
    assert first.prior.width == 42 and load_scenario(path) is not first
    path.write_text(MINIMAL.replace("width_m: 2.0", "width_m: 2.5"))
    wider = shared_scenario(path)
    assert wider is not first and wider.prior.width == 52
    assert shared_scenario("lab-01") is shared_scenario("lab-01")


def test_a_shared_scenario_notices_a_changed_map_image(tmp_path: Path) -> None:
    import shutil

    for name in ("map.yaml", "map.pgm"):
        shutil.copy(SHARED_MAPS / "aws_small_house" / name, tmp_path / name)
    text = MINIMAL.replace(
        "  room: {width_m: 2.0, height_m: 1.5, resolution_m: 0.05, wall_thickness_m: 0.05}",
        "  file: map.yaml",
    )
    start = shared_scenario("house").start_poses[0]
    text = text.split("start_poses:")[0] + f"start_poses: [[{start.x}, {start.y}, 0]]\n"
    (tmp_path / "s.yaml").write_text(text)
    first = shared_scenario(tmp_path / "s.yaml")
    assert shared_scenario(tmp_path / "s.yaml") is first
    image = (tmp_path / "map.pgm").read_bytes()
    (tmp_path / "map.pgm").write_bytes(image + b"\n")  # one byte more: another size
    assert shared_scenario(tmp_path / "s.yaml") is not first
