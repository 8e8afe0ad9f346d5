"""Nested frozen config dataclasses as flat dotted names with plain values, and back.

Every config of the core is a tree of frozen dataclasses (``TeachingConfig`` holds a
``FollowerConfig``, ...). This module walks such a tree generically (``dataclasses.fields``
and the type hints), so a new config value becomes settable by name without touching any
caller: the ROS node's parameters (:mod:`virtual_borders.ros.params`) and the evaluation's
parameter sweeps (:func:`virtual_borders.evaluation.experiments.set_parameter`) both use it.

The leaf ``TeachingConfig().follower.max_linear_mps`` is named ``follower.max_linear_mps``
(plus an optional prefix such as ``mount.``). A leaf's *flat value* is what a flat key/value
store (ROS parameters, ``-p NAME:=VALUE``, a YAML file) can hold: a scalar or a list of scalars.

Supported leaves (``S`` is one of bool, int, float, str) and their flat values:

- ``bool``, ``int``, ``float``, ``str``: the value. An int given for a float becomes a float;
  a bool is not a number; an int takes a whole float (2.0) but not 2.5.
- an ``enum.Enum``: the member's value (``"red"``), read back by value.
- ``tuple[S, ...]``: a list of S. A fixed-length ``tuple[S, S]`` needs exactly that many items.
- ``tuple[tuple[S, S], ...]``, a tuple of fixed-length tuples of S: one flat list, the groups
  one after another (``((0, 8), (168, 179))`` is ``[0, 8, 168, 179]``). Read back, it is
  regrouped; a length that is not a multiple of the inner length is an error.
- ``typing.Literal`` of strings (or of one other scalar type): the value, one of
  ``ParamSpec.choices``.
- ``X | None`` with X any of the above: None means unset (``ParamSpec.optional``).

A leaf's description is its entry in the owning dataclass's ``Attributes:`` docstring section
(:func:`field_docs`), or names the dataclass and field when there is none; :func:`unit_of`
reads the unit from the name's suffix. The CLI builds its options from these
(:mod:`virtual_borders.cli.options`), the ROS node its parameter descriptors.

Fields with ``init=False`` or a name starting with ``_``, and leaves of any other type, keep
their default and are not exposed. A config is rebuilt bottom-up with ``dataclasses.replace``,
so each dataclass validates its own values; an untouched group is kept as the same object.
A value of the wrong type or shape, and an unknown name (:func:`find_leaf`, strict
:func:`rebuild_config`), is a :class:`~virtual_borders.errors.ConfigError` naming the dotted
parameter; a value a dataclass refuses gives that dataclass's own error (made a ConfigError).
Units are those of the dataclasses' field names and docstrings. Plain Python: nothing here
imports ROS.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import re
import types
import typing
from collections.abc import Iterable, Iterator, Mapping
from typing import TypeVar

from virtual_borders.errors import ConfigError

__all__ = [
    "ParamSpec",
    "field_docs",
    "find_leaf",
    "flatten_config",
    "rebuild_config",
    "unit_of",
]

C = TypeVar("C")

_SCALARS: tuple[type, ...] = (bool, int, float, str)


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """One exposed leaf.

    Attributes:
        name: the dotted name, prefix included.
        value: the default's flat value (see the module docstring).
        kind: bool, int, float, str, an Enum class, or ``tuple``.
        item: a tuple's scalar element type (None for other kinds).
        optional: the field is ``X | None``; a flat value of None means None.
        description: a one-line description (the owning dataclass and field).
        group: a tuple of fixed-length tuples: the inner length (1 for a flat tuple).
        length: a fixed-length tuple's number of items (of groups, when ``group`` > 1);
            None for ``tuple[X, ...]``.
        choices: the allowed values of a ``Literal`` leaf, or an ``Enum`` leaf's member values
            (None for other kinds).
    """

    name: str
    value: object
    kind: type
    item: type | None = None
    optional: bool = False
    description: str = ""
    group: int = 1
    length: int | None = None
    choices: tuple[object, ...] | None = None

    def parse(self, raw: object) -> object:
        """The field value for the flat value ``raw``; ConfigError naming the parameter if
        ``raw`` does not fit."""
        if raw is None:
            if self.optional:
                return None
            raise ConfigError(f"parameter {self.name} must be set")
        shown = raw
        try:
            if self.kind is tuple:
                shown = items = _as_list(raw)
                return self._regroup([_scalar(self.item, v) for v in items])
            if isinstance(self.kind, type) and issubclass(self.kind, enum.Enum):
                return self.kind(raw)
            value = _scalar(self.kind, raw)
            if self.choices is not None and value not in self.choices:
                raise ValueError(f"not one of {', '.join(map(str, self.choices))}")
            return value
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"parameter {self.name} = {shown!r}: {exc}") from exc

    def _regroup(self, items: list[object]) -> tuple[object, ...]:
        out: tuple[object, ...] = tuple(items)
        what = "values"
        if self.group > 1:
            if len(items) % self.group:
                raise ValueError(
                    f"{len(items)} values do not split into groups of {self.group} "
                    "(give the groups one after another)"
                )
            out = tuple(tuple(items[i : i + self.group]) for i in range(0, len(items), self.group))
            what = f"groups of {self.group}"
        if self.length is not None and len(out) != self.length:
            raise ValueError(f"needs exactly {self.length} {what}, got {len(out)}")
        return out


def _as_list(raw: object) -> list[object]:
    if isinstance(raw, (str, bytes, Mapping)) or not isinstance(raw, Iterable):
        raise TypeError("not a list")
    return list(raw)


def _scalar(kind: type | None, raw: object) -> object:
    if kind is None:
        raise TypeError("no item type")
    if kind is bool and not isinstance(raw, bool):
        raise TypeError("not a bool")
    if kind in (int, float) and isinstance(raw, bool):
        raise TypeError("a bool is not a number")
    if kind is int and isinstance(raw, float) and not raw.is_integer():
        raise ValueError("not a whole number")
    return kind(raw)


def _is_config(value: object) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _require_config(value: object) -> None:
    if isinstance(value, type):
        raise ConfigError(f"{value.__name__} is a class, not a dataclass instance")
    if not _is_config(value):
        raise ConfigError(f"{type(value).__name__} is not a dataclass instance")


def _unwrap_optional(hint: object) -> tuple[object, bool]:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(hint)) == 2:
            return args[0], True
    return hint, False


def _same_scalars(args: tuple[object, ...]) -> type | None:
    """The one scalar type all of ``args`` are, or None."""
    if args and args[0] in _SCALARS and all(a == args[0] for a in args):
        return args[0]
    return None


def _tuple_shape(hint: object) -> tuple[type, int, int | None] | None:
    """(scalar item type, inner length, outer length or None) of a supported tuple type."""
    if typing.get_origin(hint) is not tuple:
        return None
    args = typing.get_args(hint)
    variadic = len(args) == 2 and args[1] is Ellipsis
    elements = args[:1] if variadic else args
    length = None if variadic else len(elements)
    if not elements or any(e != elements[0] for e in elements):
        return None
    item = _same_scalars(elements)
    if item is not None:
        return item, 1, length
    if typing.get_origin(elements[0]) is tuple:
        inner = typing.get_args(elements[0])
        item = _same_scalars(inner)
        if item is not None:
            return item, len(inner), length
    return None


_UNITS: tuple[tuple[str, str], ...] = (
    ("_mps2", "m/s^2"),
    ("_radps", "rad/s"),
    ("_mps", "m/s"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_mm", "mm"),
    ("_m2", "m^2"),
    ("_m", "m"),
    ("_ms", "ms"),
    ("_hz", "Hz"),
    ("_s", "s"),
    ("_px", "px"),
)


def unit_of(name: str) -> str | None:
    """The unit a (dotted) field name states by its suffix (``max_linear_mps``: ``m/s``), or
    None when it states none (the unit is then in the dataclass's docstring)."""
    leaf = name.rsplit(".", 1)[-1]
    for suffix, unit in _UNITS:
        if leaf.endswith(suffix):
            return unit
    return None


_ATTRIBUTE = re.compile(r"^(\s*)(\w+)(?: \([^)]*\))?:\s+(.*)$")


@functools.cache
def field_docs(cls: type) -> dict[str, str]:
    """Field name -> its description in ``cls``'s Google-style ``Attributes:`` docstring
    section, continuation lines joined into one line (empty when there is no section)."""
    docs: dict[str, str] = {}
    lines = (cls.__doc__ or "").expandtabs().splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == "Attributes:")
    except StopIteration:
        return docs
    indent: int | None = None
    current: str | None = None
    for line in lines[start + 1 :]:
        if not line.strip():
            continue
        match = _ATTRIBUTE.match(line)
        depth = len(line) - len(line.lstrip())
        if indent is None and match:
            indent = depth
        if indent is None or depth < indent:
            break
        if match and depth == indent:
            current = match.group(2)
            docs[current] = match.group(3).strip()
        elif current is not None:
            docs[current] += " " + line.strip()
    return docs


def _literal_choices(kind: object) -> tuple[type, tuple[object, ...]] | None:
    """(scalar type, choices) of a ``Literal`` of one scalar type, else None."""
    if typing.get_origin(kind) is not typing.Literal:
        return None
    choices = typing.get_args(kind)
    scalar = _same_scalars(tuple(type(c) for c in choices))
    return None if scalar is None else (scalar, choices)


def _leaf_spec(name: str, hint: object, value: object, owner: type) -> ParamSpec | None:
    kind, optional = _unwrap_optional(hint)
    field_name = name.rsplit(".", 1)[-1]
    doc = field_docs(owner).get(field_name) or (
        f"{owner.__name__}.{field_name} (units: see the field name / {owner.__name__} docstring)"
    )
    literal = _literal_choices(kind)
    if literal is not None:
        flat = None if value is None else literal[0](value)
        return ParamSpec(
            name, flat, literal[0], optional=optional, description=doc, choices=literal[1]
        )
    if isinstance(kind, type) and issubclass(kind, enum.Enum):
        flat = value.value if isinstance(value, enum.Enum) else None
        values = tuple(member.value for member in kind)
        return ParamSpec(name, flat, kind, optional=optional, description=doc, choices=values)
    if kind in _SCALARS:
        flat = None if value is None else kind(value)
        return ParamSpec(name, flat, kind, optional=optional, description=doc)
    shape = _tuple_shape(kind)
    if shape is None:
        return None
    item, group, length = shape
    if value is None:
        flat = None
    elif group == 1:
        flat = [item(v) for v in _as_list(value)]
    else:
        flat = [item(v) for inner in _as_list(value) for v in _as_list(inner)]
        doc += f"; groups of {group} given one after another"
    return ParamSpec(name, flat, tuple, item, optional, doc, group, length)


def _children(config: object, prefix: str) -> Iterator[tuple[str, object, ParamSpec | None]]:
    """(field name, value, spec) of ``config``'s exposed fields, in field order; the spec is
    None for a nested config. Leaves of unsupported types are left out."""
    hints = typing.get_type_hints(type(config))
    owner = type(config)
    for f in dataclasses.fields(config):  # type: ignore[arg-type]
        if not f.init or f.name.startswith("_"):
            continue
        value = getattr(config, f.name)
        if _is_config(value):
            yield f.name, value, None
            continue
        spec = _leaf_spec(f"{prefix}{f.name}", hints.get(f.name, type(value)), value, owner)
        if spec is not None:
            yield f.name, value, spec


def flatten_config(config: object, prefix: str = "") -> list[ParamSpec]:
    """The exposed leaves of ``config`` (a dataclass instance), depth first, dotted names."""
    _require_config(config)
    out: list[ParamSpec] = []
    for field_name, value, spec in _children(config, prefix):
        out += [spec] if spec is not None else flatten_config(value, f"{prefix}{field_name}.")
    return out


def find_leaf(config: object, name: str, prefix: str = "") -> ParamSpec:
    """The exposed leaf of ``config`` called ``name`` (dotted, ``prefix`` included).

    An unknown name is a ConfigError that says which part is unknown and lists the valid
    names at that level (``'nothing' is not one of blink, borders, ...``)."""
    _require_config(config)
    if not name.startswith(prefix):
        raise ConfigError(f"unknown parameter {name!r}: it does not start with {prefix!r}")
    parts = name[len(prefix) :].split(".")
    node, path = config, prefix
    for depth, part in enumerate(parts):
        children = {f: (value, spec) for f, value, spec in _children(node, path)}
        if part not in children:
            valid = ", ".join(sorted(children))
            raise ConfigError(f"unknown parameter {name!r}: {part!r} is not one of {valid}")
        value, spec = children[part]
        last = depth == len(parts) - 1
        if spec is not None and last:
            return spec
        if spec is not None:
            raise ConfigError(f"unknown parameter {name!r}: {part!r} is a value, not a group")
        if last:
            inner = ", ".join(sorted(f for f, _, _ in _children(value, "")))
            raise ConfigError(f"unknown parameter {name!r}: {part!r} is a group of {inner}")
        node, path = value, f"{path}{part}."
    raise ConfigError(f"unknown parameter {name!r}")  # not reached: parts is never empty


def rebuild_config(
    default: C, values: Mapping[str, object], prefix: str = "", *, strict: bool = False
) -> C:
    """``default`` with every leaf named in ``values`` (dotted names, ``prefix`` included,
    flat values) replaced, built with ``dataclasses.replace`` (so each dataclass validates
    itself). Bad values raise ConfigError naming the parameter. Unknown names are ignored,
    or with ``strict`` raise ConfigError as :func:`find_leaf` does. An untouched group is
    the same object as in ``default``; no change at all returns ``default`` itself."""
    _require_config(default)
    if strict:
        for name in values:
            find_leaf(default, name, prefix)
    return _rebuild(default, values, prefix)


def _rebuild(default: C, values: Mapping[str, object], prefix: str) -> C:
    changes: dict[str, object] = {}
    for field_name, value, spec in _children(default, prefix):
        if spec is None:
            inner = _rebuild(value, values, f"{prefix}{field_name}.")
            if inner is not value:
                changes[field_name] = inner
        elif spec.name in values:
            new = spec.parse(values[spec.name])
            if new != value:
                changes[field_name] = new
    if not changes:
        return default
    try:
        return dataclasses.replace(default, **changes)  # type: ignore[type-var]
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{type(default).__name__}: {exc}") from exc
