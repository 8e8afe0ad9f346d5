"""Bad borders files and bad ids get one clear error, never a traceback from deep inside."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.borders import Border, BorderKind, load_borders, save_borders
from virtual_borders.errors import BorderError, BordersFileError

LINE = Border("l1", BorderKind.SEPARATING, np.array([[0.0, 0.0], [1.0, 0.0]]), (0.5, 0.5), 1.0)


def _doc(tmp_path: Path) -> dict[str, object]:
    path = tmp_path / "ok.geojson"
    save_borders(path, [LINE])
    doc: dict[str, object] = json.loads(path.read_text())
    return doc


def _feature(doc: dict[str, object]) -> dict[str, object]:
    features = doc["features"]
    assert isinstance(features, list)
    feature: dict[str, object] = features[0]
    return feature


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda f: f["geometry"].__setitem__("coordinates", [[10**400, 0], [1, 0]]), "feature 0"),
        (lambda f: f["properties"].__setitem__("keep_off", [10**400, 0]), "feature 0"),
        (lambda f: f["properties"].__setitem__("created_s", 1e20), "created_s must be"),
        (lambda f: f["properties"].__setitem__("created_s", -1e15), "created_s must be"),
        (lambda f: f["properties"].__setitem__("id", "a/b"), "must not contain"),
        (lambda f: f["properties"].__setitem__("id", "x" * 129), "at most 128"),
        (lambda f: f["properties"].__setitem__("name", 3), "'name' and 'note'"),
    ],
)
def test_bad_values_give_one_borders_file_error(tmp_path: Path, edit: object, match: str) -> None:
    doc = _doc(tmp_path)
    edit(_feature(doc))  # type: ignore[operator]
    path = tmp_path / "bad.geojson"
    path.write_text(json.dumps(doc))
    before = path.read_bytes()
    with pytest.raises(BordersFileError, match=match) as info:
        load_borders(path)
    assert "\n" not in str(info.value)
    assert path.read_bytes() == before


def test_deeply_nested_json(tmp_path: Path) -> None:
    path = tmp_path / "deep.geojson"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(BordersFileError, match="nested too deeply"):
        load_borders(path)


def test_integer_with_too_many_digits(tmp_path: Path) -> None:
    path = tmp_path / "digits.geojson"
    text = json.dumps(_doc(tmp_path)).replace('"created_s": 1.0', '"created_s": ' + "9" * 5000)
    path.write_text(text)
    with pytest.raises(BordersFileError, match="not valid JSON"):
        load_borders(path)


def test_name_and_note_round_trip_and_old_files_load(tmp_path: Path) -> None:
    named = Border("n1", BorderKind.SEPARATING, LINE.points, (0.5, 0.5), 2.0, "Door", "a\nb")
    path = tmp_path / "n.geojson"
    save_borders(path, [named, LINE])
    back = load_borders(path)
    assert back[0].same_as(named) and back[1].name == "l1" and back[1].note == ""
    doc = json.loads(path.read_text())
    for feature in doc["features"]:
        del feature["properties"]["name"], feature["properties"]["note"]
    path.write_text(json.dumps(doc))
    assert [b.name for b in load_borders(path)] == ["n1", "l1"]


@pytest.mark.parametrize(
    ("border_id", "match"),
    [
        ("a/b", "'/'"),
        ("a\\b", "'/'"),
        ("x" * 129, "at most 128"),
        ("a b", "whitespace"),
        ("", "non-empty"),
    ],
)
def test_bad_ids_are_refused_at_creation(border_id: str, match: str) -> None:
    with pytest.raises(BorderError, match=match):
        Border(border_id, BorderKind.SEPARATING, LINE.points, (0.5, 0.5), 1.0)


def test_longest_id_and_name_are_accepted() -> None:
    border = Border("x" * 128, BorderKind.SEPARATING, LINE.points, (0.5, 0.5), 1.0, "n" * 128)
    assert border.name == "n" * 128
    with pytest.raises(BorderError, match="control"):
        Border("ok", BorderKind.SEPARATING, LINE.points, (0.5, 0.5), 1.0, "bad\x07name")
