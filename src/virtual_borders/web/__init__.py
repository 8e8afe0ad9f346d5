"""The web page to see, draw and edit virtual borders and watch teaching live.

:func:`create_app` builds the Starlette app over a :class:`WebStore` (the border store of one
prior map, opened from its borders path); :class:`WebConfig` says who may use it; a
:class:`LiveFeed` (such as a :class:`LiveHub` fed by a :class:`TeachingObserver`) adds the
live teaching view. Starlette is an optional dependency (``pip install virtual-borders[web]``);
importing this package needs it.
"""

from virtual_borders.web.app import STATIC_DIR, WebConfig, create_app, is_loopback_host
from virtual_borders.web.live import (
    CameraView,
    LiveConfig,
    LiveFeed,
    LiveHub,
    LiveUpdate,
    TeachingObserver,
)
from virtual_borders.web.store import (
    Snapshot,
    StaleEtagError,
    WebError,
    WebStore,
    etag_of,
    output_paths,
)

__all__ = [
    "STATIC_DIR",
    "CameraView",
    "LiveConfig",
    "LiveFeed",
    "LiveHub",
    "LiveUpdate",
    "Snapshot",
    "StaleEtagError",
    "TeachingObserver",
    "WebConfig",
    "WebError",
    "WebStore",
    "create_app",
    "etag_of",
    "is_loopback_host",
    "output_paths",
]
