"""The JSON API of ``vborders serve``: listing, removal, undo, versions, errors, access."""

from __future__ import annotations

import io
import re
import threading
from collections.abc import Iterator

import numpy as np
import pytest
import shapely
from PIL import Image
from shapely.geometry import shape

from tests.web.conftest import ClientFactory, World
from virtual_borders.borders import BorderLayer, load_borders, save_borders
from virtual_borders.maps.io import load_map
from virtual_borders.store import BorderStore, read_stamp, store_path_for
from virtual_borders.web import StaleEtagError, WebStore, etag_of, output_paths

# Known answers for the room of conftest (0.1 m cells, 0.01 m2 each): b1 keeps off its
# 2 m x 2 m square plus the line cells (20..21 cells a side); b2 the room right of x = 5.5 m:
# columns 55..78 (one column either way) times rows 1..48.
B1_AREA_RANGE_M2 = (4.0, 4.45)
B2_AREA_RANGE_M2 = (11.0, 12.0)


def current_etag(world: World) -> str:
    """The ETag of the store's current revision, read as another process would."""
    with BorderStore.open(store_path_for(world.borders), world.prior, create=False) as store:
        return etag_of(store.store_id, store.revision)


def assert_files_consistent(world: World, expected_ids: list[str]) -> None:
    """The borders file holds ``expected_ids``; posterior and keep-out maps match them."""
    borders = load_borders(world.borders)
    assert [b.id for b in borders] == expected_ids
    layer = BorderLayer(world.prior, borders)
    paths = output_paths(world.borders)
    stamp = read_stamp(paths["keepout"])
    assert stamp is not None and etag_of(stamp.store_id, stamp.revision) == current_etag(world)
    assert load_map(paths["posterior"]) == layer.posterior
    keepout = load_map(paths["keepout"])
    assert keepout.same_geometry(world.prior)
    assert np.array_equal(keepout.cells, np.where(layer.keep_off_mask(), 100, 0))


def test_map_info_gives_size_resolution_origin(make_client: ClientFactory) -> None:
    body = make_client().get("/api/map").json()
    assert (body["width"], body["height"]) == (80, 50)
    assert body["resolution_m"] == pytest.approx(0.1)
    assert body["size_m"] == pytest.approx([8.0, 5.0])
    assert body["origin"] == {"x": 0.0, "y": 0.0, "yaw_rad": 0.0}
    assert body["view_box"] == [0, 0, 80, 50]
    assert body["files"] == {
        "borders": "room.borders.geojson",
        "posterior": "room.borders-maps/map.yaml",
        "keepout": "room.borders-maps/keepout.yaml",
    }


def test_map_png_is_the_prior_one_pixel_per_cell(make_client: ClientFactory) -> None:
    resp = make_client().get("/api/map.png")
    assert resp.status_code == 200
    assert resp.headers["content-type"] == "image/png"
    pixels = np.asarray(Image.open(io.BytesIO(resp.content)))
    assert pixels.shape == (50, 80)
    assert pixels[0, 0] == 0 and pixels[25, 40] == 254


def test_listing_gives_both_borders_with_their_areas(
    make_client: ClientFactory, world: World
) -> None:
    resp = make_client().get("/api/borders")
    assert resp.status_code == 200
    assert resp.headers["etag"] == current_etag(world)
    body = resp.json()
    assert body["type"] == "FeatureCollection"
    features = body["features"]
    assert [f["id"] for f in features] == ["b1", "b2"]
    assert [f["properties"]["kind"] for f in features] == ["polygon", "separating"]
    assert [f["geometry"]["type"] for f in features] == ["Polygon", "LineString"]
    ring = features[0]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring) == 5
    assert features[0]["properties"]["length_m"] == pytest.approx(8.0)
    assert features[1]["properties"]["length_m"] == pytest.approx(2.0)
    layer = BorderLayer(world.prior, load_borders(world.borders))
    for feature, result, (low, high) in zip(
        features, layer.results, [B1_AREA_RANGE_M2, B2_AREA_RANGE_M2], strict=True
    ):
        area = feature["properties"]["keep_off_area_m2"]
        assert area == pytest.approx(result.keep_off_area_m2, abs=1e-3)
        assert low <= area <= high
        outline = shape(feature["properties"]["keep_off_area"])
        assert outline.area == pytest.approx(area, abs=0.05)
        ax, ay = feature["properties"]["keep_off"]
        assert outline.contains(shapely.Point(ax, ay))
    drawn = features[1]["properties"]["drawn_line"]["coordinates"]
    assert drawn[0][1] < 0.2 and drawn[-1][1] > 4.8  # the separating line reaches the walls
    assert body["properties"]["count"] == 2


def test_if_none_match_gives_304_until_the_file_changes(
    make_client: ClientFactory, world: World
) -> None:
    client = make_client()
    etag = client.get("/api/borders").headers["etag"]
    again = client.get("/api/borders", headers={"If-None-Match": etag})
    assert again.status_code == 304 and again.content == b""
    # A change made elsewhere (the CLI, the robot) shows as a new version.
    save_borders(world.borders, load_borders(world.borders)[1:], prior=world.prior)
    changed = client.get("/api/borders", headers={"If-None-Match": etag})
    assert changed.status_code == 200
    assert changed.headers["etag"] != etag
    assert [f["id"] for f in changed.json()["features"]] == ["b2"]


def test_remove_then_undo_brings_it_back_and_redo_removes_it_again(
    make_client: ClientFactory, world: World
) -> None:
    client = make_client()
    etag = client.get("/api/borders").headers["etag"]
    resp = client.delete("/api/borders/b1", headers={"If-Match": etag})
    assert resp.status_code == 200, resp.text
    body = resp.json()
    assert body["removed"] == {"id": "b1", "name": "b1"}
    assert [f["id"] for f in body["borders"]["features"]] == ["b2"]
    assert body["etag"] == resp.headers["etag"] == current_etag(world) != etag
    assert body["borders"]["properties"]["can_undo"] is True
    assert_files_consistent(world, ["b2"])
    assert [f["id"] for f in client.get("/api/borders").json()["features"]] == ["b2"]

    resp = client.post("/api/borders/undo", headers={"If-Match": body["etag"]})
    assert resp.status_code == 200, resp.text
    undone = resp.json()
    assert undone["undone"]["id"] == "b1" and undone["undone"]["kind"] == "remove"
    assert [f["id"] for f in undone["borders"]["features"]] == ["b1", "b2"]  # at its place
    assert undone["borders"]["properties"]["can_redo"] is True
    assert_files_consistent(world, ["b1", "b2"])

    resp = client.post("/api/borders/redo", headers={"If-Match": undone["etag"]})
    assert resp.status_code == 200, resp.text
    assert resp.json()["redone"]["kind"] == "remove"
    assert_files_consistent(world, ["b2"])
    # Redo of nothing is a conflict, not a crash.
    empty = client.post("/api/borders/redo", headers={"If-Match": current_etag(world)})
    assert empty.status_code == 409 and empty.json()["error"] == "nothing_to_redo"


def test_history_names_the_web_as_the_author(make_client: ClientFactory, world: World) -> None:
    client = make_client()
    etag = client.get("/api/borders").headers["etag"]
    assert client.delete("/api/borders/b2", headers={"If-Match": etag}).status_code == 200
    with BorderStore.open(store_path_for(world.borders), world.prior, create=False) as store:
        last = store.history()[-1]
    assert (last.kind.value, last.author.value, last.border_ids) == ("remove", "web", ("b2",))


def test_stale_etag_gets_412_and_changes_nothing(make_client: ClientFactory, world: World) -> None:
    client = make_client()
    old = current_etag(world)
    assert client.delete("/api/borders/b1", headers={"If-Match": old}).status_code == 200
    before = world.borders.read_bytes()
    stale = client.delete("/api/borders/b2", headers={"If-Match": old})
    assert stale.status_code == 412
    assert stale.json()["error"] == "precondition_failed"
    assert stale.headers["etag"] == current_etag(world) != old
    assert client.post("/api/borders/undo", headers={"If-Match": old}).status_code == 412
    assert world.borders.read_bytes() == before
    assert_files_consistent(world, ["b2"])


def test_edit_without_if_match_gets_428(make_client: ClientFactory, world: World) -> None:
    client = make_client()
    before = world.borders.read_bytes()
    for resp in (client.delete("/api/borders/b1"), client.post("/api/borders/undo")):
        assert resp.status_code == 428
        assert resp.json()["error"] == "precondition_required"
    assert world.borders.read_bytes() == before


@pytest.mark.parametrize("border_id", ["nope", "b1%20", "%00", "x" * 300, "b1%2Fb2"])
def test_unknown_or_bad_id_gets_404(
    make_client: ClientFactory, world: World, border_id: str
) -> None:
    client = make_client()  # opening the store stamps the file with it
    before = world.borders.read_bytes()
    resp = client.delete(f"/api/borders/{border_id}", headers={"If-Match": current_etag(world)})
    assert resp.status_code == 404
    assert resp.json()["error"] == "not_found"
    assert world.borders.read_bytes() == before


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("PUT", "/api/borders"),
        ("POST", "/api/borders/b1"),
        ("DELETE", "/api/map"),
        ("GET", "/api/borders/undo"),
        ("POST", "/api/map.png"),
    ],
)
def test_bad_method_gets_405_json(make_client: ClientFactory, method: str, path: str) -> None:
    resp = make_client().request(method, path)
    assert resp.status_code == 405
    assert resp.json()["error"] == "method_not_allowed"


def test_unknown_path_gets_404_json(make_client: ClientFactory) -> None:
    resp = make_client().get("/api/nothing-here")
    assert resp.status_code == 404
    assert resp.json()["error"] == "not_found"


def test_oversized_body_gets_413(make_client: ClientFactory, world: World) -> None:
    client = make_client(max_body_bytes=1024)
    before = world.borders.read_bytes()
    headers = {"If-Match": current_etag(world)}
    resp = client.post("/api/borders/undo", headers=headers, content=b"x" * 5000)
    assert resp.status_code == 413 and resp.json()["error"] == "body_too_large"

    def chunks() -> Iterator[bytes]:  # no Content-Length: counted while read
        yield from (b"y" * 512 for _ in range(4))

    resp = client.post("/api/borders/undo", headers=headers, content=chunks())
    assert resp.status_code == 413
    assert world.borders.read_bytes() == before
    small = client.post("/api/borders/undo", headers=headers, content=b"{}")
    assert small.status_code == 200


def test_token_is_required_on_every_api_request(make_client: ClientFactory, world: World) -> None:
    client = make_client(token="s3cret")
    for resp in (
        client.get("/api/borders"),
        client.get("/api/map.png"),
        client.get("/api/borders", headers={"Authorization": "Bearer wrong"}),
        client.get("/api/borders", headers={"Authorization": "Basic s3cret"}),
        client.delete("/api/borders/b1", headers={"If-Match": current_etag(world)}),
    ):
        assert resp.status_code == 401
        assert resp.json()["error"] == "unauthorized"
        assert resp.headers["www-authenticate"].startswith("Bearer")
    assert_files_consistent_ids = [b.id for b in load_borders(world.borders)]
    assert assert_files_consistent_ids == ["b1", "b2"]
    auth = {"Authorization": "Bearer s3cret"}
    assert client.get("/api/borders", headers=auth).status_code == 200
    # The page itself holds no data; it asks for the token and sends it.
    page = client.get("/")
    assert page.status_code == 200 and "Virtual borders" in page.text


def test_public_read_opens_reads_only(make_client: ClientFactory, world: World) -> None:
    client = make_client(token="s3cret", public_read=True)
    etag = client.get("/api/borders").headers["etag"]
    assert client.get("/api/posterior.png").status_code == 200
    assert client.delete("/api/borders/b1", headers={"If-Match": etag}).status_code == 401
    assert client.post("/api/borders/undo", headers={"If-Match": etag}).status_code == 401
    auth = {"Authorization": "Bearer s3cret", "If-Match": etag}
    assert client.delete("/api/borders/b1", headers=auth).status_code == 200
    assert_files_consistent(world, ["b2"])


def test_without_token_only_localhost_names_are_served(make_client: ClientFactory) -> None:
    client = make_client()
    assert client.get("/api/map", headers={"Host": "127.0.0.1:8080"}).status_code == 200
    assert client.get("/api/map", headers={"Host": "localhost:8080"}).status_code == 200
    assert client.get("/api/map", headers={"Host": "[::1]:8080"}).status_code == 200
    rebound = client.get("/api/map", headers={"Host": "attacker.example:8080"})
    assert rebound.status_code == 421 and rebound.json()["error"] == "bad_host"


def test_corrupt_borders_file_is_a_json_409_not_a_500(
    make_client: ClientFactory, world: World
) -> None:
    client = make_client()
    world.borders.write_text("{not json", encoding="utf-8")
    resp = client.get("/api/borders")
    assert resp.status_code == 409
    assert resp.json()["error"] == "borders_file"
    assert "not valid JSON" in resp.json()["detail"]
    edit = client.delete("/api/borders/b1", headers={"If-Match": current_etag(world)})
    assert edit.status_code == 409
    assert world.borders.read_text(encoding="utf-8") == "{not json"


def test_missing_borders_file_is_an_empty_layer(make_client: ClientFactory, world: World) -> None:
    world.borders.unlink()
    resp = make_client().get("/api/borders")
    assert resp.status_code == 200
    assert resp.json()["features"] == []
    assert resp.headers["etag"].endswith('-r0"')


def test_posterior_png_shows_the_keep_off_areas(make_client: ClientFactory) -> None:
    client = make_client()
    prior = np.asarray(Image.open(io.BytesIO(client.get("/api/map.png").content)))
    post = np.asarray(Image.open(io.BytesIO(client.get("/api/posterior.png").content)))
    # (2, 2) m is cell (20, 20); the picture's row is 49 - 20 (map's last row on top).
    assert prior[29, 20] == 254 and post[29, 20] == 0
    # (4.5, 2.5) m lies between the borders: free in both.
    assert prior[24, 45] == 254 and post[24, 45] == 254
    # (7, 2.5) m lies right of the separating line.
    assert post[24, 70] == 0


def test_static_files_and_security_headers(make_client: ClientFactory) -> None:
    client = make_client()
    js = client.get("/static/app.js")
    assert js.status_code == 200 and "javascript" in js.headers["content-type"]
    assert client.get("/static/style.css").status_code == 200
    headers = client.get("/").headers
    assert "default-src 'self'" in headers["content-security-policy"]
    assert headers["x-content-type-options"] == "nosniff"
    assert client.get("/static/../app.py").status_code == 404
    # no internet needed: every script, style sheet and icon of the page is served from here
    refs = re.findall(r'(?:src|href)="([^"]+)"', client.get("/").text)
    assert "/static/keyboard.js" in refs
    assert all(r.startswith(("/static/", "data:")) for r in refs), refs
    assert all(client.get(r).status_code == 200 for r in refs if r.startswith("/"))


def test_two_edits_at_once_cannot_both_win(world: World) -> None:
    store = WebStore.open(world.prior, world.borders)
    etag = store.snapshot().etag
    outcomes: list[str] = []
    barrier = threading.Barrier(2)

    def edit(border_id: str) -> None:
        barrier.wait()
        try:
            store.remove(border_id, etag)
            outcomes.append("ok")
        except StaleEtagError:
            outcomes.append("stale")

    threads = [threading.Thread(target=edit, args=(b,)) for b in ("b1", "b2")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == ["ok", "stale"]
    assert len(load_borders(world.borders)) == 1
    store.close()
