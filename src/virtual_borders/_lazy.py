"""Lazy re-exports for the packages' ``__init__`` (PEP 562).

A package lists its public names by submodule; a name's submodule is imported on first use of
the name (``from virtual_borders.navigation import plan_path`` imports ``planner`` but not the
matplotlib figure code), so importing a light part of a package never pays for a heavy
one. The package keeps ``__all__`` and, under ``TYPE_CHECKING``, the real imports for the type
checker.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, tuple[str, ...]]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package`` whose public names are
    ``exports`` (submodule name -> names it defines). A resolved name is stored in the
    package, so the look-up happens once."""
    where = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name: str) -> object:  # noqa: N807
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__
