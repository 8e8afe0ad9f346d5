"""The ``vborders`` entry point: one parser, one sub-command module per part of the system.

Each module in :data:`COMMANDS` defines ``register(subparsers)``, which adds its sub-command
and sets ``handler`` (``argparse.Namespace -> int``) on it. Domain errors
(:class:`~virtual_borders.errors.VirtualBordersError`) become one ``error:`` line and exit
status 2; bad arguments do the same.

Start-up: only the module of the command on the command line is imported (its one-line help
for ``vborders --help`` is kept in :data:`COMMANDS`), and each module imports its heavy
libraries (numpy, matplotlib, SciPy, numba kernels, ...) inside its handler, so that
``vborders --help``, ``vborders X --help`` and argument errors need no more than argparse.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NoReturn

from virtual_borders.errors import VirtualBordersError

__all__ = [
    "COMMANDS",
    "COMMAND_MODULES",
    "ArgumentParser",
    "Command",
    "build_parser",
    "main",
    "one_line",
]

EXIT_OK = 0
EXIT_BAD_INPUT = 2


@dataclass(frozen=True)
class Command:
    """One top-level sub-command: its name, its module in ``virtual_borders.cli`` and the
    one-line help that ``vborders --help`` shows (the same text the module registers)."""

    name: str
    module: str
    help: str


COMMANDS: tuple[Command, ...] = (
    Command(
        "demo", "demo_cmd", "a simulated person teaches borders with a laser pointer (no hardware)"
    ),
    Command(
        "teach",
        "teach_cmd",
        "make a virtual border from a recorded path and the last laser spot L*",
    ),
    Command(
        "borders",
        "borders_cmd",
        "list, edit, undo/redo, import and export the borders of a map's store",
    ),
    Command("map", "map_cmd", "inspect and convert ROS map_server maps"),
    Command(
        "detect", "detect_cmd", "find the laser spot in images (and its 3-D position with depth)"
    ),
    Command("plan", "plan_cmd", "plan a path on a map's costmap, with and without virtual borders"),
    Command("sim", "sim_cmd", "the built-in simulator: scenarios and rendered frames"),
    Command("evaluate", "evaluate_cmd", "reproduce the paper's experiments in simulation"),
    Command(
        "serve", "serve_cmd", "serve a web page to see, draw and edit the virtual borders of a map"
    ),
    Command("ros", "ros_cmd", "run the ROS 2 teaching node or the simulator as a ROS 2 graph"),
    Command("warm-up", "warmup_cmd", "compile the numba kernels once (cached on disk)"),
)

COMMAND_MODULES: tuple[str, ...] = tuple(c.module for c in COMMANDS)


class ArgumentParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one ``error:`` line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"error: {message} (see '{self.prog} --help')\n")


def _register(subparsers: argparse._SubParsersAction[ArgumentParser], command: Command) -> None:
    module = importlib.import_module(f"virtual_borders.cli.{command.module}")
    module.register(subparsers)


def build_parser(only: str | None = "") -> ArgumentParser:
    """The ``vborders`` parser.

    ``only=""`` (the default) registers every sub-command in full. ``only=None`` registers
    none: each is a placeholder with its one-line help (enough for ``vborders --help`` and
    for an unknown command). ``only=NAME`` registers that command in full and the others as
    placeholders, importing only NAME's module."""
    parser = ArgumentParser(
        prog="vborders",
        description=(
            "Teach a mobile robot virtual borders with a laser pointer: maps, borders, "
            "laser-spot detection, planning, the simulator, evaluation, a web page and ROS 2."
        ),
    )
    subparsers = parser.add_subparsers(
        title="commands", metavar="COMMAND", parser_class=ArgumentParser
    )
    for command in COMMANDS:
        if only in ("", command.name):
            _register(subparsers, command)
        else:
            subparsers.add_parser(command.name, help=command.help)
    return parser


def command_in(argv: Sequence[str]) -> str | None:
    """The sub-command named on the command line ``argv`` (its first word that is not an
    option), or None."""
    names = {c.name for c in COMMANDS}
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word if word in names else None
    return None


def _causes(exc: BaseException) -> list[BaseException]:
    """``exc`` and the exceptions it was raised from or while handling (nearest first)."""
    chain: list[BaseException] = []
    current: BaseException | None = exc
    while current is not None and current not in chain and len(chain) < 8:
        chain.append(current)
        current = current.__cause__ or current.__context__
    return chain


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line: a YAML parser's multi-line report (with the
    offending line and a caret) becomes "PROBLEM at line L, column C"; other line breaks
    become spaces."""
    text = str(exc)
    if "\n" not in text:
        return text
    for cause in _causes(exc)[1:]:
        mark = getattr(cause, "problem_mark", None)
        problem = getattr(cause, "problem", None)
        if mark is not None and problem and str(cause) in text:
            where = f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
            text = text.replace(str(cause), where)
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``vborders`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    words = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(only=command_in(words))
    args = parser.parse_args(words)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        status: int = handler(args)
    except VirtualBordersError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
