"""Who may use the web app: the Host check, the bearer token, the body size limit and the
security headers, applied before any route (:class:`GuardMiddleware`), and their settings
(:class:`WebConfig`).

With no token, only a loopback listener is allowed (the CLI refuses any other ``--host``) and
the ``Host`` header must name the loopback (against DNS rebinding). With a token, every
``/api`` request needs ``Authorization: Bearer <token>`` (401 otherwise), except reads
(GET/HEAD) when ``public_read`` is set. The page and its static files hold no data and are
served to anyone; the page sends the token it is given in the URL fragment ``#token=...``.
Request bodies above ``max_body_bytes`` get 413.
"""

from __future__ import annotations

import hmac
import ipaddress
import urllib.parse
from dataclasses import dataclass, field

from starlette.responses import JSONResponse, Response
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from virtual_borders.borders import AreaWarningConfig
from virtual_borders.errors import ConfigError
from virtual_borders.web.live import LiveConfig

__all__ = ["GuardMiddleware", "WebConfig", "error_response", "is_loopback_host"]

_LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1", "[::1]"})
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
