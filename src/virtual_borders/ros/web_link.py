"""The teach node's own web page (parameter ``web_port``): the page of ``vborders serve`` with
its live teaching view fed by the node's session, served from a thread of the node's process.

No rclpy here: the node hands over what it has (its feedback sink, the session, each camera
frame) and this module does the rest:

* :meth:`NodeWebPage.bind` checks the address (a listener other than the loopback needs a
  token in ``VBORDERS_TOKEN``, as ``vborders serve`` does) and binds the socket at start-up,
  so a port in use is a clear error at once (the node then runs without a page);
* :meth:`NodeWebPage.feedback` wraps the node's LED/beep sink in a
  :class:`~virtual_borders.teaching.FeedbackTee` that also tells the live hub, so a state
  change reaches the page at once (not with the next frame);
* :meth:`NodeWebPage.start` (when the first map arrived and the session exists) opens the
  border store the node uses as a :class:`~virtual_borders.web.WebStore` (its own connection:
  the store's transactions keep the two writers apart) and serves ``create_app`` with uvicorn
  in a daemon thread; :meth:`frame_seen` / :meth:`frame_processed` go around
  ``session.process_frame``;
* :meth:`NodeWebPage.stop` (the node's ``destroy_node``) ends the server and its open live
  streams within ``shutdown_s``.

Choice where the issue is silent: with ``web_port`` and no ``borders_file`` the node and the
page share a store in a new temporary folder (:func:`scratch_borders_file`, named in the log),
so that what is drawn on the page reaches the robot; it is not removed when the node ends.
"""

from __future__ import annotations

import os
import socket
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from virtual_borders.errors import ConfigError
from virtual_borders.web.live import LiveHub, TeachingObserver

if TYPE_CHECKING:
    import uvicorn

    from virtual_borders.borders import BorderConfig
    from virtual_borders.interaction.feedback import Feedback
    from virtual_borders.maps.grid import OccupancyGrid
    from virtual_borders.teaching.protocols import SensorFrame
    from virtual_borders.teaching.session import TeachingSession
    from virtual_borders.web import WebStore

__all__ = [
    "TOKEN_ENV",
    "NodeWebConfig",
    "NodeWebPage",
    "WebLinkError",
    "scratch_borders_file",
]

#: The environment variable holding the page's bearer token (as for ``vborders serve``).
TOKEN_ENV = "VBORDERS_TOKEN"
_MAX_PORT = 65535


class WebLinkError(ConfigError):
    """The node's web page cannot be served (bad address, port in use, no token)."""


@dataclass(frozen=True)
class NodeWebConfig:
    """Where the node serves its page.

    Attributes:
        port: TCP port (1..65535).
        host: address to listen on; anything but the loopback needs ``token``.
        token: the bearer token every API request must carry (None: loopback only).
        shutdown_s: how long stopping waits for the server thread, seconds.
        start_timeout_s: how long :meth:`NodeWebPage.start` waits for uvicorn to listen, s.
    """

    port: int
    host: str = "127.0.0.1"
    token: str | None = None
    shutdown_s: float = 3.0
    start_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        if not 1 <= self.port <= _MAX_PORT:
            raise WebLinkError(f"web_port must be in 1..{_MAX_PORT} (0: no page), got {self.port}")
        if not (self.shutdown_s > 0 and self.start_timeout_s > 0):
            raise WebLinkError("shutdown_s and start_timeout_s must be positive")

    @classmethod
    def from_environment(cls, port: int, host: str) -> NodeWebConfig:
        """The config for ``host:port`` with the token of ``VBORDERS_TOKEN`` (if set)."""
        return cls(port=port, host=host, token=os.environ.get(TOKEN_ENV) or None)

    @property
    def url(self) -> str:
        shown = "localhost" if self.host in {"127.0.0.1", "::1"} else self.host
        return f"http://{shown}:{self.port}/"


def scratch_borders_file() -> str:
    """A borders file in a new temporary folder (the store when ``borders_file`` is "")."""
    return str(Path(tempfile.mkdtemp(prefix="vborders-node-")) / "borders.geojson")


class NodeWebPage:
    """The page one node serves; see the module docstring. Build it with :meth:`bind`."""

    def __init__(self, config: NodeWebConfig, sock: socket.socket, borders_file: str) -> None:
        self.config = config
        #: the store the page edits (the node's ``borders_file``, or a scratch one)
        self.borders_file = borders_file
        self.hub = LiveHub()
        self.observer = TeachingObserver(None, self.hub)
        self._socket: socket.socket | None = sock
        self._server: uvicorn.Server | None = None
        self._thread: threading.Thread | None = None
        self.store: WebStore | None = None

    @classmethod
    def bind(cls, config: NodeWebConfig, borders_file: str = "") -> NodeWebPage:
        """Check ``config`` and bind its socket for the page of ``borders_file`` (""
        makes a scratch one); raises :class:`WebLinkError`."""
        from virtual_borders.web import is_loopback_host

        if not is_loopback_host(config.host) and config.token is None:
            raise WebLinkError(
                f"refusing to serve the page on {config.host} without a token: set "
                f"{TOKEN_ENV}, or keep web_host 127.0.0.1"
            )
        family = socket.AF_INET6 if ":" in config.host else socket.AF_INET
        sock = socket.socket(family, socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((config.host.strip("[]"), config.port))
        except OSError as exc:
            sock.close()
            raise WebLinkError(
                f"cannot serve the page on {config.host}:{config.port}: {exc.strerror or exc}"
            ) from exc
        return cls(config, sock, borders_file or scratch_borders_file())

    @property
    def url(self) -> str:
        """The page's address (with the token in the fragment when there is one)."""
        token = self.config.token
        return self.config.url + (f"#token={token}" if token else "")

    @property
    def serving(self) -> bool:
        return self._server is not None and self._server.started

    def feedback(self, inner: Feedback) -> Feedback:
        """``inner`` (the node's LED and beep topics) and the live hub, together."""
        from virtual_borders.teaching import FeedbackTee

        return FeedbackTee(inner, self.observer)

    def start(
        self,
        session: TeachingSession,
        prior: OccupancyGrid,
        border_config: BorderConfig,
    ) -> None:
        """Serve the page of the store of :attr:`borders_file` (for ``prior``) with
        ``session`` live;
        raises a :class:`~virtual_borders.errors.VirtualBordersError` when the store cannot
        be opened (the page is then not served)."""
        import uvicorn

        from virtual_borders.web import WebConfig, WebStore, create_app

        sock = self._socket
        if sock is None or self._thread is not None:
            return
        self.observer.attach(session)
        self.store = WebStore.open(prior, self.borders_file, config=border_config)
        app = create_app(
            self.store, WebConfig(token=self.config.token), map_name="robot", live=self.hub
        )
        server = uvicorn.Server(
            uvicorn.Config(
                app,
                log_level="warning",
                lifespan="off",
                server_header=False,
                proxy_headers=False,
                timeout_graceful_shutdown=1,
            )
        )
        self._server = server
        self._thread = threading.Thread(
            target=server.run, kwargs={"sockets": [sock]}, name="vborders_web", daemon=True
        )
        self._thread.start()
        deadline = time.monotonic() + self.config.start_timeout_s
        while not server.started and self._thread.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not server.started:
            self.stop()
            raise WebLinkError(f"the page did not start on {self.config.url}")

    def frame_seen(self, frame: SensorFrame) -> None:
        """A frame is about to be processed: its picture goes to the eyes panel."""
        if self._thread is not None:
            self.observer.frame_seen(frame)

    def frame_processed(self) -> None:
        """The session processed the frame: its state, pose, spot and recording go out."""
        if self._thread is not None:
            self.observer.frame_processed()

    def stop(self) -> None:
        """End the server (open live streams are closed) and release the port and store."""
        server, thread = self._server, self._thread
        self.hub.close()  # the open live streams end within one stream period
        if server is not None:
            server.should_exit = True
        if thread is not None:
            thread.join(timeout=self.config.shutdown_s / 2)
            if thread.is_alive() and server is not None:
                server.force_exit = True  # a client that does not let go
                thread.join(timeout=self.config.shutdown_s / 2)
        self._server = self._thread = None
        if self._socket is not None:
            self._socket.close()
            self._socket = None
        if self.store is not None:
            self.store.close()
            self.store = None
