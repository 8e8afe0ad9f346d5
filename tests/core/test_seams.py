"""The adapters talk to the core through its types (issue 16, DEVELOPERS.md "Rules"): no
``getattr`` (nor ``hasattr``/``setattr``/``delattr``) on core objects, no explicit ``Any``, and
no core enum compared by its string.

The check reads the source with :mod:`ast` (nothing is imported), so it holds for code paths
no test runs. mypy's ``disallow_any_explicit`` covers ``Any`` too; this test also covers the
reflection calls and the enum strings, which mypy cannot see.
"""

from __future__ import annotations

import ast
import enum
from pathlib import Path

import pytest

from virtual_borders.borders.model import BorderKind
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.feedback import Beep, TeachingState
from virtual_borders.interaction.statemachine import Action
from virtual_borders.store.model import Author, ChangeKind, ChangeState

SRC = Path(__file__).resolve().parents[2] / "src" / "virtual_borders"
#: The adapters: the packages that talk to the core.
ADAPTERS = ("ros", "web", "cli", "sim")
#: Compiled kernels may use ``Any`` in their numba signatures (DEVELOPERS.md).
KERNELS = {"sim/render/kernels.py"}
REFLECTION = {"getattr", "hasattr", "setattr", "delattr"}

#: (file, the call's source): reflection that is allowed, and why. None is on a core object.
ALLOWED_REFLECTION: dict[tuple[str, str], str] = {
    ("cli/app.py", "getattr(cause, 'problem_mark', None)"): (
        "PyYAML's MarkedYAMLError: the mark is on some subclasses only"
    ),
    ("cli/app.py", "getattr(cause, 'problem', None)"): (
        "PyYAML's MarkedYAMLError: the problem text is on some subclasses only"
    ),
    ("cli/app.py", "getattr(args, 'handler', None)"): (
        "argparse.Namespace: a command without a sub-command has no handler"
    ),
}

#: The core's enums whose values (and, for Action, names) must not stand in for them.
CORE_ENUMS: tuple[type[enum.Enum], ...] = (
    BorderKind,
    TeachingState,
    Event,
    Beep,
    Action,
    Author,
    ChangeKind,
    ChangeState,
)
#: (file, the comparison's source) allowed to compare with such a string, and why.
ALLOWED_STRINGS: dict[tuple[str, str], str] = {
    ("sim/scenario.py", "'file' in spec"): "a key of the scenario YAML's map, not Author.FILE",
}


def _files(parts: tuple[str, ...]) -> list[Path]:
    return sorted(p for part in parts for p in (SRC / part).rglob("*.py"))


def _name(path: Path) -> str:
    return path.relative_to(SRC).as_posix()


def _trees() -> list[tuple[str, ast.Module]]:
    return [(_name(p), ast.parse(p.read_text(encoding="utf-8"))) for p in _files(ADAPTERS)]


def reflection_calls(tree: ast.AST) -> list[str]:
    """The source of every call of getattr/hasattr/setattr/delattr in ``tree``."""
    return [
        ast.unparse(node)
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in REFLECTION
    ]


def explicit_any(tree: ast.AST) -> list[str]:
    """Each ``Any`` imported from typing, or used as ``typing.Any``, in ``tree``."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module in ("typing", "typing_extensions"):
            found += [f"line {node.lineno}: import Any" for a in node.names if a.name == "Any"]
        if isinstance(node, ast.Attribute) and node.attr == "Any":
            found.append(f"line {node.lineno}: {ast.unparse(node)}")
    return found


def _enum_strings() -> set[str]:
    values = {m.value for e in CORE_ENUMS for m in e if isinstance(m.value, str)}
    return values | {m.name for m in Action}


def _strings(node: ast.expr) -> list[str]:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return [s for item in node.elts for s in _strings(item)]
    return []


def enum_string_comparisons(tree: ast.AST, strings: set[str]) -> list[str]:
    """Each comparison (``==``, ``!=``, ``in``, ``not in``) in ``tree`` against a string (or a
    tuple, list or set of strings) that is one of ``strings``."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            if any(s in strings for operand in operands for s in _strings(operand)):
                found.append(ast.unparse(node))
    return found


def test_no_reflection_on_core_objects_in_the_adapters() -> None:
    found = [
        (name, call)
        for name, tree in _trees()
        for call in reflection_calls(tree)
        if (name, call) not in ALLOWED_REFLECTION
    ]
    assert found == []


def test_the_allow_lists_name_calls_that_exist() -> None:
    """An entry whose call is gone is removed, so the lists cannot hide a new call."""
    calls = {(name, call) for name, tree in _trees() for call in reflection_calls(tree)}
    assert set(ALLOWED_REFLECTION) <= calls
    compares = {
        (name, c) for name, tree in _trees() for c in enum_string_comparisons(tree, _enum_strings())
    }
    assert set(ALLOWED_STRINGS) <= compares


def test_no_explicit_any_in_the_adapters() -> None:
    found = [
        (name, hit) for name, tree in _trees() if name not in KERNELS for hit in explicit_any(tree)
    ]
    assert found == []


def test_core_enums_are_not_compared_as_strings_in_the_adapters() -> None:
    strings = _enum_strings()
    found = [
        (name, compare)
        for name, tree in _trees()
        for compare in enum_string_comparisons(tree, strings)
        if (name, compare) not in ALLOWED_STRINGS
    ]
    assert found == []


@pytest.mark.parametrize(
    ("source", "reflection", "anys", "compares"),
    [
        ("getattr(sim, 'renderer', None)", 1, 0, 0),
        ("x: typing.Any = 1", 0, 1, 0),
        ("from typing import Any, TypeVar", 0, 1, 0),
        ("ok = 'REJECT' not in actions", 0, 0, 1),
        ("same = kind in ('polygon', 'other')", 0, 0, 1),
        ("same = border.kind is BorderKind.POLYGON", 0, 0, 0),
        ("fine = name == 'depot'", 0, 0, 0),
    ],
)
def test_the_scanners_find_what_they_look_for(
    source: str, reflection: int, anys: int, compares: int
) -> None:
    tree = ast.parse(source)
    assert len(reflection_calls(tree)) == reflection
    assert len(explicit_any(tree)) == anys
    assert len(enum_string_comparisons(tree, _enum_strings())) == compares
