"""One border store per map that every writer uses: the CLI, the web page and the ROS node.

A store is an SQLite file (:class:`BorderStore`) with a revision that grows with every change
and a history that undo/redo walk; writers change it against the revision they read
(compare-and-swap, :class:`StaleRevisionError` when stale), serialised across processes.
A GeoJSON borders file ``F`` is kept in step with its store ``F.vbstore``
(:func:`open_geojson`), and the posterior map and the Nav2 keep-out mask derived from a
revision are written stamped with it (:func:`write_derived`). See :mod:`.store`,
:mod:`.mirror` and :mod:`.derived` for the schema, the CAS rule, the history semantics and the
file layouts.
"""

from virtual_borders.store.derived import (
    BORDERS_NAME,
    KEEPOUT_NAME,
    MAP_NAME,
    DerivedFiles,
    Stamp,
    read_stamp,
    write_derived,
)
from virtual_borders.store.errors import (
    ChangeRefusedError,
    NothingToRedoError,
    NothingToUndoError,
    StaleRevisionError,
    StoreConfigMismatchError,
    StoreCorruptError,
    StoreError,
    StoreMapMismatchError,
    StoreNotFoundError,
    UnknownBorderError,
)
from virtual_borders.store.mirror import STORE_SUFFIX, GeoJsonMirror, open_geojson, store_path_for
from virtual_borders.store.model import Author, Change, ChangeKind, ChangeState, StoreSnapshot
from virtual_borders.store.store import (
    SCHEMA_VERSION,
    BorderStore,
    LockedStore,
    StoreContents,
    read_store,
)

__all__ = [
    "BORDERS_NAME",
    "KEEPOUT_NAME",
    "MAP_NAME",
    "SCHEMA_VERSION",
    "STORE_SUFFIX",
    "Author",
    "BorderStore",
    "Change",
    "ChangeKind",
    "ChangeRefusedError",
    "ChangeState",
    "DerivedFiles",
    "GeoJsonMirror",
    "LockedStore",
    "NothingToRedoError",
    "NothingToUndoError",
    "StaleRevisionError",
    "Stamp",
    "StoreConfigMismatchError",
    "StoreContents",
    "StoreCorruptError",
    "StoreError",
    "StoreMapMismatchError",
    "StoreNotFoundError",
    "StoreSnapshot",
    "UnknownBorderError",
    "open_geojson",
    "read_stamp",
    "read_store",
    "store_path_for",
    "write_derived",
]
