"""``vborders serve``: the web page to see and remove virtual borders, served by uvicorn.

It listens on 127.0.0.1 by default. Any other ``--host`` refuses to start without a token
(``--token`` or the ``VBORDERS_TOKEN`` environment variable); with one, every API request must
send ``Authorization: Bearer <token>``, and ``--public-read`` lets reads through without it.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from virtual_borders.errors import ConfigError

__all__ = ["ServeError", "register", "run_server", "serve"]

TOKEN_ENV = "VBORDERS_TOKEN"
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
_MAX_PORT = 65535


class ServeError(ConfigError):
    """``vborders serve`` was asked for something unsafe or impossible."""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``serve`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "serve",
        help="serve a web page to see and remove the virtual borders of a map",
        description=(
            "Serve a page (phone-friendly, works offline) showing the map with its virtual "
            "borders: each keep-off area shaded, its size on tap, a Remove button per border "
            "and an undo of the last one. It follows changes made elsewhere within about a "
            "second. Every change is saved atomically to the borders file and recomputes, next "
            "to it, <stem>.posterior.yaml/.pgm (the map the robot plans with) and "
            "<stem>.keepout.yaml/.pgm (the Nav2 keep-out mask)."
        ),
        epilog=(
            "Security: it listens on 127.0.0.1 unless told otherwise. Any other --host needs a "
            f"token (--token or ${TOKEN_ENV}); then open http://HOST:PORT/#token=TOKEN. "
            "Example: vborders serve --map maps/depot.yaml --borders depot.borders.geojson"
        ),
    )
    parser.add_argument(
        "--map",
        required=True,
        type=Path,
        metavar="MAP.yaml",
        help="the prior map (ROS map_server YAML)",
    )
    parser.add_argument(
        "--borders",
        required=True,
        type=Path,
        metavar="FILE",
        help="the borders GeoJSON file (created on the first change if missing)",
    )
    parser.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=f"address to listen on (default {DEFAULT_HOST}; others need a token)",
    )
    parser.add_argument(
        "--port",
        type=int,
        default=DEFAULT_PORT,
        help=f"TCP port (default {DEFAULT_PORT}; 0 picks a free one)",
    )
    parser.add_argument(
        "--token",
        default=None,
        help=f"bearer token every API request must carry (default ${TOKEN_ENV})",
    )
    parser.add_argument(
        "--public-read",
        action="store_true",
        help="with a token: let anyone see the map and borders, only changes need the token",
    )
    parser.set_defaults(handler=serve)


def serve(args: argparse.Namespace) -> int:
    """Check the arguments, load the map and borders, then serve until interrupted."""
    from virtual_borders.maps.io import load_map
    from virtual_borders.web import WebConfig, WebStore, create_app, is_loopback_host

    token: str | None = args.token if args.token is not None else os.environ.get(TOKEN_ENV)
    token = token or None
    host: str = args.host
    if not 0 <= args.port <= _MAX_PORT:
        raise ServeError(f"--port must be in 0..{_MAX_PORT}, got {args.port}")
    if not is_loopback_host(host) and token is None:
        raise ServeError(
            f"refusing to listen on {host} without a token: anyone on the network could remove "
            f"borders; pass --token (or set ${TOKEN_ENV}), or keep --host {DEFAULT_HOST}"
        )
    if args.public_read and token is None:
        raise ServeError("--public-read only makes sense with --token")
    if args.borders.is_dir() or not args.borders.parent.is_dir():
        raise ServeError(f"--borders must name a file in an existing folder: {args.borders}")
    prior = load_map(args.map)
    store = WebStore.open(prior, args.borders)  # fails now on a corrupt or foreign file
    snap = store.snapshot()
    app = create_app(
        store, WebConfig(token=token, public_read=args.public_read), map_name=args.map.stem
    )
    shown = "localhost" if host in {"127.0.0.1", "::1"} else host
    url = f"http://{shown}:{args.port}/" + (f"#token={token}" if token else "")
    print(
        f"{len(snap.layer.borders)} border(s) in {args.borders}; map {args.map.name} "
        f"({prior.width} x {prior.height} cells, {prior.resolution} m)"
    )
    print(f"open {url}   (Ctrl+C stops)")
    run_server(app, host, args.port)
    return 0


def run_server(app: Any, host: str, port: int) -> None:
    """Serve ``app`` with uvicorn until interrupted (tests replace this function)."""
    import uvicorn

    uvicorn.run(
        app, host=host, port=port, log_level="warning", server_header=False, proxy_headers=False
    )
