"""The live teaching view's routes: ``GET /api/live`` (Server-Sent Events) and
``GET /api/live/eyes.jpg`` (the newest camera frame with the borders drawn in).

``/api/live`` sends one ``data:`` line of JSON (:func:`~virtual_borders.web.live.update_json`)
whenever the feed has a newer update, at most ``stream_rate_hz`` times a second, and a comment
line after ``heartbeat_s`` of silence (so proxies and the page know the stream is alive), and
ends when the feed is closed (so a server can shut down without cutting streams off). The
page reads it with ``fetch`` (which, unlike ``EventSource``, can send the bearer token).
``eyes.jpg`` answers 404 until a frame arrived; its ``ETag`` is the frame's sequence number and
the store's ETag, so an unchanged picture is not sent again.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator

from starlette.requests import Request
from starlette.responses import Response, StreamingResponse
from starlette.routing import Route

from virtual_borders.web.eyes import eyes_jpeg
from virtual_borders.web.live import LiveConfig, LiveFeed, update_json
from virtual_borders.web.store import WebStore

__all__ = ["live_routes"]

_NO_STORE = {"Cache-Control": "no-cache"}


def live_routes(feed: LiveFeed, store: WebStore, config: LiveConfig) -> list[Route]:
    """The two routes of the live view over ``feed``."""

    async def events(request: Request) -> AsyncIterator[str]:
        period = 1.0 / config.stream_rate_hz
        sent = -1
        quiet_since = time.monotonic()
        yield "retry: 1000\n\n"
        while True:
            if feed.closed or await request.is_disconnected():
                return
            sequence, update = feed.latest()
            now = time.monotonic()
            if update is not None and sequence != sent:
                sent = sequence
                quiet_since = now
                yield "data: " + json.dumps(update_json(update, sequence)) + "\n\n"
            elif now - quiet_since >= config.heartbeat_s:
                quiet_since = now
                yield ": alive\n\n"
            await asyncio.sleep(period)

    def stream(request: Request) -> Response:
        headers = {"Cache-Control": "no-cache", "X-Accel-Buffering": "no"}
        return StreamingResponse(events(request), media_type="text/event-stream", headers=headers)

    def eyes(request: Request) -> Response:
        sequence, view = feed.latest_camera()
        if view is None:
            return Response(status_code=404, headers=_NO_STORE)
        snap = store.snapshot()
        etag = f'"{sequence}-{snap.etag.strip(chr(34))}"'
        if request.headers.get("if-none-match") == etag:
            return Response(status_code=304, headers={"ETag": etag, **_NO_STORE})
        data = eyes_jpeg(view, snap.layer, config.jpeg_quality)
        return Response(data, media_type="image/jpeg", headers={"ETag": etag, **_NO_STORE})

    return [
        Route("/api/live", stream, methods=["GET"]),
        Route("/api/live/eyes.jpg", eyes, methods=["GET"]),
    ]
