"""``vborders sim scenarios`` and ``vborders sim render``."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from virtual_borders.cli import main
from virtual_borders.cli.sim_cmd import depth_millimetres


def test_scenarios_lists_names_one_per_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert {"carpet", "house", "lab-01", "lab-10"} <= set(lines)
    assert all(" " not in line for line in lines)


def test_scenarios_verbose(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "scenarios", "--verbose"]) == 0
    carpet = [line for line in capsys.readouterr().out.splitlines() if line.startswith("carpet")]
    assert carpet and "6.50 m" in carpet[0] and "1 borders" in carpet[0]


def test_render_writes_four_pngs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "pictures"
    assert main(["sim", "render", "--scenario", "carpet", "--out", str(out), "--seed", "3"]) == 0
    printed = capsys.readouterr().out.split()
    names = ["colour.png", "depth-preview.png", "depth.png", "top.png"]
    assert sorted(Path(p).name for p in printed) == names
    colour = np.asarray(cv2.imread(str(out / "colour.png")))
    depth = np.asarray(cv2.imread(str(out / "depth-preview.png")))
    top = np.asarray(cv2.imread(str(out / "top.png")))
    assert colour.shape == (480, 640, 3) and depth.shape == (480, 640, 3)
    assert top.shape[0] > 200 and top.shape[1] > 200
    # the laser spot is in the frame: saturated white pixels with red around them
    white = (colour.min(axis=2) >= 250).sum()
    red = ((colour[..., 2] >= 250) & (colour[..., 1] < 200)).sum()
    assert white >= 2 and red >= 2
    assert np.count_nonzero(depth.sum(axis=2) == 0) < depth.shape[0] * depth.shape[1] // 10


def test_render_is_reproducible(tmp_path: Path) -> None:
    for name in ("a", "b"):
        assert main(["sim", "render", "--scenario", "lab-02", "--out", str(tmp_path / name)]) == 0
    for png in ("colour.png", "depth.png", "depth-preview.png", "top.png"):
        assert (tmp_path / "a" / png).read_bytes() == (tmp_path / "b" / png).read_bytes()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--scenario", "nowhere"], "unknown scenario"),
        (["--scenario", "carpet", "--time", "-1"], "--time"),
    ],
)
def test_render_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    assert main(["sim", "render", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and message in err
    assert not any(tmp_path.iterdir())


def test_sim_alone_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim"]) == 2
    assert "scenarios" in capsys.readouterr().out


def test_rendered_depth_is_16_bit_millimetres_that_detect_reads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from virtual_borders.cli.detect_cmd import read_depth
    from virtual_borders.sim import Simulation, load_scenario

    out = tmp_path / "pictures"
    assert main(["sim", "render", "--scenario", "carpet", "--out", str(out), "--seed", "3"]) == 0
    depth = np.asarray(cv2.imread(str(out / "depth.png"), cv2.IMREAD_UNCHANGED))
    assert depth.dtype == np.uint16 and depth.shape == (480, 640)
    # the very frame the command rendered, millimetre for millimetre
    sim = Simulation(load_scenario("carpet"), seed=3)
    frame = sim.sense()
    assert frame.depth is not None
    np.testing.assert_array_equal(depth, depth_millimetres(frame.depth))
    floor = depth[depth > 0]
    assert 300 < int(np.median(floor)) < 5000  # the floor ahead, 0.3 .. 5 m
    np.testing.assert_array_equal(read_depth(out / "depth.png"), depth)
    capsys.readouterr()
    assert main(["detect", str(out / "colour.png"), "--depth", str(out / "depth.png")]) == 0
    assert "error" not in capsys.readouterr().err


def test_float_metres_become_millimetres_with_holes_zero() -> None:
    metres = np.array([[1.2344, np.nan, np.inf], [-1.0, 0.0, 70.0]], dtype=np.float32)
    np.testing.assert_array_equal(depth_millimetres(metres), [[1234, 0, 0], [0, 0, 0]])
    raw = np.array([[0, 65535]], dtype=np.uint16)
    assert depth_millimetres(raw).tolist() == [[0, 65535]]
