"""Faults found while probing the CLI (issue 14, item 5), one test each: an output path that
is a file is refused while parsing (before any work), multi-line parser errors become one
line, a UTF-8 BOM in a path CSV is accepted, ``sim render --time nan`` is refused."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.paths import SHARED_MAPS
from virtual_borders.cli import main

OUT_COMMANDS = [
    ["demo"],
    ["teach", "--map", "m.yaml", "--path", "p.csv", "--keep-off", "0", "0"],
    ["borders", "remove", "f.geojson", "ID", "--map", "m.yaml"],
    ["borders", "undo", "f.geojson", "--map", "m.yaml"],
    ["plan", "--map", "m.yaml", "--from", "0", "0", "--to", "1", "1"],
    ["sim", "render"],
    ["evaluate", "single-user"],
    ["evaluate", "multi-user"],
    ["evaluate", "sweep", "--parameter", "tremor", "--values", "1"],
]


@pytest.mark.parametrize("words", OUT_COMMANDS, ids=lambda w: " ".join(w[:2]))
@pytest.mark.parametrize("inside", [False, True])
def test_an_output_folder_that_is_a_file_is_refused_while_parsing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], words: list[str], inside: bool
) -> None:
    existing = tmp_path / "taken.txt"
    existing.write_text("keep me\n")
    out = existing / "sub" if inside else existing
    with pytest.raises(SystemExit) as stopped:
        main([*words, "--out", str(out)])
    assert stopped.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    expected = f"is inside {existing}, a file" if inside else "is an existing file"
    assert f"argument --out: {out}: {expected}, not a folder" in err
    assert existing.read_text() == "keep me\n"


def test_an_existing_output_folder_is_fine(tmp_path: Path) -> None:
    assert main(["sim", "render", "--out", str(tmp_path), "--time", "0"]) == 0
    assert (tmp_path / "colour.png").is_file()


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "601"])
def test_sim_render_refuses_a_time_that_is_not_in_range(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    assert main(["sim", "render", "--out", str(tmp_path), "--time", value]) == 2
    assert "--time must lie in 0..600 s" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


BAD_YAML = "image: a.pgm\nresolution: [1\norigin: [0, 0, 0]\n"
ONE_LINE = r"(expected ',' or '\]', but got ':' at line 3, column 7|at line 3, column 7: expected)"


@pytest.mark.parametrize(
    "words",
    [
        ["map", "info", "{yaml}"],
        ["sim", "render", "--scenario", "{yaml}", "--out", "{out}"],
        ["detect", "--camera-info", "{yaml}", "{yaml}"],
    ],
    ids=["map", "scenario", "camera-info"],
)
def test_yaml_parser_errors_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], words: list[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD_YAML)
    argv = [w.format(yaml=bad, out=tmp_path / "out") for w in words]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert re.search(ONE_LINE, err)


def test_a_path_csv_with_a_utf8_bom_is_accepted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "path.csv"
    rows = "t,x,y,yaw\n" + "".join(f"{i},{2.0 + 0.05 * i},{3.0},0\n" for i in range(41))
    path.write_bytes(b"\xef\xbb\xbf" + rows.encode())
    depot = SHARED_MAPS / "nav2" / "depot.yaml"
    argv = ["teach", "--map", str(depot), "--path", str(path), "--keep-off", "3", "3.5"]
    assert main([*argv, "--out", str(tmp_path / "out"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["kind"] == "separating"
