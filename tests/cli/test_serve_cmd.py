"""``vborders serve``: argument checks, safety refusals, and what it hands to uvicorn."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from tests.paths import SHARED_MAPS
from tests.web.testclient import TestClient
from virtual_borders.cli import main, serve_cmd

DEPOT = SHARED_MAPS / "nav2" / "depot.yaml"
LOCAL = "http://127.0.0.1:8080"

if TYPE_CHECKING:
    from starlette.applications import Starlette


@dataclass(frozen=True)
class Served:
    """One call of ``run_server``: the app and where it would listen."""

    app: Starlette
    host: str
    port: int


@pytest.fixture
def served(monkeypatch: pytest.MonkeyPatch) -> list[Served]:
    """Replace uvicorn with a recorder of (app, host, port)."""
    calls: list[Served] = []

    def fake_run(app: Starlette, host: str, port: int) -> None:
        calls.append(Served(app, host, port))

    monkeypatch.setattr(serve_cmd, "run_server", fake_run)
    monkeypatch.delenv(serve_cmd.TOKEN_ENV, raising=False)
    return calls


def test_help_names_the_command_and_the_files(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["serve", "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for words in (
        "--map",
        "--borders",
        "--token",
        "--public-read",
        "127.0.0.1",
        "keepout.yaml",
        "--sim",
        "--out",
        "undo and redo",
    ):
        assert words in out


def test_serves_on_localhost_by_default(
    served: list[Served], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    borders = tmp_path / "depot.borders.geojson"
    assert main(["serve", "--map", str(DEPOT), "--borders", str(borders)]) == 0
    assert [(c.host, c.port) for c in served] == [("127.0.0.1", 8080)]
    out = capsys.readouterr().out
    assert "open http://localhost:8080/" in out and "0 border(s)" in out
    client = TestClient(served[0].app, base_url=LOCAL)
    body = client.get("/api/map").json()
    assert (body["width"], body["height"], body["name"]) == (604, 307, "depot")
    # serving opens (creates) the store beside the file, exports it and its derived maps
    assert borders.with_suffix(".vbstore").is_file() and borders.is_file()
    assert (tmp_path / "depot.borders-maps" / "keepout.yaml").is_file()
    assert client.get("/api/borders").json()["features"] == []


def test_refuses_a_network_host_without_token(
    served: list[Served], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["serve", "--map", str(DEPOT), "--borders", str(tmp_path / "b.geojson")]
    assert main([*args, "--host", "0.0.0.0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: refusing to listen on 0.0.0.0 without a token")
    assert served == []


def test_network_host_with_token_requires_it(
    served: list[Served], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["serve", "--map", str(DEPOT), "--borders", str(tmp_path / "b.geojson")]
    assert main([*args, "--host", "0.0.0.0", "--port", "9000", "--token", "t0k"]) == 0
    assert (served[0].host, served[0].port) == ("0.0.0.0", 9000)
    assert "#token=t0k" in capsys.readouterr().out
    client = TestClient(served[0].app, base_url=LOCAL)
    assert client.get("/api/borders").status_code == 401
    assert client.get("/api/borders", headers={"Authorization": "Bearer t0k"}).status_code == 200


def test_token_from_the_environment_and_public_read(
    served: list[Served], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(serve_cmd.TOKEN_ENV, "from-env")
    args = ["serve", "--map", str(DEPOT), "--borders", str(tmp_path / "b.geojson")]
    assert main([*args, "--host", "192.168.1.5", "--public-read"]) == 0
    client = TestClient(served[0].app, base_url=LOCAL)
    assert client.get("/api/borders").status_code == 200
    resp = client.post("/api/borders/undo", headers={"If-Match": "x"})
    assert resp.status_code == 401


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--public-read"], "--public-read only makes sense with --token"),
        (["--port", "70000"], "--port must be in 0..65535"),
    ],
)
def test_bad_arguments_are_one_error_line(
    served: list[Served],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    extra: list[str],
    message: str,
) -> None:
    args = ["serve", "--map", str(DEPOT), "--borders", str(tmp_path / "b.geojson"), *extra]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert served == []


def test_bad_map_and_corrupt_borders_fail_before_serving(
    served: list[Served], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    broken = SHARED_MAPS / "nav2" / "invalid_image.yaml"
    assert main(["serve", "--map", str(broken), "--borders", str(tmp_path / "b.geojson")]) == 2
    assert "invalid_image.yaml" in capsys.readouterr().err
    corrupt = tmp_path / "corrupt.geojson"
    corrupt.write_text("[1, 2", encoding="utf-8")
    assert main(["serve", "--map", str(DEPOT), "--borders", str(corrupt)]) == 2
    assert "corrupt.geojson" in capsys.readouterr().err
    missing_dir = tmp_path / "nope" / "b.geojson"
    assert main(["serve", "--map", str(DEPOT), "--borders", str(missing_dir)]) == 2
    assert "existing folder" in capsys.readouterr().err
    assert served == []


def test_sim_serves_the_scenario_map_with_the_live_view(
    served: list[Served], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    borders = tmp_path / "carpet.borders.geojson"
    assert (
        main(["serve", "--sim", "carpet", "--borders", str(borders), "--out", str(tmp_path / "o")])
        == 0
    )
    client = TestClient(served[0].app, base_url=LOCAL)
    body = client.get("/api/map").json()
    assert (body["name"], body["live"], body["width"]) == ("carpet", True, 204)
    assert body["files"]["keepout"] == "o/keepout.yaml"
    assert (tmp_path / "o" / "keepout.yaml").is_file()


def test_without_map_or_sim_it_says_what_to_give(
    served: list[Served], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["serve", "--borders", str(tmp_path / "b.geojson")]) == 2
    assert "give --map" in capsys.readouterr().err
