"""The border layer: the ordered, removable list of taught borders over a prior map.

Borders are applied in the order they were taught, each to the map that the ones before it
made (so a later border's rays stop at an earlier border, and its L* may not lie in an earlier
keep-off area). Removing a border recomputes every later one from the map before it, which is
the same as recomputing from the prior; removing every border gives back the prior cell for
cell. A change that would make a later border invalid is refused and the layer is unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from virtual_borders.borders.apply import BorderResult, apply_border
from virtual_borders.borders.model import DEFAULT_CONFIG, Border, BorderConfig
from virtual_borders.errors import BorderError
from virtual_borders.maps.grid import OCCUPIED, OccupancyGrid

__all__ = ["BorderLayer", "border_ids", "border_index"]


def border_ids(borders: Sequence[Border]) -> tuple[str, ...]:
    """The ids of ``borders``, in order (the layer's and a store snapshot's ``ids()``)."""
    return tuple(b.id for b in borders)


def border_index(borders: Sequence[Border], border_id: str) -> int | None:
    """Where the border ``border_id`` is in ``borders``, or None (the layer, a store snapshot
    and the store's changes look borders up with this one function)."""
    for i, border in enumerate(borders):
        if border.id == border_id:
            return i
    return None


class BorderLayer:
    """Ordered borders over a ``prior`` map; see the module docstring.

    ``borders`` are applied in order at construction; a :class:`BorderError` from any of them
    (or a duplicate id) is raised as is.
    """

    def __init__(
        self,
        prior: OccupancyGrid,
        borders: Sequence[Border] = (),
        config: BorderConfig = DEFAULT_CONFIG,
    ) -> None:
        self._prior = prior
        self._config = config
        self._results: tuple[BorderResult, ...] = self._apply_all(prior, borders)

    # -- views -------------------------------------------------------------------------------
    @property
    def prior(self) -> OccupancyGrid:
        """The map before any border."""
        return self._prior

    @property
    def config(self) -> BorderConfig:
        """The configuration every border is applied with."""
        return self._config

    @property
    def posterior(self) -> OccupancyGrid:
        """The map after every border (the prior when there is none)."""
        return self._results[-1].posterior if self._results else self._prior

    @property
    def borders(self) -> tuple[Border, ...]:
        """The borders in the order they are applied."""
        return tuple(r.border for r in self._results)

    @property
    def results(self) -> tuple[BorderResult, ...]:
        """What each border did, in order."""
        return self._results

    def __len__(self) -> int:
        return len(self._results)

    def ids(self) -> tuple[str, ...]:
        """The border ids in order."""
        return border_ids(self.borders)

    def get(self, border_id: str) -> Border:
        """The border with ``border_id``; :class:`BorderError` when there is none."""
        return self._results[self._index(border_id)].border

    # -- changes -----------------------------------------------------------------------------
    def add(self, border: Border) -> BorderResult:
        """Apply ``border`` to the current posterior and append it; returns its result.

        Raises :class:`BorderError` (layer unchanged) for a duplicate id or a border that
        cannot be applied (see :func:`apply_border`).
        """
        if border.id in self.ids():
            raise BorderError(f"a border with id {border.id} is already in the layer")
        result = apply_border(self.posterior, border, self._config, prior=self.prior)
        self._results = (*self._results, result)
        return result

    def remove(self, border_id: str) -> Border:
        """Remove the border ``border_id`` and recompute the ones after it; returns it.

        Raises :class:`BorderError` (layer unchanged) for an unknown id, or when a later border
        cannot be applied without it (its L* would lie on its own, now longer, rays).
        """
        index = self._index(border_id)
        removed = self._results[index].border
        base = self._results[index - 1].posterior if index > 0 else self._prior
        later = [r.border for r in self._results[index + 1 :]]
        try:
            redone = self._apply_all(base, later, taken=self.ids()[:index])
        except BorderError as exc:
            raise BorderError(f"cannot remove border {border_id}: {exc}") from None
        self._results = (*self._results[:index], *redone)
        return removed

    def undo(self) -> Border:
        """Remove the last border and return it; :class:`BorderError` when there is none."""
        if not self._results:
            raise BorderError("nothing to undo: the layer has no borders")
        removed = self._results[-1].border
        self._results = self._results[:-1]
        return removed

    # -- outputs -----------------------------------------------------------------------------
    def keep_off_mask(self) -> npt.NDArray[np.bool_]:
        """Full-map mask of every border's keep-off cells (line + fill): the cells that the
        borders made occupied, i.e. where the posterior differs from the prior."""
        if not self._results:
            return np.zeros(self._prior.cells.shape, dtype=np.bool_)
        mask: npt.NDArray[np.bool_] = self.posterior.cells != self._prior.cells
        return mask

    def keepout_grid(self) -> OccupancyGrid:
        """The Nav2 keep-out mask: keep-off cells 100, every other cell 0; prior's geometry."""
        cells = np.where(self.keep_off_mask(), np.int8(OCCUPIED), np.int8(0)).astype(np.int8)
        return OccupancyGrid(cells, self._prior.resolution, self._prior.origin)

    # -- helpers -----------------------------------------------------------------------------
    def _index(self, border_id: str) -> int:
        index = border_index(self.borders, border_id)
        if index is not None:
            return index
        known = ", ".join(self.ids()) or "none"
        raise BorderError(f"no border with id {border_id!r} (borders: {known})")

    def _apply_all(
        self, base: OccupancyGrid, borders: Sequence[Border], taken: Sequence[str] = ()
    ) -> tuple[BorderResult, ...]:
        seen = set(taken)
        results: list[BorderResult] = []
        grid = base
        for border in borders:
            if border.id in seen:
                raise BorderError(f"two borders have the id {border.id}")
            seen.add(border.id)
            result = apply_border(grid, border, self._config, prior=self.prior)
            results.append(result)
            grid = result.posterior
        return tuple(results)
