"""One simulated teaching run, scored against the scenario's ground truth.

A run is the paper's protocol: a simulated person teaches every ground-truth border of a
scenario with the laser pointer; the robot detects the spot in rendered frames, follows it
and records its (estimated) path; the taught keep-off cells are compared with the cells the
ground-truth borders give on the same prior (Jaccard index).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from virtual_borders.borders import Border, BorderKind, BorderLayer
from virtual_borders.evaluation.metrics import jaccard_index
from virtual_borders.interaction import FeedbackLog
from virtual_borders.sim import PersonProfile, RobotConfig, Scenario, Simulation
from virtual_borders.sim.marker_sim import CardHandling
from virtual_borders.sim.memo import IdentityMemo
from virtual_borders.sim.scenario import shared_scenario
from virtual_borders.teaching import (
    CommittedBorder,
    FeedbackTee,
    TeachingConfig,
    TeachingLog,
    TeachingSession,
    run_teaching,
)
from virtual_borders.teaching.devices import DeviceKind

__all__ = [
    "JSONValue",
    "ParamValue",
    "RunResult",
    "RunSpec",
    "TaughtRun",
    "ground_truth_layer",
    "ground_truth_mask",
    "polygons_not_closed",
    "run_once",
    "teach",
]


#: One flattened parameter of a run (a ``runs.csv`` cell before formatting).
ParamValue: TypeAlias = bool | int | float | str | None
#: A value ``json.dumps`` writes: scalars, lists and string-keyed objects of them.
JSONValue: TypeAlias = "ParamValue | list[JSONValue] | dict[str, JSONValue]"


@dataclass(frozen=True)
class RunSpec:
    """What one run is made of; every field ends up in ``runs.csv``.

    Attributes:
        scenario: scenario name (``vborders sim scenarios``).
        run: index of the run within its experiment.
        seed: the simulation's seed (person, noise, rendering).
        start_index: which of the scenario's start poses the robot starts from.
        profile: the simulated person.
        robot: the simulated robot (speed limits, localisation noise).
        teaching: the teaching run's settings (detector, follower, blink codes, borders).
        max_duration_s: simulated time after which a run is abandoned (s).
        device: the interaction device: the laser pointer, or marker cards.
        cards: how the person holds the marker cards (marker runs only).
    """

    scenario: str
    run: int = 0
    seed: int = 0
    start_index: int = 0
    profile: PersonProfile = field(default_factory=PersonProfile.expert)
    robot: RobotConfig = field(default_factory=RobotConfig)
    teaching: TeachingConfig = field(default_factory=TeachingConfig)
    max_duration_s: float = 600.0
    device: DeviceKind = DeviceKind.POINTER
    cards: CardHandling = field(default_factory=CardHandling)


@dataclass(frozen=True)
class RunResult:
    """The score of one run: Jaccard index, lengths (m) and times (s).

    ``error`` is empty for a run that ran; for a run that failed every attempt it holds the
    error (that run is recorded with ``completed`` false and nothing taught, see
    :func:`virtual_borders.evaluation.cluster.failed_result`).

    ``polygons_not_closed`` counts the ground-truth polygons that were taught as separating
    curves (the recording ended more than ``close_distance_m`` from its start, so the border
    was extended to the walls; committed borders are paired with the ground truth in
    teaching order); ``not_closed_warnings`` counts the committed borders that got the
    session's not-closed warning (a separating curve whose recording nearly closed, see
    :func:`virtual_borders.borders.not_closed_warning`); ``area_warnings`` those that got the
    large-area warning (:func:`virtual_borders.borders.area_warning`). A run records both
    here and prints neither (its session does not log them).
    """

    scenario: str
    run: int
    seed: int
    start_index: int
    jaccard: float
    border_length_m: float
    taught_length_m: float
    teaching_time_s: float
    total_time_s: float
    borders_expected: int
    borders_taught: int
    completed: bool
    wall_time_s: float
    parameters: dict[str, ParamValue] = field(default_factory=dict)
    error: str = ""
    device: str = DeviceKind.POINTER.value
    polygons_not_closed: int = 0
    not_closed_warnings: int = 0
    area_warnings: int = 0


@dataclass(frozen=True, eq=False)
class TaughtRun:
    """Everything a run produced, for pictures and summaries (not just the score)."""

    spec: RunSpec
    scenario: Scenario
    session: TeachingSession
    simulation: Simulation
    feedback: FeedbackLog
    log: TeachingLog
    result: RunResult


def ground_truth_layer(scenario: Scenario) -> BorderLayer:
    """The scenario's ground-truth borders applied to its prior, in order."""
    borders = [
        Border(
            id=f"gt-{i}-" + "-".join(gt.name.split()),
            kind=BorderKind(gt.kind),
            points=np.asarray(gt.points, dtype=np.float64),
            keep_off=(float(gt.keep_off[0]), float(gt.keep_off[1])),
            created_s=0.0,
        )
        for i, gt in enumerate(scenario.ground_truth)
    ]
    return BorderLayer(scenario.prior, borders)


def ground_truth_mask(scenario: Scenario) -> npt.NDArray[np.bool_]:
    """Cells the ground-truth borders keep off (line and fill)."""
    return ground_truth_layer(scenario).keep_off_mask()


_TRUTH: IdentityMemo[npt.NDArray[np.bool_]] = IdentityMemo(16)


def _truth(scenario: Scenario) -> npt.NDArray[np.bool_]:
    """:func:`ground_truth_mask`, made once per scenario object (a scenario is immutable)."""

    def make() -> npt.NDArray[np.bool_]:
        mask = ground_truth_mask(scenario)
        mask.flags.writeable = False
        return mask

    return _TRUTH.get((scenario,), make)


def teach(
    spec: RunSpec,
    scenario: Scenario | None = None,
    on_frame: Callable[[TeachingLog], None] | None = None,
    *,
    region_rendering: bool = True,
) -> TaughtRun:
    """Carry out one simulated teaching run and score it. Without ``scenario``, the spec's is
    :func:`~virtual_borders.sim.scenario.shared_scenario`'s: loaded once per process, so
    that the runs of a scenario share its world and renderer tables. ``region_rendering``
    (the laser pointer's runs): the camera renders only the pixels the session reads
    (``Simulation``'s option; the same run to the bit), False renders every frame in full."""
    started = time.perf_counter()
    scen = scenario if scenario is not None else shared_scenario(spec.scenario)
    sim, session, log_feedback = _simulated_session(spec, scen, region_rendering)

    def clock() -> float:
        log_feedback.clock_s = sim.clock_s
        return sim.clock_s

    log = run_teaching(
        sim,
        session,
        done=lambda: sim.done,
        clock=clock,
        max_duration_s=spec.max_duration_s,
        on_frame=on_frame,
    )
    truth = _truth(scen)
    taught = session.layer.keep_off_mask()
    result = RunResult(
        scenario=spec.scenario,
        run=spec.run,
        seed=spec.seed,
        start_index=spec.start_index,
        jaccard=jaccard_index(taught, truth),
        border_length_m=float(sum(gt.length_m for gt in scen.ground_truth)),
        taught_length_m=float(sum(c.border.length_m for c in session.committed)),
        teaching_time_s=float(sum(c.record_time_s for c in session.committed)),
        total_time_s=float(sim.clock_s),
        borders_expected=len(scen.ground_truth),
        borders_taught=len(session.layer.borders),
        completed=bool(sim.done) and not log.timed_out,
        wall_time_s=time.perf_counter() - started,
        parameters=spec_parameters(spec),
        device=spec.device.value,
        polygons_not_closed=polygons_not_closed(session.committed, scen),
        not_closed_warnings=sum(c.warning is not None for c in session.committed),
        area_warnings=sum(c.area_warning is not None for c in session.committed),
    )
    return TaughtRun(spec, scen, session, sim, log_feedback, log, result)


def polygons_not_closed(committed: Sequence[CommittedBorder], scenario: Scenario) -> int:
    """How many of the scenario's ground-truth polygons came out as separating curves,
    pairing the committed borders with the ground truth in teaching order."""
    return sum(
        gt.kind is BorderKind.POLYGON and c.border.kind is BorderKind.SEPARATING
        for c, gt in zip(committed, scenario.ground_truth, strict=False)
    )


def _simulated_session(
    spec: RunSpec, scen: Scenario, region_rendering: bool = True
) -> tuple[Simulation, TeachingSession, FeedbackLog]:
    """The simulation and the teaching session of ``spec``'s device (marker cards: every
    frame rendered in full, the card drawn into it)."""
    log_feedback = FeedbackLog()
    if spec.device is DeviceKind.MARKER:
        from virtual_borders.sim.marker_sim import MarkerSimulation
        from virtual_borders.teaching.devices import MarkerDevice, MarkerDeviceConfig

        cards = MarkerSimulation(
            scen,
            spec.profile,
            spec.seed,
            handling=spec.cards,
            start_index=spec.start_index,
            robot=spec.robot,
        )
        device = MarkerDevice(MarkerDeviceConfig(markers=cards.handling.markers))
        feedback = FeedbackTee(cards, log_feedback)
        session = TeachingSession(
            scen.prior, feedback, spec.teaching, device=device, log_warnings=False
        )
        return cards, session, log_feedback
    sim = Simulation(
        scen,
        spec.profile,
        spec.seed,
        start_index=spec.start_index,
        robot=spec.robot,
        region_rendering=region_rendering,
    )
    feedback = FeedbackTee(sim, log_feedback)
    session = TeachingSession(scen.prior, feedback, spec.teaching, log_warnings=False)
    return sim, session, log_feedback


def run_once(spec: RunSpec) -> RunResult:
    """One run's score (picklable entry point for parallel workers)."""
    return teach(spec).result


def spec_parameters(spec: RunSpec) -> dict[str, ParamValue]:
    """Every scalar parameter that produced a run, flattened as ``group.name``."""
    from dataclasses import asdict, is_dataclass

    flat: dict[str, ParamValue] = {"max_duration_s": spec.max_duration_s}
    for group, value in (
        ("profile", spec.profile),
        ("robot", spec.robot),
        ("teaching", spec.teaching),
        *((("cards", spec.cards),) if spec.device is DeviceKind.MARKER else ()),
    ):
        if is_dataclass(value) and not isinstance(value, type):
            _flatten(group, asdict(value), flat)
    return flat


def _flatten(prefix: str, value: object, out: dict[str, ParamValue]) -> None:
    if isinstance(value, dict):
        for key, inner in value.items():
            _flatten(f"{prefix}.{key}", inner, out)
    elif isinstance(value, (tuple, list)):
        out[prefix] = " ".join(str(v) for v in value)
    elif value is None or isinstance(value, (bool, int, float, str)):
        out[prefix] = value
    else:
        out[prefix] = str(value)


def with_run(spec: RunSpec, run: int, seed: int, start_index: int) -> RunSpec:
    """A copy of ``spec`` for another run number, seed and start pose."""
    return replace(spec, run=run, seed=seed, start_index=start_index)
