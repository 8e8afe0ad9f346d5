"""Running an experiment's runs locally (processes) or on a Dask distributed cluster.

Both paths run each :class:`~virtual_borders.evaluation.runs.RunSpec` (which carries its own
seed, so where a run is computed does not change its result) and give the results in the
order of the specs. A run that raises is tried once more; a run whose worker dies is
rescheduled by the Dask scheduler (its ``allowed-failures``) and, if the scheduler gives up,
tried once more too. A run that fails again is recorded as a failed run (:func:`failed_result`:
not completed, nothing taught, the error in ``RunResult.error``), never dropped.

Dask is imported only here and only for ``cluster=`` (the optional ``cluster`` extra:
``pip install 'virtual-borders[cluster]'``). Every worker needs this package installed (the
same version): only the specs and the function's name travel to the workers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import TYPE_CHECKING

from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.runs import RunResult, RunSpec, run_once, spec_parameters

if TYPE_CHECKING:
    from distributed import Future as DaskFuture

__all__ = [
    "ATTEMPTS",
    "CONNECT_TIMEOUT_S",
    "Progress",
    "RunFn",
    "failed_result",
    "run_local",
    "run_on_cluster",
]

#: Seconds to wait for the scheduler at ``--cluster ADDRESS`` before giving up.
CONNECT_TIMEOUT_S = 10.0

#: How often a run is tried before it is recorded as failed (the first try and one retry).
ATTEMPTS = 2

RunFn = Callable[[RunSpec], RunResult]
Progress = Callable[[int, int, RunResult], None]


def _describe(error: BaseException) -> str:
    text = " ".join(str(error).split()) or "no message"
    return f"{type(error).__name__}: {text}"[:300]


def failed_result(spec: RunSpec, error: str, wall_time_s: float = math.nan) -> RunResult:
    """The row of a run that failed every attempt: not completed, nothing taught (Jaccard 0,
    the honest accuracy of a run that taught nothing), the ground truth's size if the
    scenario loads, the error message in ``error``."""
    length, expected = math.nan, 0
    try:
        from virtual_borders.sim import load_scenario

        scenario = load_scenario(spec.scenario)
        length = float(sum(gt.length_m for gt in scenario.ground_truth))
        expected = len(scenario.ground_truth)
    except Exception:  # the scenario itself may be what failed
        pass
    return RunResult(
        scenario=spec.scenario,
        run=spec.run,
        seed=spec.seed,
        start_index=spec.start_index,
        jaccard=0.0,
        border_length_m=length,
        taught_length_m=0.0,
        teaching_time_s=0.0,
        total_time_s=0.0,
        borders_expected=expected,
        borders_taught=0,
        completed=False,
        wall_time_s=wall_time_s,
        parameters=spec_parameters(spec),
        error=error,
        device=spec.device.value,
    )


@dataclass
class _Book:
    """The results so far, in spec order, and how often each spec was tried."""

    specs: Sequence[RunSpec]
    progress: Progress | None
    started: float

    def __post_init__(self) -> None:
        self.results: list[RunResult | None] = [None] * len(self.specs)
        self.tries = [0] * len(self.specs)
        self.done = 0

    def record(self, i: int, result: RunResult) -> None:
        self.results[i] = result
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, len(self.specs), result)

    def failed(self, i: int, error: BaseException) -> bool:
        """Count a failed try of spec ``i``; True when it is to be tried again (else it is
        recorded as failed)."""
        if self.tries[i] < ATTEMPTS:
            return True
        self.record(i, failed_result(self.specs[i], _describe(error)))
        return False

    def final(self) -> list[RunResult]:
        return [r for r in self.results if r is not None]


def run_local(
    specs: Sequence[RunSpec], jobs: int = 1, progress: Progress | None = None, run: RunFn = run_once
) -> list[RunResult]:
    """Run every spec in this process (``jobs`` = 1) or in ``jobs`` local processes."""
    if jobs < 1:
        raise ConfigError("jobs must be at least 1")
    book = _Book(specs, progress, time.perf_counter())
    if jobs == 1:
        for i, spec in enumerate(specs):
            while True:
                book.tries[i] += 1
                try:
                    book.record(i, run(spec))
                    break
                except Exception as exc:  # a failed run is retried, then recorded
                    if not book.failed(i, exc):
                        break
        return book.final()
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        pending: dict[Future[RunResult], int] = {}

        def submit(i: int) -> None:
            book.tries[i] += 1
            pending[pool.submit(run, specs[i])] = i

        for i in range(len(specs)):
            submit(i)
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                i = pending.pop(future)
                error = future.exception()
                if error is None:
                    book.record(i, future.result())
                elif book.failed(i, error):
                    submit(i)
    return book.final()


def _exception_of(future: DaskFuture) -> BaseException:
    """The error of a task that did not finish (a cancelled one has none of its own)."""
    try:
        error = future.exception()
    except Exception as exc:  # cancelled: the scheduler lost it
        return exc
    return error if isinstance(error, BaseException) else RuntimeError(f"task {future.status}")


def run_on_cluster(
    specs: Sequence[RunSpec],
    address: str,
    progress: Progress | None = None,
    run: RunFn = run_once,
) -> list[RunResult]:
    """Run every spec as one task on the Dask distributed scheduler at ``address``
    (``tcp://host:8786``); results in spec order. ConfigError when the scheduler cannot be
    reached or Dask is not installed."""
    try:
        from distributed import Client, as_completed
    except ImportError as exc:
        raise ConfigError(
            "--cluster needs Dask distributed: pip install 'virtual-borders[cluster]'"
        ) from exc
    book = _Book(specs, progress, time.perf_counter())
    try:
        client = Client(address, set_as_default=False, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    with client:
        pending: dict[str, int] = {}

        def submit(i: int) -> DaskFuture:
            book.tries[i] += 1
            key = f"vborders-run-{i}-seed-{specs[i].seed}-try-{book.tries[i]}"
            future = client.submit(run, specs[i], key=key, pure=False)
            pending[future.key] = i
            return future

        queue = as_completed([submit(i) for i in range(len(specs))], loop=client.loop)
        for future in queue:
            i = pending.pop(future.key)
            if future.status == "finished":
                book.record(i, future.result())
            else:
                error = _exception_of(future)
                if book.failed(i, error):
                    queue.add(submit(i))
            future.release()
    return book.final()
