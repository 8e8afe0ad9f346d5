"""Command-line options generated from the config dataclasses (one source for names,
defaults, units and help).

:func:`add_config_options` adds one option per named leaf of a config (a frozen dataclass
instance, walked by :mod:`virtual_borders.configtree`): the flag is the leaf's field name with
``-`` for ``_`` (``robot_radius_m``: ``--robot-radius-m``), the help is the field's entry in
its dataclass's ``Attributes:`` docstring, with the unit and the default; older flag names
stay as aliases. :func:`config_from_args` rebuilds the config from the options given (an
option not given keeps the dataclass default, so the defaults are written nowhere else) and
the dataclass validates the result (a bad value is a ConfigError: one ``error:`` line).
"""

from __future__ import annotations

import argparse
import enum
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TypeVar

from virtual_borders.configtree import ParamSpec, find_leaf, rebuild_config, unit_of

__all__ = ["add_config_options", "config_from_args", "flag_of", "out_dir"]

C = TypeVar("C")

_DEST = "config:{key}:{name}"
_ROLE = re.compile(r":\w+:`~?([^`]+)`")


def flag_of(name: str) -> str:
    """The option of a dotted leaf name: its last part, ``_`` as ``-``."""
    return "--" + name.rsplit(".", 1)[-1].replace("_", "-")


def _shown(value: object) -> str:
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return str(value)


def _help(spec: ParamSpec) -> str:
    text = _ROLE.sub(r"\1", spec.description).replace("``", "").rstrip(".")
    unit = unit_of(spec.name)
    tail = f"default {_shown(spec.value)}" + (f" {unit}" if unit else "")
    return f"{text} ({tail})".replace("%", "%%")


def _metavar(spec: ParamSpec) -> str:
    unit = unit_of(spec.name)
    if unit is not None:
        return unit.upper().replace("^", "").replace("/", "PER")
    return {int: "N", float: "X", str: "TEXT"}.get(spec.kind, "VALUE")


def _finite_or_inf(text: str) -> float:
    value = float(text)
    if math.isnan(value):
        raise argparse.ArgumentTypeError(f"not a number: {text!r}")
    return value


def _add(
    group: argparse._ArgumentGroup, spec: ParamSpec, dest: str, aliases: Sequence[str]
) -> None:
    flags = [flag_of(spec.name), *aliases]
    if spec.kind is bool:
        if spec.value is False:
            group.add_argument(
                *flags, dest=dest, action="store_true", default=None, help=_help(spec)
            )
        else:
            group.add_argument(
                *flags,
                dest=dest,
                action=argparse.BooleanOptionalAction,
                default=None,
                help=_help(spec),
            )
        return
    # An enum leaf is given by its (string) value, one of its choices; configtree reads it back.
    is_enum = isinstance(spec.kind, type) and issubclass(spec.kind, enum.Enum)
    if spec.kind not in (int, float, str) and not is_enum:
        raise TypeError(f"{spec.name}: no command-line option for a {spec.kind} leaf")
    group.add_argument(
        *flags,
        dest=dest,
        type=_finite_or_inf if spec.kind is float else str if is_enum else spec.kind,
        choices=spec.choices,
        default=None,
        metavar=None if spec.choices else _metavar(spec),
        help=_help(spec),
    )


def add_config_options(
    parser: argparse.ArgumentParser,
    key: str,
    config: object,
    names: Sequence[str],
    aliases: Mapping[str, Sequence[str]] | None = None,
) -> None:
    """Add an option per leaf ``names`` of ``config`` to ``parser``, in a group titled
    after the config's class; ``key`` tells this config's options from another's in the
    parsed namespace; ``aliases`` gives older flags of a leaf that keep working."""
    title = f"{type(config).__name__} options"
    group = parser.add_argument_group(title)
    for name in names:
        spec = find_leaf(config, name)
        dest = _DEST.format(key=key, name=name)
        _add(group, spec, dest, (aliases or {}).get(name, ()))


def config_from_args(args: argparse.Namespace, key: str, default: C) -> C:
    """``default`` with the leaves whose options of ``key`` were given replaced (validated by
    the dataclass; a bad value is a ConfigError naming the parameter)."""
    prefix = _DEST.format(key=key, name="")
    given = {
        dest[len(prefix) :]: value
        for dest, value in vars(args).items()
        if dest.startswith(prefix) and value is not None
    }
    return rebuild_config(default, given, strict=True)


def out_dir(text: str) -> Path:
    """An argparse ``type`` for an output folder: refused when it, or a folder above it that
    exists, is a file (checked while the arguments are parsed, before any long work)."""
    path = Path(text).expanduser()
    for place in (path, *path.parents):
        if place.exists():
            if not place.is_dir():
                what = "is an existing file" if place == path else f"is inside {place}, a file"
                raise argparse.ArgumentTypeError(f"{text}: {what}, not a folder")
            break
    return path
