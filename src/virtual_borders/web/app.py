"""The Starlette app behind ``vborders serve``: a JSON API and one offline page.

API (all JSON errors are ``{"error": <short code>, "detail": <sentence>}``):

* ``GET /api/map``: size (cells and metres), resolution (m/cell), origin (m, rad), the known
  part of the image (``view_box``, image pixels) and the picture URLs;
* ``GET /api/map.png`` (the prior) and ``GET /api/posterior.png`` (prior + borders), one grey
  pixel per cell, the map's last row on top;
* ``GET /api/borders``: the layer as a GeoJSON FeatureCollection in map metres, with a strong
  ``ETag`` (hash of the borders file); ``If-None-Match`` with it gives 304;
* ``DELETE /api/borders/{id}`` and ``POST /api/borders/undo`` (removes the most recently
  taught border): both need ``If-Match`` with the current ETag (428 without, 412 when stale),
  answer ``{"removed": <feature properties>, "etag": ..., "borders": <collection>}``.

Who may do what: with no token, only a loopback listener is allowed (the CLI refuses any
other ``--host``) and the ``Host`` header must name the loopback (against DNS rebinding).
With a token, every ``/api`` request needs ``Authorization: Bearer <token>`` (401 otherwise),
except reads (GET/HEAD) when ``public_read`` is set. The page and its static files hold no
data and are served to anyone; the page sends the token it is given in the URL fragment
``#token=...``. Request bodies above ``max_body_bytes`` get 413.
"""

from __future__ import annotations

import hmac
import ipaddress
import json
import logging
import urllib.parse
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path

from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from virtual_borders.borders import AreaWarningConfig
from virtual_borders.errors import BorderError, BordersFileError, ConfigError, VirtualBordersError
from virtual_borders.store import (
    ChangeRefusedError,
    NothingToRedoError,
    NothingToUndoError,
    StaleRevisionError,
    StoreError,
    UnknownBorderError,
)
from virtual_borders.web.drawn import (
    MAX_NAME_CHARS,
    MAX_NOTE_CHARS,
    InvalidDrawingError,
    parse_drawn,
    parse_points,
    preview,
    text_field,
)
from virtual_borders.web.live import LiveConfig, LiveFeed
from virtual_borders.web.live_routes import live_routes
from virtual_borders.web.render import grid_png, known_view_box
from virtual_borders.web.store import Snapshot, StaleEtagError, WebError, WebStore

__all__ = ["STATIC_DIR", "WebConfig", "create_app", "is_loopback_host"]

STATIC_DIR = Path(__file__).resolve().parent / "static"
_LOG = logging.getLogger(__name__)
_LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1", "[::1]"})
_NO_STORE = {"Cache-Control": "no-cache"}
_SECURITY_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (
        b"content-security-policy",
        b"default-src 'self'; img-src 'self' blob: data:; style-src 'self'; "
        b"script-src 'self'; connect-src 'self'; frame-ancestors 'none'",
    ),
]


@dataclass(frozen=True)
class WebConfig:
    """Who may use the server, and how much they may send.

    Attributes:
        token: the bearer token every ``/api`` request must carry; None: no token (only
            allowed on a loopback listener; :func:`create_app` then checks the Host header).
        public_read: with a token, let GET/HEAD through without it.
        max_body_bytes: largest request body accepted, in bytes (larger: 413).
        poll_interval_s: how often the page asks for changes, in seconds.
        warning: when a drawn border's preview warns of a large keep-off area.
        live: the live teaching view's stream settings.
    """

    token: str | None = None
    public_read: bool = False
    max_body_bytes: int = 32768
    poll_interval_s: float = 1.0
    warning: AreaWarningConfig = field(default_factory=AreaWarningConfig)
    live: LiveConfig = field(default_factory=LiveConfig)

    def __post_init__(self) -> None:
        if self.token is not None and (not self.token or not self.token.isprintable()):
            raise ConfigError("the token must be a non-empty printable string")
        if self.max_body_bytes < 0:
            raise ConfigError(f"max_body_bytes must be >= 0, got {self.max_body_bytes}")
        if not 0.1 <= self.poll_interval_s <= 60.0:
            raise ConfigError(f"poll_interval_s must be in 0.1..60 s, got {self.poll_interval_s}")


def is_loopback_host(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    name = host.strip().lower().strip("[]")
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def error_response(status: int, code: str, detail: str, **headers: str) -> JSONResponse:
    """A JSON error ``{"error": code, "detail": detail}`` with HTTP ``status``."""
    return JSONResponse({"error": code, "detail": detail}, status_code=status, headers=headers)


class GuardMiddleware:
    """Host check, bearer token, body size limit and security headers, before any route."""

    def __init__(self, app: ASGIApp, config: WebConfig) -> None:
        self.app = app
        self.config = config

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        refusal = self._refusal(scope)
        if refusal is None:
            receive, refusal = await self._limited_body(scope, receive)
        send = _with_security_headers(send)
        if refusal is not None:
            await refusal(scope, receive, send)
            return
        await self.app(scope, receive, send)

    def _refusal(self, scope: Scope) -> Response | None:
        headers: dict[bytes, bytes] = {k.lower(): v for k, v in scope["headers"]}
        if self.config.token is None:
            host = _host_name(headers.get(b"host", b"").decode("latin-1"))
            if host is None or (host not in _LOOPBACK_NAMES and not is_loopback_host(host)):
                return error_response(421, "bad_host", "this server answers only to localhost")
            return None
        path: str = scope["path"]
        if not path.startswith("/api"):
            return None
        if self.config.public_read and scope["method"] in {"GET", "HEAD"}:
            return None
        # The header's bytes are compared with the token's UTF-8 bytes: a client sends a
        # non-ASCII token as UTF-8 (browsers' fetch refuses non-Latin-1 header values, so the
        # page sends such a token percent-encoded: see _token_bytes).
        auth = headers.get(b"authorization", b"")
        scheme, _, given = auth.partition(b" ")
        if scheme.lower() != b"bearer" or not _token_matches(
            given.strip(), self.config.token.encode("utf-8")
        ):
            return error_response(
                401,
                "unauthorized",
                "send Authorization: Bearer <token>",
                **{"WWW-Authenticate": 'Bearer realm="vborders"'},
            )
        return None

    async def _limited_body(
        self, scope: Scope, receive: Receive
    ) -> tuple[Receive, Response | None]:
        """Read the whole body up front (at most ``max_body_bytes``) and replay it."""
        limit = self.config.max_body_bytes
        too_big = error_response(413, "body_too_large", f"request bodies are limited to {limit} B")
        for key, value in scope["headers"]:
            if key == b"content-length":
                try:
                    if int(value) > limit:
                        return receive, too_big
                except ValueError:
                    return receive, error_response(400, "bad_request", "bad Content-Length")
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > limit:
                return receive, too_big
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        return replay, None


def _host_name(host_header: str) -> str | None:
    """The lower-case name of a ``Host`` header without its port (``[::1]:80`` -> ``[::1]``);
    None when the header is not ``name``, ``name:port``, ``[v6]`` or ``[v6]:port`` (such as
    ``[::1]evil.com``, which a lax split would take for ``[::1]``)."""
    host = host_header.strip().lower()
    if host.startswith("["):
        name, bracket, rest = host.partition("]")
        if not bracket or (rest and not (rest.startswith(":") and rest[1:].isdigit())):
            return None
        return name + "]"
    if host.count(":") == 1:
        name, _, port = host.partition(":")
        return name if port.isdigit() else None
    return host


def _token_matches(given: bytes, token: bytes) -> bool:
    """The token a client sent is ``token``: as raw (UTF-8) bytes, or, as the page sends a
    non-ASCII token, ``pct:<percent-encoded UTF-8>`` (fetch refuses non-Latin-1 headers)."""
    raw = hmac.compare_digest(given, token)
    decoded = given.startswith(b"pct:") and hmac.compare_digest(
        urllib.parse.unquote_to_bytes(given[4:].decode("ascii", "replace")), token
    )
    return raw or decoded


def _with_security_headers(send: Send) -> Send:
    async def wrapped(message: Message) -> None:
        if message["type"] == "http.response.start":
            message["headers"] = [*message.get("headers", []), *_SECURITY_HEADERS]
        await send(message)

    return wrapped


def _etag_matches(header: str | None, etag: str) -> bool:
    """True when an ``If-None-Match`` list names ``etag`` (weak comparison) or is ``*``."""
    if not header:
        return False
    tags = [t.strip() for t in header.split(",")]
    return "*" in tags or any(t.removeprefix("W/") == etag for t in tags)


def _if_match(request: Request) -> str:
    """The single strong ETag of ``If-Match``; raises 428 when it is missing."""
    value = request.headers.get("if-match")
    if not value:
        raise HTTPException(428, "send If-Match with the ETag of GET /api/borders")
    return value.strip()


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
            headers=_NO_STORE,
        )

    def map_png(request: Request) -> Response:
        return Response(prior_png, media_type="image/png", headers={"Cache-Control": "max-age=60"})

    def posterior_png(request: Request) -> Response:
        snap = store.snapshot()
        if _etag_matches(request.headers.get("if-none-match"), snap.etag):
            return Response(status_code=304, headers={"ETag": snap.etag, **_NO_STORE})
        return Response(
            snap.posterior_png(), media_type="image/png", headers={"ETag": snap.etag, **_NO_STORE}
        )

    def list_borders(request: Request) -> Response:
        etag = store.current_etag()
        if _etag_matches(request.headers.get("if-none-match"), etag):
            return Response(status_code=304, headers={"ETag": etag, **_NO_STORE})
        snap = store.snapshot()
        return JSONResponse(snap.geojson, headers={"ETag": snap.etag, **_NO_STORE})

    async def preview_border(request: Request) -> Response:
        drawn = parse_drawn(await _json_body(request))
        shown = preview(store.snapshot().layer, drawn, cfg.warning)
        return JSONResponse(shown.to_json(store.snapshot().layer, cfg.warning), headers=_NO_STORE)

    async def create_border(request: Request) -> Response:
        if_match = _if_match(request)
        drawn = parse_drawn(await _json_body(request))
        snap = store.snapshot()
        if snap.etag != if_match:  # drawn on another version: 412 before judging it
            raise StaleEtagError(if_match, snap.etag)
        shown = preview(snap.layer, drawn, cfg.warning)
        added, after = store.add(shown.border, drawn.name, if_match)
        body = _edit_body("added", {"id": added.id, "name": added.name}, after)
        body["preview"] = shown.to_json(snap.layer, cfg.warning)
        return JSONResponse(body, status_code=201, headers={"ETag": after.etag, **_NO_STORE})

    async def patch_border(request: Request) -> Response:
        border_id = _border_id(request)
        if_match = _if_match(request)
        body = await _json_body(request)
        if not isinstance(body, dict):
            raise InvalidDrawingError("the body must be a JSON object")
        name = text_field(body, "name", MAX_NAME_CHARS)
        note = text_field(body, "note", MAX_NOTE_CHARS)
        points = parse_points(body["points"]) if "points" in body else None
        if name is None and note is None and points is None:
            raise InvalidDrawingError("send name, note or points")
        changed, after = store.update(border_id, if_match, name=name, note=note, points=points)
        return _edit_response("changed", {"id": changed.id, "name": changed.name}, after)

    def delete_border(request: Request) -> Response:
        border_id = _border_id(request)
        removed, snap = store.remove(border_id, _if_match(request))
        return _edit_response("removed", {"id": removed.id, "name": removed.name}, snap)

    def undo(request: Request) -> Response:
        what, snap = store.undo(_if_match(request))
        return _edit_response("undone", what, snap)

    def redo(request: Request) -> Response:
        what, snap = store.redo(_if_match(request))
        return _edit_response("redone", what, snap)

    def index(request: Request) -> Response:
        return FileResponse(STATIC_DIR / "index.html", headers=_NO_STORE)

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
    app = Starlette(routes=routes, exception_handlers=_EXCEPTION_HANDLERS)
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


async def _json_body(request: Request) -> object:
    """The request's JSON body; 400 when it is not JSON (or nested absurdly deep)."""
    raw = await request.body()
    try:
        body: object = json.loads(raw)
    except (ValueError, RecursionError):
        raise HTTPException(400, "the body must be JSON") from None
    return body


def _edit_body(what: str, change: dict[str, object], snap: Snapshot) -> dict[str, object]:
    """``{what: change, "etag": ..., "borders": <collection>}``: the answer to a change."""
    return {what: change, "etag": snap.etag, "borders": snap.geojson}


def _edit_response(what: str, change: dict[str, object], snap: Snapshot) -> Response:
    return JSONResponse(_edit_body(what, change, snap), headers={"ETag": snap.etag, **_NO_STORE})


_REASONS = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    409: "conflict",
    412: "precondition_failed",
    422: "invalid_border",
    413: "body_too_large",
    428: "precondition_required",
}


async def _http_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, HTTPException)
    code = _REASONS.get(exc.status_code, "error")
    headers = dict(exc.headers or {})
    return error_response(exc.status_code, code, str(exc.detail), **headers)


#: The domain errors' answers, first match wins: (error type, HTTP status, error code).
_DOMAIN_ERRORS: tuple[tuple[type[VirtualBordersError], int, str], ...] = (
    (InvalidDrawingError, 422, "invalid_border"),
    (StaleRevisionError, 412, "precondition_failed"),
    (UnknownBorderError, 404, "not_found"),
    (NothingToUndoError, 409, "nothing_to_undo"),
    (NothingToRedoError, 409, "nothing_to_redo"),
    (ChangeRefusedError, 409, "refused"),
    (WebError, 422, "invalid_border"),
    (BorderError, 422, "invalid_border"),
    (BordersFileError, 409, "borders_file"),
)


async def _domain_error(request: Request, exc: Exception) -> Response:
    if isinstance(exc, StaleEtagError):
        return error_response(412, "precondition_failed", str(exc), ETag=exc.current)
    # a store error's reason, without the store's path
    detail = exc.reason if isinstance(exc, StoreError) else str(exc)
    for kind, status, code in _DOMAIN_ERRORS:
        if isinstance(exc, kind):
            return error_response(status, code, detail)
    return error_response(400, "bad_request", detail)


async def _server_error(request: Request, exc: Exception) -> Response:
    _LOG.exception("unexpected error on %s %s", request.method, request.url.path)
    return error_response(500, "internal", "unexpected server error (see the server log)")


_EXCEPTION_HANDLERS: dict[
    type[Exception] | int, Callable[[Request, Exception], Awaitable[Response]]
] = {
    HTTPException: _http_error,
    VirtualBordersError: _domain_error,
    Exception: _server_error,
}
