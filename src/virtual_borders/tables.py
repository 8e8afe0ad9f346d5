"""Checks shared by the transition tables of the project's state machines.

The teaching state machine (:mod:`virtual_borders.interaction.statemachine`), the simulated
person's plan (:mod:`virtual_borders.sim.person.phases`) and the marker person's card handling
(:mod:`virtual_borders.sim.marker_sim`) are each one table of frozen rows with a ``source`` and
a ``target`` member of an enum. Each is validated when it is built, and the checks they have in
common live here, so that every table is checked the same way and says so in the same words:
rows of the right type with fields of the right types (:func:`check_row`), exactly one row for
every case the machine can meet (:func:`check_one_row_each`), every state reachable from the
initial one (:func:`unreachable`), and, for a plan that ends, a way out of every state but the
final ones, none out of those, and a way to the end from everywhere (:func:`check_ends`).
Every failure is a :class:`~virtual_borders.errors.StateMachineError` naming the rows or
states concerned.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from typing import Protocol, TypeVar

from virtual_borders.errors import StateMachineError

__all__ = [
    "Edge",
    "check_ends",
    "check_one_row_each",
    "check_row",
    "reachable",
    "unreachable",
]

S = TypeVar("S", bound=enum.Enum)
S_co = TypeVar("S_co", bound=enum.Enum, covariant=True)
R = TypeVar("R")


class Edge(Protocol[S_co]):
    """A table row as far as the graph checks go: where it leaves from and where it leads."""

    @property
    def source(self) -> S_co: ...

    @property
    def target(self) -> S_co: ...


def check_row(
    what: str,
    index: int,
    row: object,
    row_type: type[R],
    fields: Mapping[str, type],
    *,
    tuple_fields: Mapping[str, type] | None = None,
) -> R:
    """``row`` if it is a ``row_type`` whose ``fields`` have the given types and whose
    ``tuple_fields`` are tuples of the given item type; else a StateMachineError for row
    ``index`` of the table ``what`` ("" for the teaching table, "person table", ...)."""
    label = f"{what} row {index}" if what else f"row {index}"
    if not isinstance(row, row_type):
        raise StateMachineError(f"{label} is not a {row_type.__name__}: {row!r}")
    typed = all(isinstance(getattr(row, name), kind) for name, kind in fields.items())
    for name, kind in (tuple_fields or {}).items():
        value = getattr(row, name)
        typed = typed and isinstance(value, tuple) and all(isinstance(v, kind) for v in value)
    if not typed:
        raise StateMachineError(f"{label} has a field of the wrong type: {row!r}")
    return row


def check_one_row_each(
    cases: Iterable[tuple[str, Sequence[R]]], describe: Callable[[R], str], what: str = ""
) -> None:
    """Every ``(case, rows that apply to it)`` must have exactly one row; else a
    StateMachineError "no row for CASE" or "overlapping rows for CASE: ROWS"."""
    prefix = f"{what}: " if what else ""
    for case, matching in cases:
        if len(matching) != 1:
            kind = "no row" if not matching else "overlapping rows"
            listed = "; ".join(describe(t) for t in matching)
            raise StateMachineError(
                f"{prefix}{kind} for {case}" + (f": {listed}" if listed else "")
            )


def reachable(rows: Iterable[Edge[S]], start: S) -> set[S]:
    """The states the rows lead to from ``start`` (``start`` included)."""
    table = list(rows)
    reached, frontier = {start}, [start]
    while frontier:
        state = frontier.pop()
        for row in table:
            if row.source is state and row.target not in reached:
                reached.add(row.target)
                frontier.append(row.target)
    return reached


def unreachable(rows: Sequence[Edge[S]], states: Iterable[S], initial: S) -> list[S]:
    """The ``states`` (in their order) that no path of ``rows`` reaches from ``initial``."""
    reached = reachable(rows, initial)
    return [s for s in states if s not in reached]


def check_ends(
    rows: Sequence[Edge[S]], states: Iterable[S], final: Collection[S], what: str
) -> None:
    """A plan that ends: every state but the ``final`` ones has a row leading elsewhere, no
    final state has a row, and from every state a final one can be reached."""
    every = list(states)
    exits = {row.source for row in rows if row.target is not row.source}
    trapped = [s.value for s in every if s not in final and s not in exits]
    if trapped:
        raise StateMachineError(f"{what}s with no way out: {', '.join(trapped)}")
    leaving = sorted({row.source.value for row in rows if row.source in final})
    if leaving:
        raise StateMachineError(f"final {what}s with a way out: {', '.join(leaving)}")
    stuck = [s.value for s in every if not reachable(rows, s) & set(final)]
    if stuck:
        raise StateMachineError(f"{what}s that never lead to the end: {', '.join(stuck)}")
