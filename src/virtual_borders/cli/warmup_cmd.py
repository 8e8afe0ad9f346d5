"""``vborders warm-up``: compile the numba kernels once so that no later command waits."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``warm-up`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "warm-up",
        help="compile the numba kernels once (cached on disk)",
        description=(
            "Compile every set of compiled kernels (the laser-spot detector's, ...) that "
            "numba's disk cache does not hold yet, so that the first 'vborders detect', "
            "'demo' or 'evaluate' does not wait for it. 'make demo' and 'make test' run it "
            "after installing. --check only reports whether a compile is due (exit 1 if so)."
        ),
    )
    parser.add_argument(
        "--check", action="store_true", help="only say which kernels are not compiled yet"
    )
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from virtual_borders.warmup import cold_warm_ups, warm_up_all

    if args.check:
        cold = cold_warm_ups()
        for warm_up in cold:
            print(f"not compiled yet: {warm_up.name}")
        if not cold:
            print("all kernels are compiled (numba's disk cache)")
        return 1 if cold else 0
    warm_up_all()
    return 0
