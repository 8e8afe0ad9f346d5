"""The drawing and editing API: preview, create, rename, move, refusals (422/412/428), and the
faults of the border-store issue (UTF-8 tokens, ``Host: [::1]evil.com``, awkward ids)."""

from __future__ import annotations

import urllib.parse

import numpy as np
import pytest
from shapely.geometry import shape

from tests.web.conftest import ClientFactory, World
from tests.web.testclient import TestClient
from virtual_borders.borders import (
    AreaWarningConfig,
    Border,
    BorderKind,
    BorderLayer,
    apply_border,
    save_borders,
)
from virtual_borders.errors import BorderError
from virtual_borders.web import WebConfig, WebStore, create_app

SQUARE = [[4.0, 1.0], [5.0, 1.0], [5.0, 2.0], [4.0, 2.0]]


def _etag(client: TestClient) -> str:
    etag: str = client.get("/api/borders").headers["etag"]
    return etag


def test_preview_gives_area_share_outline_and_no_warning_for_a_small_area(
    make_client: ClientFactory, world: World
) -> None:
    client = make_client()
    body = {"kind": "polygon", "points": SQUARE, "keep_off": [4.5, 1.5], "name": "rug"}
    resp = client.post("/api/preview", json=body)
    assert resp.status_code == 200, resp.text
    got = resp.json()
    # the same rules as a taught border, applied after b1 and b2
    layer = BorderLayer(world.prior, list(_borders(world)))
    expected = apply_border(
        layer.posterior, Border("x", BorderKind.POLYGON, np.array(SQUARE), (4.5, 1.5))
    )
    assert got["area_m2"] == pytest.approx(expected.keep_off_area_m2, abs=1e-3)
    assert got["area_m2"] == pytest.approx(11 * 11 * 0.01)  # cells 40..50 both ways
    assert got["free_share"] == pytest.approx(expected.free_share, abs=1e-4)
    assert shape(got["outline"]).area == pytest.approx(got["area_m2"], abs=0.05)
    assert got["warning"] is None and got["max_free_share"] == 0.25
    assert _etag(client).endswith('-r1"')  # nothing saved


def _borders(world: World) -> list[Border]:
    from tests.web.conftest import room_borders

    return room_borders()


def test_preview_warns_above_the_configured_share(world: World) -> None:
    store = WebStore.open(world.prior, world.borders)
    strict = WebConfig(warning=AreaWarningConfig(max_free_share=0.01))
    client = TestClient(create_app(store, strict), base_url="http://127.0.0.1")
    body = {"kind": "polygon", "points": SQUARE, "keep_off": [4.5, 1.5]}
    warning = client.post("/api/preview", json=body).json()["warning"]
    assert warning is not None and "of the map's free space" in warning["message"]
    store.close()


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        ({"kind": "polygon", "points": SQUARE, "keep_off": [4.0, 1.5]}, "on the border itself"),
        (
            {"kind": "polygon", "points": SQUARE, "keep_off": [0.02, 2.0]},
            "on an obstacle of the map",
        ),
        (
            {"kind": "polygon", "points": SQUARE, "keep_off": [2.0, 2.0]},
            "on an earlier border",
        ),
        ({"kind": "polygon", "points": SQUARE, "keep_off": [9.0, 2.0]}, "outside the map"),
        ({"kind": "polygon", "points": SQUARE[:2], "keep_off": [4.5, 1.5]}, "at least 3"),
        ({"kind": "separating", "points": [[4, 1]], "keep_off": [4.5, 1.5]}, "at least 2"),
        (
            {"kind": "polygon", "points": [[4, 1], [99, 1], [5, 2]], "keep_off": [4.5, 1.2]},
            "outside the map",
        ),
        ({"kind": "circle", "points": SQUARE, "keep_off": [4.5, 1.5]}, "kind must be one of"),
        ({"kind": "polygon", "points": SQUARE, "keep_off": [4.5]}, "keep_off must be [x, y]"),
        ({"kind": "polygon", "points": [[4, "a"]] * 3, "keep_off": [4.5, 1.5]}, "number"),
        ({"kind": "polygon", "points": SQUARE * 200, "keep_off": [4.5, 1.5]}, "at most 500"),
    ],
)
def test_a_border_that_cannot_be_made_gets_422_with_the_reason(
    make_client: ClientFactory, body: dict[str, object], reason: str
) -> None:
    client = make_client()
    etag = _etag(client)
    for resp in (
        client.post("/api/preview", json=body),
        client.post("/api/borders", json=body, headers={"If-Match": etag}),
    ):
        assert resp.status_code == 422, resp.text
        assert resp.json()["error"] == "invalid_border"
        assert reason in resp.json()["detail"]
    assert _etag(client) == etag


def test_create_gives_201_the_border_and_a_new_etag_and_stale_gets_412(
    make_client: ClientFactory,
) -> None:
    client = make_client()
    etag = _etag(client)
    body = {"kind": "polygon", "points": SQUARE, "keep_off": [4.5, 1.5], "name": "Rug"}
    assert client.post("/api/borders", json=body).status_code == 428
    resp = client.post("/api/borders", json=body, headers={"If-Match": etag})
    assert resp.status_code == 201, resp.text
    new_id = resp.json()["added"]["id"]
    assert resp.json()["added"]["name"] == "Rug"
    assert resp.headers["etag"] == resp.json()["etag"] != etag
    listing = client.get("/api/borders").json()["features"]
    assert [(f["id"], f["properties"]["name"], f["properties"]["kind"]) for f in listing] == [
        ("b1", "b1", "polygon"),
        ("b2", "b2", "separating"),
        (new_id, "Rug", "polygon"),
    ]
    again = client.post("/api/borders", json=body, headers={"If-Match": etag})
    assert again.status_code == 412 and again.headers["etag"] == resp.headers["etag"]


def test_rename_with_a_note_then_move_a_point(make_client: ClientFactory) -> None:
    client = make_client()
    resp = client.patch(
        "/api/borders/b1",
        json={"name": "Table", "note": "chairs\nstick out"},
        headers={"If-Match": _etag(client)},
    )
    assert resp.status_code == 200, resp.text
    props = resp.json()["borders"]["features"][0]["properties"]
    assert (props["name"], props["note"]) == ("Table", "chairs\nstick out")
    moved = [[1.0, 1.0], [3.5, 1.0], [3.0, 3.0], [1.0, 3.0]]
    resp = client.patch(
        "/api/borders/b1", json={"points": moved}, headers={"If-Match": _etag(client)}
    )
    assert resp.status_code == 200, resp.text
    feature = resp.json()["borders"]["features"][0]
    assert feature["geometry"]["coordinates"][0][1] == [3.5, 1.0]
    assert feature["properties"]["name"] == "Table"  # a move keeps the name
    for bad in ({}, {"name": 5}, {"name": "x" * 200}, {"points": [[1, 1]]}, {"name": "a\x07"}):
        resp = client.patch("/api/borders/b1", json=bad, headers={"If-Match": _etag(client)})
        assert resp.status_code in (409, 422), (bad, resp.text)
    missing = client.patch(
        "/api/borders/zz", json={"name": "x"}, headers={"If-Match": _etag(client)}
    )
    assert missing.status_code == 404


def test_a_body_that_is_not_json_or_too_deep_gets_400(make_client: ClientFactory) -> None:
    client = make_client()
    huge = b'{"kind": "polygon", "points": [[1e400, 1], [4, 2], [5, 1]], "keep_off": [4.5, 1.5]}'
    resp = client.post("/api/preview", content=huge)
    assert resp.status_code == 422 and "finite" in resp.json()["detail"]
    assert client.post("/api/preview", content=b"{nope").status_code == 400
    deep = b"[" * 20000 + b"]" * 20000
    client = make_client(max_body_bytes=100_000)
    assert client.post("/api/preview", content=deep).status_code == 400


# -- the faults of the border-store issue, item 5 ---------------------------------------------
def test_a_utf8_token_matches(make_client: ClientFactory) -> None:
    client = make_client(token="gehéim-✓")
    raw = {"Authorization": "Bearer gehéim-✓".encode()}
    assert client.get("/api/borders", headers=raw).status_code == 200
    page_style = {"Authorization": "Bearer pct:" + urllib.parse.quote("gehéim-✓")}
    assert client.get("/api/borders", headers=page_style).status_code == 200
    latin1 = {"Authorization": "Bearer gehéim-✓".encode().decode("latin-1").encode("latin-1")}
    assert client.get("/api/borders", headers=latin1).status_code == 200
    wrong = {"Authorization": "Bearer pct:" + urllib.parse.quote("geheim-✓")}
    assert client.get("/api/borders", headers=wrong).status_code == 401


@pytest.mark.parametrize(
    "host",
    ["[::1]evil.com", "[::1]evil.com:80", "localhost:80x", "127.0.0.1:", "[::1", "localhost.evil"],
)
def test_host_headers_that_only_start_like_loopback_are_refused(
    make_client: ClientFactory, host: str
) -> None:
    resp = make_client().get("/api/map", headers={"Host": host})
    assert resp.status_code == 421, host


def test_ids_the_page_must_encode_can_be_deleted_and_bad_ids_are_refused(world: World) -> None:
    awkward = ["x?y#z%25ü&a=b", "q" * 128, "..", "a;b+c"]
    square = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
    borders = [
        Border(bid, BorderKind.POLYGON, square + np.array([4.0 + i, 1.0]), (4.25 + i, 1.25))
        for i, bid in enumerate(awkward)
    ]
    save_borders(world.borders, borders, prior=world.prior)
    store = WebStore.open(world.prior, world.borders)
    client = TestClient(create_app(store), base_url="http://127.0.0.1")
    for bid in awkward:
        encoded = urllib.parse.quote(bid, safe="")  # as encodeURIComponent
        url = "/api/borders?id=" + encoded  # as the page does
        if bid != "..":  # a dot segment: clients drop it from a path; only the query form works
            path = client.patch(
                "/api/borders/" + encoded, json={"name": "n"}, headers={"If-Match": _etag(client)}
            )
            assert path.status_code == 200, (bid, path.text)
        resp = client.delete(url, headers={"If-Match": _etag(client)})
        assert resp.status_code == 200, (bid, resp.text)
        assert resp.json()["removed"]["id"] == bid
    assert client.get("/api/borders").json()["features"] == []
    store.close()
    for bad in ("a/b", "q" * 129, "a b"):
        with pytest.raises(BorderError):
            Border(bad, BorderKind.POLYGON, square, (2.0, 2.0))
