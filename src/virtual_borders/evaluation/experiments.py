"""The paper's experiments in simulation: single user, multiple users, and parameter sweeps.

Single user (the paper's trained user): the ten lab maps, ``runs`` runs each with the
``expert`` profile, each run from another start pose. Multiple users: ``users`` first-time
users, each drawn from the ``novice`` distribution, teach the 2.00 m x 1.25 m carpet once.
A sweep varies one parameter of a fixed set-up. Seeds are derived from one base seed, so the
same seed gives the same numbers whatever ``jobs`` is.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from virtual_borders.configtree import find_leaf, rebuild_config
from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.runs import RunResult, RunSpec, run_once, with_run
from virtual_borders.sim import PersonProfile, load_scenario, scenario_names
from virtual_borders.sim.marker_sim import CardHandling
from virtual_borders.sim.person.profile import NovicePopulation
from virtual_borders.teaching.devices import DeviceKind

__all__ = [
    "SWEEP_ALIASES",
    "ExperimentResult",
    "multi_user_specs",
    "run_specs",
    "set_parameter",
    "single_user_specs",
    "sweep_specs",
    "with_devices",
]

#: Short names for the parameters a user most often sweeps, as dotted paths into a RunSpec.
SWEEP_ALIASES: dict[str, str] = {
    "tremor": "profile.tremor_rad",
    "localisation-noise": "robot.drift_std_m",
    "robot-speed": "teaching.follower.max_linear_mps",
    "close-distance": "teaching.borders.close_distance_m",
}

Progress = Callable[[int, int, RunResult], None]


@dataclass(frozen=True)
class ExperimentResult:
    """All runs of one experiment, with the values a sweep varied (if any)."""

    name: str
    runs: tuple[RunResult, ...]
    sweep_parameter: str | None = None
    sweep_values: tuple[float, ...] = field(default_factory=tuple)


def _seed(base: int, *keys: int) -> int:
    return int(np.random.SeedSequence([base, *keys]).generate_state(1)[0])


def lab_scenarios() -> list[str]:
    """The paper's ten lab ground-truth maps, in order."""
    return [n for n in scenario_names() if n.startswith("lab-")]


def single_user_specs(
    runs: int = 5, seed: int = 0, scenarios: Sequence[str] | None = None
) -> list[RunSpec]:
    """The single-user experiment: every lab map, ``runs`` runs, expert, varied start poses."""
    if runs < 1:
        raise ConfigError("runs must be at least 1")
    labs = lab_scenarios()
    names = list(scenarios) if scenarios is not None else labs
    specs: list[RunSpec] = []
    for position, name in enumerate(names):
        # A lab map's seeds follow its place among the ten, not in the list given, so that
        # `--maps lab-03` repeats lab-03's runs of the whole experiment.
        m = labs.index(name) if name in labs else len(labs) + position
        starts = len(load_scenario(name).start_poses)
        for r in range(runs):
            base = RunSpec(scenario=name, profile=PersonProfile.expert())
            specs.append(with_run(base, r, _seed(seed, 1, m, r), r % starts))
    return specs


def multi_user_specs(
    users: int = 15,
    seed: int = 0,
    scenario: str = "carpet",
    *,
    base: PersonProfile | None = None,
    population: NovicePopulation | None = None,
) -> list[RunSpec]:
    """The multiple-user experiment: ``users`` novices drawn from the profile's distribution
    (around ``base``, default :meth:`PersonProfile.novice`, with ``population``'s spreads)."""
    if users < 1:
        raise ConfigError("users must be at least 1")
    starts = len(load_scenario(scenario).start_poses)
    specs = []
    for u in range(users):
        rng = np.random.default_rng(_seed(seed, 2, u))
        profile = PersonProfile.sample(rng, population, base=base)
        # the same user's marker handling, from its own stream (the profile's draws unchanged)
        cards = CardHandling.sample(np.random.default_rng(_seed(seed, 5, u)))
        user = RunSpec(scenario=scenario, profile=profile, cards=cards)
        specs.append(with_run(user, u, _seed(seed, 3, u), u % starts))
    return specs


def with_devices(specs: Sequence[RunSpec], devices: Sequence[DeviceKind]) -> list[RunSpec]:
    """Every spec once per device, device by device: the same runs, persons and seeds for
    each device, so that the devices are compared on paired runs."""
    if not devices:
        raise ConfigError("at least one device is needed")
    return [replace(spec, device=device) for device in devices for spec in specs]


def set_parameter(spec: RunSpec, path: str, value: float) -> RunSpec:
    """A copy of ``spec`` with the number at the dotted field ``path`` (or a SWEEP_ALIASES
    name) set to ``value``, through the shared walk of :mod:`virtual_borders.configtree`.

    An unknown name (the error lists the valid fields where the name went wrong), a leaf that
    is not an int or float (an int leaf takes whole values only) and a value the dataclasses
    refuse are ConfigErrors naming the parameter."""
    dotted = SWEEP_ALIASES.get(path, path)
    leaf = find_leaf(spec, dotted)
    if leaf.kind not in (int, float):
        raise ConfigError(f"parameter {dotted!r} is not a number")
    number = leaf.parse(value)
    try:
        return rebuild_config(spec, {dotted: number})
    except ConfigError as exc:
        raise ConfigError(f"{dotted} = {value}: {exc}") from exc


def sweep_specs(
    parameter: str,
    values: Sequence[float],
    runs: int = 3,
    seed: int = 0,
    scenario: str = "carpet",
) -> list[RunSpec]:
    """``runs`` expert runs on ``scenario`` for every value of ``parameter``, the rest fixed."""
    if not values:
        raise ConfigError("a sweep needs at least one value")
    if runs < 1:
        raise ConfigError("runs must be at least 1")
    starts = len(load_scenario(scenario).start_poses)
    specs = []
    for v, value in enumerate(values):
        base = set_parameter(RunSpec(scenario=scenario), parameter, value)
        for r in range(runs):
            # The same seeds for every value: only the parameter differs between the curves.
            specs.append(with_run(base, v * runs + r, _seed(seed, 4, r), r % starts))
    return specs


def run_specs(
    specs: Sequence[RunSpec],
    jobs: int = 1,
    progress: Progress | None = None,
    *,
    cluster: str | None = None,
    run: Callable[[RunSpec], RunResult] = run_once,
) -> list[RunResult]:
    """Run every spec, in ``jobs`` local processes or, with ``cluster`` (a Dask scheduler
    address), as tasks on that cluster; results in the order of ``specs``. A run that fails
    is tried once more and then recorded as failed (see :mod:`.cluster`)."""
    from virtual_borders.evaluation.cluster import run_local, run_on_cluster

    if cluster is not None:
        return run_on_cluster(specs, cluster, progress, run)
    return run_local(specs, jobs, progress, run)
