"""Values of the border store: who changed it, what kind of change, a change record, and a
snapshot of one revision with its border layer (computed once, on demand)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from virtual_borders.borders.layer import BorderLayer, border_ids, border_index
from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig
from virtual_borders.maps.grid import OccupancyGrid

__all__ = ["Author", "Change", "ChangeKind", "ChangeState", "StoreSnapshot"]


class Author(enum.Enum):
    """Who made a change. ``FILE`` is an edit of the GeoJSON file made outside the store (a
    hand edit, ``git pull``), imported when a writer next opened it."""

    CLI = "cli"
    WEB = "web"
    ROBOT = "robot"
    FILE = "file"


class ChangeKind(enum.Enum):
    """What a change did. ``UNDO``/``REDO`` reverse/re-apply the change ``target_revision``."""

    ADD = "add"
    REMOVE = "remove"
    RENAME = "rename"
    UPDATE = "update"
    IMPORT = "import"
    UNDO = "undo"
    REDO = "redo"


class ChangeState(enum.Enum):
    """Where an editing change stands on the undo stack.

    ``DONE``: in effect (undo reverses the newest ``DONE`` change). ``UNDONE``: reversed, can be
    redone (redo re-applies the oldest ``UNDONE``). ``DROPPED``: was undone and a later new
    change cleared the redo stack. ``UNDO``/``REDO`` records themselves have no state (None).
    """

    DONE = "done"
    UNDONE = "undone"
    DROPPED = "dropped"


@dataclass(frozen=True)
class Change:
    """One row of the history: the change that made ``revision``.

    Attributes:
        revision: the store revision this change produced (1, 2, ...).
        kind: what it did.
        border_ids: the borders it touched (several for an import, and for an undo/redo of one).
        author: who made it.
        time_s: when, seconds since the Unix epoch.
        target_revision: for ``UNDO``/``REDO``, the revision of the change reversed/re-applied.
        state: for an editing change, where it stands on the undo stack now (None for
            ``UNDO``/``REDO`` records).
    """

    revision: int
    kind: ChangeKind
    border_ids: tuple[str, ...]
    author: Author
    time_s: float
    target_revision: int | None = None
    state: ChangeState | None = None

    @property
    def border_id(self) -> str | None:
        """The one border touched, or None when it touched none or several."""
        return self.border_ids[0] if len(self.border_ids) == 1 else None


@dataclass(frozen=True, eq=False)
class StoreSnapshot:
    """The borders of one store revision, in the order they are applied.

    ``layer()`` (and ``posterior``/``keepout``/``keep_off_mask``) builds the
    :class:`BorderLayer` once per snapshot; treat it as read-only (do not call ``add`` or
    ``remove`` on it: make changes through the store).

    Attributes:
        store_id: the store's unique id (stamped into exported files).
        revision: the store revision (0: a new, empty store).
        borders: the borders, in order.
        prior: the map the store was made for.
        config: the border settings of the store.
    """

    store_id: str
    revision: int
    borders: tuple[Border, ...]
    prior: OccupancyGrid
    config: BorderConfig = DEFAULT_CONFIG
    _layer: list[BorderLayer] = field(default_factory=list, repr=False)

    def layer(self) -> BorderLayer:
        """The border layer of this revision (built on first use, then cached)."""
        if not self._layer:
            self._layer.append(BorderLayer(self.prior, self.borders, self.config))
        return self._layer[0]

    @property
    def posterior(self) -> OccupancyGrid:
        """The prior with every border applied."""
        return self.layer().posterior

    @property
    def keepout(self) -> OccupancyGrid:
        """The Nav2 keep-out mask (keep-off cells 100, others 0)."""
        return self.layer().keepout_grid()

    def keep_off_mask(self) -> npt.NDArray[np.bool_]:
        """Full-map boolean mask of every border's keep-off cells."""
        return self.layer().keep_off_mask()

    def ids(self) -> tuple[str, ...]:
        """The border ids in order (as :meth:`BorderLayer.ids`, without building the layer)."""
        return border_ids(self.borders)

    def get(self, border_id: str) -> Border | None:
        """The border with ``border_id``, or None (looked up as the layer does)."""
        index = border_index(self.borders, border_id)
        return None if index is None else self.borders[index]
