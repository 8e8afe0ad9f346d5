"""The Starlette app behind ``vborders serve``: a JSON API and one offline page.

API (all JSON errors are ``{"error": <short code>, "detail": <sentence>}``):

* ``GET /api/map``: size (cells and metres), resolution (m/cell), origin (m, rad), the known
  part of the image (``view_box``, image pixels) and the picture URLs;
* ``GET /api/map.png`` (the prior) and ``GET /api/posterior.png`` (prior + borders), one grey
  pixel per cell, the map's last row on top;
* ``GET /api/borders``: the layer as a GeoJSON FeatureCollection in map metres (each border's
  ``id``, ``name``, ``note``, ``kind``, keep-off outline), with a strong ``ETag`` (the store
  revision); ``If-None-Match`` with it gives 304;
* ``POST /api/preview`` (a drawn border: ``kind``, ``points``, ``keep_off``): its keep-off
  area, share of the free space, outline and warning, without saving;
* ``POST /api/borders`` (the same and ``name``), ``PATCH /api/borders?id=ID`` (or
  ``/api/borders/ID``; ``name``, ``note`` or ``points``), ``DELETE`` the same, ``POST
  /api/borders/undo`` and ``/redo`` (the last change of any kind): all need ``If-Match`` with
  the current ETag (428 without, 412 when stale) and answer ``{<what>: ..., "etag": ...,
  "borders": <collection>}``; 422 for a border that cannot be made;
* with a live feed, ``GET /api/live`` (Server-Sent Events) and ``GET /api/live/eyes.jpg``
  (:mod:`virtual_borders.web.live_routes`).

Who may use it: :mod:`virtual_borders.web.guard`; the answers and errors:
:mod:`virtual_borders.web.responses`.
"""

from __future__ import annotations

import urllib.parse
from pathlib import Path

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from virtual_borders.web.drawn import (
    MAX_NAME_CHARS,
    MAX_NOTE_CHARS,
    InvalidDrawingError,
    parse_drawn,
    parse_points,
    preview,
    text_field,
)
from virtual_borders.web.guard import GuardMiddleware, WebConfig, is_loopback_host
from virtual_borders.web.live import LiveFeed
from virtual_borders.web.live_routes import live_routes
from virtual_borders.web.render import grid_png, known_view_box
from virtual_borders.web.responses import (
    EXCEPTION_HANDLERS,
    NO_STORE,
    edit_body,
    edit_response,
    etag_matches,
    if_match,
    json_body,
)
from virtual_borders.web.store import StaleEtagError, WebStore

__all__ = ["STATIC_DIR", "WebConfig", "create_app", "is_loopback_host"]

STATIC_DIR = Path(__file__).resolve().parent / "static"


def create_app(
    store: WebStore,
    config: WebConfig | None = None,
    map_name: str = "",
    live: LiveFeed | None = None,
) -> Starlette:
    """The ASGI app serving ``store``'s prior map and borders under ``config``; ``live`` (a
    :class:`~virtual_borders.web.live.LiveFeed`) adds the live teaching view."""
    cfg = config if config is not None else WebConfig()
    prior_png = grid_png(store.prior)
    grid = store.prior

    def map_info(request: Request) -> Response:
        x, y, w, h = known_view_box(grid)
        return JSONResponse(
            {
                "name": map_name,
                "width": grid.width,
                "height": grid.height,
                "resolution_m": grid.resolution,
                "size_m": list(grid.size_m),
                "origin": {"x": grid.origin.x, "y": grid.origin.y, "yaw_rad": grid.origin.yaw},
                "view_box": [x, y, w, h],
                "image": "/api/map.png",
                "posterior_image": "/api/posterior.png",
                "borders": "/api/borders",
                "poll_interval_s": cfg.poll_interval_s,
                "max_free_share": cfg.warning.max_free_share,
                "live": live is not None,
                "files": {
                    k: _shown(p, store.borders_path.parent) for k, p in store.paths().items()
                },
            },
            headers=NO_STORE,
        )

    def map_png(request: Request) -> Response:
        return Response(prior_png, media_type="image/png", headers={"Cache-Control": "max-age=60"})

    def posterior_png(request: Request) -> Response:
        snap = store.snapshot()
        if etag_matches(request.headers.get("if-none-match"), snap.etag):
            return Response(status_code=304, headers={"ETag": snap.etag, **NO_STORE})
        return Response(
            snap.posterior_png(), media_type="image/png", headers={"ETag": snap.etag, **NO_STORE}
        )

    def list_borders(request: Request) -> Response:
        etag = store.current_etag()
        if etag_matches(request.headers.get("if-none-match"), etag):
            return Response(status_code=304, headers={"ETag": etag, **NO_STORE})
        snap = store.snapshot()
        return JSONResponse(snap.geojson, headers={"ETag": snap.etag, **NO_STORE})

    async def preview_border(request: Request) -> Response:
        drawn = parse_drawn(await json_body(request))
        shown = preview(store.snapshot().layer, drawn, cfg.warning)
        return JSONResponse(shown.to_json(store.snapshot().layer, cfg.warning), headers=NO_STORE)

    async def create_border(request: Request) -> Response:
        expected = if_match(request)
        drawn = parse_drawn(await json_body(request))
        snap = store.snapshot()
        if snap.etag != expected:  # drawn on another version: 412 before judging it
            raise StaleEtagError(expected, snap.etag)
        shown = preview(snap.layer, drawn, cfg.warning)
        added, after = store.add(shown.border, drawn.name, expected)
        body = edit_body("added", {"id": added.id, "name": added.name}, after)
        body["preview"] = shown.to_json(snap.layer, cfg.warning)
        return JSONResponse(body, status_code=201, headers={"ETag": after.etag, **NO_STORE})

    async def patch_border(request: Request) -> Response:
        border_id = _border_id(request)
        expected = if_match(request)
        body = await json_body(request)
        if not isinstance(body, dict):
            raise InvalidDrawingError("the body must be a JSON object")
        name = text_field(body, "name", MAX_NAME_CHARS)
        note = text_field(body, "note", MAX_NOTE_CHARS)
        points = parse_points(body["points"]) if "points" in body else None
        if name is None and note is None and points is None:
            raise InvalidDrawingError("send name, note or points")
        changed, after = store.update(border_id, expected, name=name, note=note, points=points)
        return edit_response("changed", {"id": changed.id, "name": changed.name}, after)

    def delete_border(request: Request) -> Response:
        border_id = _border_id(request)
        removed, snap = store.remove(border_id, if_match(request))
        return edit_response("removed", {"id": removed.id, "name": removed.name}, snap)

    def undo(request: Request) -> Response:
        what, snap = store.undo(if_match(request))
        return edit_response("undone", what, snap)

    def redo(request: Request) -> Response:
        what, snap = store.redo(if_match(request))
        return edit_response("redone", what, snap)

    def index(request: Request) -> Response:
        return FileResponse(STATIC_DIR / "index.html", headers=NO_STORE)

    routes = [
        Route("/", index, methods=["GET"]),
        Route("/api/map", map_info, methods=["GET"]),
        Route("/api/map.png", map_png, methods=["GET"]),
        Route("/api/posterior.png", posterior_png, methods=["GET"]),
        Route("/api/preview", preview_border, methods=["POST"]),
        Route("/api/borders", list_borders, methods=["GET"]),
        Route("/api/borders", create_border, methods=["POST"]),
        Route("/api/borders", delete_border, methods=["DELETE"]),
        Route("/api/borders", patch_border, methods=["PATCH"]),
        Route("/api/borders/undo", undo, methods=["POST"]),
        Route("/api/borders/redo", redo, methods=["POST"]),
        # ``:path`` so that an id holding an encoded "/" still reaches the handler
        Route("/api/borders/{border_id:path}", delete_border, methods=["DELETE"]),
        Route("/api/borders/{border_id:path}", patch_border, methods=["PATCH"]),
        *(live_routes(live, store, cfg.live) if live is not None else []),
        Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
    ]
    app = Starlette(routes=routes, exception_handlers=EXCEPTION_HANDLERS)
    app.add_middleware(GuardMiddleware, config=cfg)
    return app


_BORDER_PREFIX = "/api/borders/"


def _border_id(request: Request) -> str:
    """The border id of ``/api/borders?id=ID`` or ``/api/borders/{ID}``.

    The path form is percent-decoded exactly once from the raw path (an id may hold ``%``,
    ``?``, ``#`` or non-ASCII letters, which the page encodes with ``encodeURIComponent``).
    The query form also reaches ids that no URL path can carry: ``.`` and ``..`` are dot
    segments, which browsers and HTTP clients remove before sending; the page uses it.
    """
    if "border_id" not in request.path_params:
        query_id = request.query_params.get("id")
        if not query_id:
            raise HTTPException(400, "name the border: /api/borders?id=ID")
        return query_id
    raw: object = request.scope.get("raw_path")
    if isinstance(raw, bytes):
        text = raw.decode("latin-1")
        if text.startswith(_BORDER_PREFIX):
            return urllib.parse.unquote(text[len(_BORDER_PREFIX) :], errors="strict")
    border_id: str = request.path_params["border_id"]
    return border_id


def _shown(path: Path, base: Path) -> str:
    """``path`` relative to ``base`` when it lies inside it, else its name (no full paths)."""
    try:
        return path.relative_to(base).as_posix()
    except ValueError:
        return path.name
