"""``vborders borders list|history|remove|undo|redo|rename|import|export``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from virtual_borders.borders import load_borders, save_borders
from virtual_borders.cli import main
from virtual_borders.data.examples import example_map_path, load_examples
from virtual_borders.maps.io import load_map
from virtual_borders.store import read_stamp

MAP = str(example_map_path())


@pytest.fixture
def layer_file(tmp_path: Path) -> Path:
    path = tmp_path / "layer.geojson"
    for example in load_examples():
        x, y = example.keep_off
        args = ["teach", "--map", MAP, "--path", str(example.path), "--keep-off", str(x), str(y)]
        assert (
            main([*args, "--out", str(tmp_path), "--borders", str(path), "--id", example.name]) == 0
        )
    return path


def test_list(layer_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["borders", "list", str(layer_file), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["borders"]
    assert [(r["id"], r["kind"]) for r in rows] == [
        ("carpet", "polygon"),
        ("doorway", "separating"),
    ]
    assert main(["borders", "list", str(layer_file)]) == 0
    assert "2 border(s)" in capsys.readouterr().out


def test_remove_recomputes_and_rewrites(layer_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "after"
    assert (
        main(["borders", "remove", str(layer_file), "carpet", "--map", MAP, "--out", str(out)]) == 0
    )
    assert [b.id for b in load_borders(layer_file)] == ["doorway"]
    post = load_map(out / "map.yaml")
    assert post.cells[32, 40] == 0 and post.cells[60, 130] == 100
    # undo reverses the removal: the carpet comes back, at its place
    assert main(["borders", "undo", str(layer_file), "--map", MAP, "--out", str(out)]) == 0
    assert [b.id for b in load_borders(layer_file)] == ["carpet", "doorway"]
    assert load_map(out / "map.yaml").cells[32, 40] == 100
    # redo removes it again; undo twice more removes the doorway, then the carpet
    assert main(["borders", "redo", str(layer_file), "--map", MAP, "--out", str(out)]) == 0
    assert [b.id for b in load_borders(layer_file)] == ["doorway"]
    for _ in range(3):
        assert main(["borders", "undo", str(layer_file), "--map", MAP, "--out", str(out)]) == 0
    assert load_borders(layer_file) == []
    assert load_map(out / "map.yaml") == load_map(MAP)
    assert (load_map(out / "keepout.yaml").cells == 0).all()


def test_history_shows_who_and_what(
    layer_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["borders", "remove", str(layer_file), "carpet", "--map", MAP]) == 0
    assert main(["borders", "undo", str(layer_file), "--map", MAP]) == 0
    capsys.readouterr()
    assert main(["borders", "history", str(layer_file), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["changes"]
    assert [(r["revision"], r["kind"], r["borders"], r["author"]) for r in rows] == [
        (1, "add", ["carpet"], "cli"),
        (2, "add", ["doorway"], "cli"),
        (3, "remove", ["carpet"], "cli"),
        (4, "undo", ["carpet"], "cli"),
    ]
    assert rows[2]["state"] == "undone" and rows[3]["target_revision"] == 3
    assert main(["borders", "history", str(layer_file), "--limit", "1"]) == 0
    text = capsys.readouterr().out
    assert "undo of 3" in text and "remove" not in text


def test_list_aligns_long_ids(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "long.geojson"
    long_id = "x" * 100
    for example, border_id in zip(load_examples(), ["a", long_id], strict=True):
        x, y = example.keep_off
        args = ["teach", "--map", MAP, "--path", str(example.path), "--keep-off", str(x), str(y)]
        assert main([*args, "--out", str(tmp_path), "--borders", str(path), "--id", border_id]) == 0
    capsys.readouterr()
    assert main(["borders", "list", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()[1:]
    assert len(lines) == 3
    # every column starts at the same offset on every line
    starts = [line.index("polygon" if "polygon" in line else "separating") for line in lines[1:]]
    assert starts[0] == starts[1] and lines[0].index("kind") == starts[0]


def test_export_changes_nothing(layer_file: Path, tmp_path: Path) -> None:
    store_file = layer_file.with_suffix(".vbstore")
    before = (layer_file.read_bytes(), store_file.read_bytes())
    out = tmp_path / "export"
    args = ["borders", "export", "--map", MAP, "--borders", str(layer_file), "--out", str(out)]
    assert main(args) == 0
    assert (layer_file.read_bytes(), store_file.read_bytes()) == before
    assert [b.id for b in load_borders(out / "borders.geojson")] == ["carpet", "doorway"]
    assert read_stamp(out / "keepout.yaml") == read_stamp(out / "map.yaml")
    assert read_stamp(out / "keepout.yaml").revision == 2  # type: ignore[union-attr]
    assert load_map(out / "map.yaml").cells[60, 130] == 100


def test_import_replaces_and_undo_restores(layer_file: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.geojson"
    save_borders(other, load_borders(layer_file)[1:], load_map(MAP))
    assert main(["borders", "import", str(layer_file), str(other), "--map", MAP]) == 0
    assert [b.id for b in load_borders(layer_file)] == ["doorway"]
    assert main(["borders", "undo", str(layer_file), "--map", MAP]) == 0
    assert [b.id for b in load_borders(layer_file)] == ["carpet", "doorway"]


def test_rename(layer_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["borders", "rename", str(layer_file), "carpet", "Living room", "--note", "rug"]
    assert main([*args, "--map", MAP]) == 0
    carpet = load_borders(layer_file)[0]
    assert (carpet.name, carpet.note) == ("Living room", "rug")
    capsys.readouterr()
    assert main(["borders", "list", str(layer_file)]) == 0
    assert "Living room" in capsys.readouterr().out


def test_stale_change_is_refused(layer_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = layer_file.read_bytes()
    capsys.readouterr()
    args = ["borders", "remove", str(layer_file), "carpet", "--map", MAP, "--expect-revision", "1"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "revision 1" in err
    assert layer_file.read_bytes() == before


def test_errors(layer_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = layer_file.read_bytes()
    capsys.readouterr()
    args = [
        "borders",
        "remove",
        str(layer_file),
        "nope",
        "--map",
        MAP,
        "--out",
        str(tmp_path / "x"),
    ]
    assert main(args) == 2
    assert "no border with id 'nope'" in capsys.readouterr().err
    foreign = tmp_path / "foreign.geojson"
    foreign.write_text('{"type": "FeatureCollection", "features": []}')
    assert main(["borders", "list", str(foreign)]) == 2
    assert "not a virtual-borders one" in capsys.readouterr().err
    for _ in range(2):
        assert main(["borders", "undo", str(layer_file), "--map", MAP, "--out", str(tmp_path)]) == 0
    assert main(["borders", "undo", str(layer_file), "--map", MAP, "--out", str(tmp_path)]) == 2
    assert "nothing to undo" in capsys.readouterr().err
    assert main(["borders", "redo", str(layer_file), "--map", MAP]) == 0
    assert main(["borders", "remove", str(layer_file), "carpet", "--map", MAP]) == 0
    capsys.readouterr()
    assert main(["borders", "redo", str(layer_file), "--map", MAP]) == 2  # cleared by the remove
    assert "nothing to redo" in capsys.readouterr().err
    assert layer_file.read_bytes() != before
