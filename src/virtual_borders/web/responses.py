"""The web app's answers: JSON bodies of changes, ETag preconditions, and every error as
``{"error": <short code>, "detail": <sentence>}`` (:data:`EXCEPTION_HANDLERS`: HTTP errors,
the domain errors of the store and of drawing, and a 500 for anything else, logged).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Awaitable, Callable

from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import JSONResponse, Response

from virtual_borders.errors import BorderError, BordersFileError, VirtualBordersError
from virtual_borders.store import (
    ChangeRefusedError,
    NothingToRedoError,
    NothingToUndoError,
    StaleRevisionError,
    StoreError,
    UnknownBorderError,
)
from virtual_borders.web.drawn import InvalidDrawingError
from virtual_borders.web.guard import error_response
from virtual_borders.web.store import Snapshot, StaleEtagError, WebError

__all__ = [
    "EXCEPTION_HANDLERS",
    "NO_STORE",
    "edit_body",
    "edit_response",
    "etag_matches",
    "if_match",
    "json_body",
]

_LOG = logging.getLogger("virtual_borders.web.app")
NO_STORE = {"Cache-Control": "no-cache"}


def etag_matches(header: str | None, etag: str) -> bool:
    """True when an ``If-None-Match`` list names ``etag`` (weak comparison) or is ``*``."""
    if not header:
        return False
    tags = [t.strip() for t in header.split(",")]
    return "*" in tags or any(t.removeprefix("W/") == etag for t in tags)


def if_match(request: Request) -> str:
    """The single strong ETag of ``If-Match``; raises 428 when it is missing."""
    value = request.headers.get("if-match")
    if not value:
        raise HTTPException(428, "send If-Match with the ETag of GET /api/borders")
    return value.strip()


async def json_body(request: Request) -> object:
    """The request's JSON body; 400 when it is not JSON (or nested absurdly deep)."""
    raw = await request.body()
    try:
        body: object = json.loads(raw)
    except (ValueError, RecursionError):
        raise HTTPException(400, "the body must be JSON") from None
    return body


def edit_body(what: str, change: dict[str, object], snap: Snapshot) -> dict[str, object]:
    """``{what: change, "etag": ..., "borders": <collection>}``: the answer to a change."""
    return {what: change, "etag": snap.etag, "borders": snap.geojson}


def edit_response(what: str, change: dict[str, object], snap: Snapshot) -> Response:
    return JSONResponse(edit_body(what, change, snap), headers={"ETag": snap.etag, **NO_STORE})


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


EXCEPTION_HANDLERS: dict[
    type[Exception] | int, Callable[[Request, Exception], Awaitable[Response]]
] = {
    HTTPException: _http_error,
    VirtualBordersError: _domain_error,
    Exception: _server_error,
}
