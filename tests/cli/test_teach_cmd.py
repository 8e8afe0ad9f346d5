"""``vborders teach``: end to end on the bundled example map."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.borders import load_borders
from virtual_borders.cli import main
from virtual_borders.data.examples import example_map_path, load_examples
from virtual_borders.maps.io import load_map
from virtual_borders.store import read_stamp

MAP = example_map_path()
CARPET, DOORWAY = load_examples()


def _teach(out: Path, example: object, *extra: str) -> list[str]:
    x, y = example.keep_off  # type: ignore[attr-defined]
    return [
        "teach",
        "--map",
        str(MAP),
        "--path",
        str(example.path),  # type: ignore[attr-defined]
        "--keep-off",
        str(x),
        str(y),
        "--out",
        str(out),
        *extra,
    ]


def test_teach_polygon_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*_teach(tmp_path, CARPET), "--json", "--id", "carpet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["id"] == "carpet" and out["kind"] == "polygon"
    assert out["length_m"] == pytest.approx(6.5, abs=0.1)
    assert out["keep_off_area_m2"] == pytest.approx(2.5, abs=6.5 * 0.05)
    for name in ("map.yaml", "map.r0.pgm", "keepout.yaml", "keepout.r0.pgm", "borders.geojson"):
        assert (tmp_path / name).is_file()
    assert not list(tmp_path.glob("*.r0.yaml")) and not list(tmp_path.glob(".*"))[1:]
    keepout = load_map(tmp_path / "keepout.yaml")
    assert int(np.count_nonzero(keepout.cells == 100)) * 0.05**2 == pytest.approx(
        out["keep_off_area_m2"]
    )


def test_teach_adds_to_a_borders_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    layer_file = tmp_path / "layer.geojson"
    assert main([*_teach(tmp_path, CARPET), "--borders", str(layer_file)]) == 0
    assert main([*_teach(tmp_path, DOORWAY), "--borders", str(layer_file)]) == 0
    text = capsys.readouterr().out
    assert "separating, length 0.6" in text and "layer: 2 border(s)" in text
    kinds = [b.kind.value for b in load_borders(layer_file)]
    assert kinds == ["polygon", "separating"]
    assert not (tmp_path / "borders.geojson").exists()
    assert (tmp_path / "layer.vbstore").is_file() and "at revision 2" in text
    assert read_stamp(tmp_path / "keepout.yaml").revision == 2  # type: ignore[union-attr]
    # the doorway border closes the right room: its free cells became keep-off
    post = load_map(tmp_path / "map.yaml")
    assert post.cells[60, 130] == 100 and post.cells[60, 60] == 0


@pytest.mark.parametrize(
    ("csv_text", "match"),
    [
        ("t,x,y\n0,1,1\n", "header must name the columns"),
        ("t,x,y,yaw\n0,1,one,0\n", "line 2: not a number"),
    ],
)
def test_teach_bad_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], csv_text: str, match: str
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(csv_text)
    args = ["teach", "--map", str(MAP), "--path", str(bad), "--keep-off", "1", "1"]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and match in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_teach_keep_off_on_a_wall(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = _teach(tmp_path, CARPET)
    args[args.index("--keep-off") + 1 : args.index("--keep-off") + 3] = ["0.02", "3.0"]
    assert main(args) == 2
    assert "lies on an obstacle" in capsys.readouterr().err
    assert not (tmp_path / "map.yaml").exists()


def test_teach_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["teach", "--help"])
    assert exc.value.code == 0
    assert "--keep-off X Y" in capsys.readouterr().out


def test_teach_stale_revision_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    layer_file = tmp_path / "layer.geojson"
    assert main([*_teach(tmp_path, CARPET), "--borders", str(layer_file)]) == 0
    before = layer_file.read_bytes()
    capsys.readouterr()
    args = [*_teach(tmp_path, DOORWAY), "--borders", str(layer_file), "--expect-revision", "0"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert "made against revision 0, the store is at revision 1" in err
    assert layer_file.read_bytes() == before


def test_teach_name_and_note(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    layer_file = tmp_path / "layer.geojson"
    extra = ["--borders", str(layer_file), "--id", "c1", "--name", "Carpet", "--note", "rug"]
    assert main([*_teach(tmp_path, CARPET), *extra]) == 0
    (border,) = load_borders(layer_file)
    assert (border.id, border.name, border.note) == ("c1", "Carpet", "rug")


def test_teach_warns_about_a_large_keep_off_area(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The doorway curve keeps off the right room (more than a quarter of the flat's free
    space): the same warning as the web page's preview; the carpet gets none."""
    assert main([*_teach(tmp_path / "a", CARPET), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warning"] is None
    assert main([*_teach(tmp_path / "b", DOORWAY), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["warning"].startswith("this border keeps off ")
    assert main(_teach(tmp_path / "c", DOORWAY)) == 0
    assert "warning: this border keeps off" in capsys.readouterr().out


def test_teach_warns_when_a_polygon_did_not_close(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The carpet's recording cut short 0.7 m before its start becomes a separating curve,
    and ``teach`` says so (issue 16), in its text and its JSON; the closed carpet gets none."""
    from virtual_borders.borders import load_path_csv

    poses = load_path_csv(CARPET.path)
    start = poses[0, 1:3]
    gap = np.hypot(*(poses[:, 1:3] - start).T)
    last = int(np.flatnonzero(gap > 0.7)[-1])  # the last pose still 0.7 m from the start
    cut = tmp_path / "cut.csv"
    rows = [",".join(repr(float(v)) for v in row) for row in poses[: last + 1]]
    cut.write_text("t,x,y,yaw\n" + "\n".join(rows) + "\n")
    x, y = CARPET.keep_off
    args = ["teach", "--map", str(MAP), "--path", str(cut), "--keep-off", str(x), str(y)]
    assert main([*args, "--out", str(tmp_path / "a"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["kind"] == "separating"
    assert "separating curve extended to the walls" in out["not_closed_warning"]
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    assert "m from its start (a polygon must end within" in capsys.readouterr().out
    assert main([*_teach(tmp_path / "c", CARPET), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["not_closed_warning"] is None
