"""The compiled (numba) kernels' warm-ups, listed in one place.

numba compiles a kernel on its first call and caches the machine code on disk, so the first
run after an install pays the compile (the detector's kernels take about 11 s) and every later
run loads it in milliseconds. :data:`WARM_UPS` lists every set of kernels with the names of
its entry kernels and a function that calls each of them once; ``vborders warm-up`` (run by
``make demo`` and ``make test`` after installing) fills the cache, and :func:`ensure_warm`,
called by the commands that use kernels before their first frame, announces a compile with
one line and a progress indication instead of a silent pause.

Whether a set is cold is read from numba's own cache index files: a kernel whose index is
missing, of another numba version or of other source (numba's source stamp) has nothing
cached. This reads a few small files and compiles nothing. To add a set of kernels, add a
:class:`WarmUp` to :data:`WARM_UPS`.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TextIO

__all__ = ["WARM_UPS", "WarmUp", "cold_warm_ups", "ensure_warm", "is_cold", "warm_up_all"]


def _warm_detector() -> None:
    from virtual_borders.detection.detector import LaserSpotDetector

    LaserSpotDetector().warm_up()


def _warm_renderer() -> None:
    from virtual_borders.sim.render.fast import warm_up_renderer

    warm_up_renderer()


@dataclass(frozen=True)
class WarmUp:
    """One set of compiled kernels.

    Attributes:
        name: what the user reads ("the laser-spot detector's kernels").
        kernels: the dotted names (``module.function``) of the numba kernels that ``run``
            compiles (the entry points; what they call is compiled and cached with them).
            Only these are checked, so a kernel only tests call is no reason to compile.
        run: calls every kernel of the set once with each argument type used in practice.
        compile_s: about how long a cold compile takes on a 2-core machine, in seconds.
    """

    name: str
    kernels: tuple[str, ...]
    run: Callable[[], None]
    compile_s: float


WARM_UPS: tuple[WarmUp, ...] = (
    WarmUp(
        "the laser-spot detector's kernels",
        (
            "virtual_borders.detection.kernels.blobs.blob_rows",
            "virtual_borders.detection.kernels.blobs.cell_groups",
            "virtual_borders.detection.kernels.blobs.region_spots",
            "virtual_borders.detection.kernels.depth.depth_rows",
            "virtual_borders.detection.kernels.depth.spot_depths",
            "virtual_borders.detection.kernels.forest.leaf_values",
            "virtual_borders.detection.kernels.frame.frame_detections",
            "virtual_borders.detection.kernels.frame.frame_spots",
            "virtual_borders.detection.kernels.pixels.rect_stages_red",
            "virtual_borders.detection.kernels.pixels.red_and_grey",
            "virtual_borders.detection.kernels.pixels.value_and_cells",
        ),
        _warm_detector,
        11.0,
    ),
    WarmUp(
        "the simulator's renderer kernels",
        (
            "virtual_borders.sim.render.kernels.cast_rays",
            "virtual_borders.sim.render.kernels.wall_bins",
            "virtual_borders.sim.render.kernels.scene_pass",
            "virtual_borders.sim.render.kernels.finish_pass",
            "virtual_borders.sim.render.kernels.redepth",
            "virtual_borders.sim.render.kernels.laser_light",
            "virtual_borders.sim.render.kernels.splat",
        ),
        _warm_renderer,
        21.0,
    ),
)


def is_cold(warm_up: WarmUp) -> bool:
    """True when any kernel of ``warm_up`` has nothing in numba's disk cache (its index file
    is missing, stale or unreadable) or is not a numba kernel; imports the modules (and
    numba) but compiles nothing."""
    from numba.core.dispatcher import Dispatcher

    for name in warm_up.kernels:
        module_name, _, function = name.rpartition(".")
        kernel = getattr(importlib.import_module(module_name), function, None)
        if not isinstance(kernel, Dispatcher) or not _cached(kernel):
            return True
    return False


def _cached(dispatcher: object) -> bool:
    """Whether numba's index of ``dispatcher`` lists at least one compiled signature (numba's
    private cache API; anything unexpected counts as not cached)."""
    try:
        overloads = dispatcher._cache._cache_file._load_index()  # type: ignore[attr-defined]
    except Exception:  # an unreadable or foreign index is a cold cache
        return False
    return bool(overloads)


def cold_warm_ups() -> list[WarmUp]:
    """The sets of :data:`WARM_UPS` that are cold."""
    return [w for w in WARM_UPS if is_cold(w)]


def _run_announced(warm_up: WarmUp, stream: TextIO) -> float:
    """Run ``warm_up`` with one line saying so and a spinner with the elapsed time (on a
    terminal); returns the seconds it took."""
    from rich.console import Console

    console = Console(file=stream, highlight=False, soft_wrap=True)
    console.print(
        f"compiling {warm_up.name} once (about {warm_up.compile_s:.0f} s; "
        "cached on disk afterwards; 'vborders warm-up' does it ahead)"
    )
    start = time.perf_counter()
    with console.status(f"compiling {warm_up.name} ..."):
        warm_up.run()
    return time.perf_counter() - start


def ensure_warm(stream: TextIO | None = None) -> list[WarmUp]:
    """Compile every cold set of kernels now, each announced on ``stream`` (default stderr)
    with one line and a progress spinner; returns the sets it compiled. Warm sets cost only
    the index check."""
    out = sys.stderr if stream is None else stream
    compiled = cold_warm_ups()
    for warm_up in compiled:
        seconds = _run_announced(warm_up, out)
        print(f"compiled {warm_up.name} in {seconds:.1f} s", file=out)
    return compiled


def warm_up_all(stream: TextIO | None = None) -> None:
    """Run every warm-up (cold ones announced, warm ones a cheap load from the cache)."""
    out = sys.stderr if stream is None else stream
    for warm_up in WARM_UPS:
        if is_cold(warm_up):
            seconds = _run_announced(warm_up, out)
            print(f"compiled {warm_up.name} in {seconds:.1f} s", file=out)
        else:
            warm_up.run()
            print(f"{warm_up.name}: already compiled (numba's disk cache)", file=out)
