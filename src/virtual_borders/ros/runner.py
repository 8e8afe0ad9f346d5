"""Running one rclpy node until SIGINT/SIGTERM, with a last word (a zero velocity) before the
context shuts down.

rclpy's own signal handler shuts the context down at once, after which nothing can be
published; this runner installs its own handlers, so a node can stop the robot on shutdown.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import TypeVar

import rclpy
import rclpy.logging
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from virtual_borders.errors import ConfigError

__all__ = ["rclpy_origin", "ros_arguments", "spin_node"]

N = TypeVar("N", bound=Node)


def rclpy_origin() -> str:
    """Which rclpy this process imported: its path, and the wheel's version or the sourced
    ROS 2 distribution (said at start-up, so a mix-up between the wheels and a system ROS 2
    installation shows at once)."""
    import os
    from importlib import metadata

    where = str(Path(rclpy.__file__).parent)
    try:
        version = f"wheel ros-rclpy {metadata.version('ros-rclpy')}"
    except metadata.PackageNotFoundError:
        version = f"ROS_DISTRO={os.environ.get('ROS_DISTRO', '?')}"
    return f"rclpy from {where} ({version})"


def ros_arguments(
    params: Sequence[str] = (), remaps: Sequence[str] = (), params_file: str | None = None
) -> list[str]:
    """``--ros-args`` for ``-p NAME:=VALUE`` parameters, ``-r FROM:=TO`` remaps and a YAML
    parameters file."""
    args: list[str] = ["--ros-args"]
    if params_file:
        args += ["--params-file", params_file]
    for p in params:
        args += ["-p", p]
    for r in remaps:
        args += ["-r", r]
    return args


def spin_node(
    make_node: Callable[[Context], N],
    ros_args: Sequence[str],
    *,
    on_shutdown: Callable[[N], None] | None = None,
    should_stop: Callable[[N], bool] | None = None,
    flush_s: float = 0.3,
) -> int:
    """Create ``make_node(context)``, spin it until SIGINT/SIGTERM or ``should_stop(node)``,
    call ``on_shutdown(node)``, spin ``flush_s`` seconds more so its messages leave, and shut
    down. Returns 0."""
    context = rclpy.Context()
    try:
        rclpy.init(
            args=["vborders", *ros_args],
            context=context,
            signal_handler_options=SignalHandlerOptions.NO,
        )
    except RuntimeError as exc:  # rcl rejects malformed --ros-args
        raise ConfigError(f"bad ROS arguments {' '.join(ros_args)}: {exc}") from exc
    stop = threading.Event()

    def _handler(_signum: int, _frame: FrameType | None) -> None:
        stop.set()

    previous = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    node: N | None = None
    rclpy.logging.get_logger("vborders").info(rclpy_origin())
    executor = SingleThreadedExecutor(context=context)
    try:
        node = make_node(context)
        executor.add_node(node)
        while not stop.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.05)
            if should_stop is not None and should_stop(node):
                break
    finally:
        # the last word (a zero velocity) on every exit: signal, should_stop or an exception
        if node is not None and on_shutdown is not None and context.ok():
            on_shutdown(node)
            _flush(executor, flush_s)
        for sig, old in previous.items():
            signal.signal(sig, old)
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        if context.ok():
            context.try_shutdown()
    return 0


def _flush(executor: SingleThreadedExecutor, duration_s: float) -> None:
    import time

    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
