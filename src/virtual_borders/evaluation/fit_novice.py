"""Fit the simulated novice to the paper's first-time users (issue 18, item 4).

The multiple-user experiment draws its participants around :meth:`PersonProfile.novice` with
the spreads of :class:`NovicePopulation`. :class:`NoviceModel` names the few numbers of that
distribution a fit varies: what a first-time user believes of the robot (how much farther and
wider than it does they think it sees the dot, how much nearer the dot they think it stops:
:mod:`virtual_borders.sim.person.belief`) and how fast they learn the truth (the fraction of
each wrong belief one lesson removes), plus the hand's tremor, code errors (miscounted blink
codes) and lag (reaction time).

:func:`fit_novice` is a coarse coordinate search: starting from the current novice, it tries
each parameter's levels in turn (the others at the best values so far) and keeps a level when
the score improves; it stops as soon as a candidate lies inside the paper's band. Each
candidate is scored on ``users`` participants with fixed seeds (the same for every
candidate), by the figures the evaluation reports against the paper's: the mean Jaccard index
of all runs (a run that failed or timed out counts 0) and the mean teaching time (the time in
Record, summed over the borders) of the completed runs. The score is the sum of both squared
distances from the paper's means in units of the paper's standard deviations; a candidate is
*in the band* when both distances are at most 1 (66.4 +- 8.3 %, 112 +- 24 s).

The fit's seed differs from the experiment's (``vborders evaluate multi-user`` uses seed 0):
the fitted model is then checked on participants it was not fitted on.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

from virtual_borders.atomic import write_text_atomic
from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.report import PAPER, PaperFigures, summarize
from virtual_borders.evaluation.runs import RunResult, RunSpec, run_once
from virtual_borders.sim.person.profile import NovicePopulation, PersonProfile

__all__ = [
    "DEFAULT_LEVELS",
    "Candidate",
    "FitResult",
    "NoviceModel",
    "band_distance",
    "fit_novice",
    "load_fit",
    "parse_levels",
    "write_fit",
]


@dataclass(frozen=True, slots=True)
class NoviceModel:
    """The novice distribution's fitted numbers (the typical participant's: the centre of the
    draws); the rest of :meth:`PersonProfile.novice` and :class:`NovicePopulation` stays as
    it is.

    Attributes:
        reach_excess_m: how much farther than it does the typical participant believes the
            robot sees the dot (m).
        angle_excess_rad: how much wider, on each side (rad).
        stop_short_m: how much nearer the dot they believe it stops (m).
        learning_rate: the fraction of each wrong belief one lesson removes (0..1).
        tremor_rad: the typical hand tremor (rad, std of the angular jitter).
        miscount_rate: probability that a blink code has a wrong number of pulses.
        reaction_time_s: the lag between the LED changing and the participant acting (s).
    """

    reach_excess_m: float
    angle_excess_rad: float
    stop_short_m: float
    learning_rate: float
    tremor_rad: float
    miscount_rate: float
    reaction_time_s: float

    @classmethod
    def current(cls) -> NoviceModel:
        """The numbers of today's :meth:`PersonProfile.novice`."""
        base = PersonProfile.novice()
        return cls(
            reach_excess_m=base.believed_reach_excess_m,
            angle_excess_rad=base.believed_angle_excess_rad,
            stop_short_m=base.believed_stop_short_m,
            learning_rate=base.learning_rate,
            tremor_rad=base.tremor_rad,
            miscount_rate=base.miscount_rate,
            reaction_time_s=base.reaction_time_s,
        )

    def profile(self) -> PersonProfile:
        """The typical participant (the centre of the draws); ConfigError for numbers a
        profile refuses."""
        return replace(
            PersonProfile.novice(),
            believed_reach_excess_m=self.reach_excess_m,
            believed_angle_excess_rad=self.angle_excess_rad,
            believed_stop_short_m=self.stop_short_m,
            learning_rate=self.learning_rate,
            tremor_rad=self.tremor_rad,
            miscount_rate=self.miscount_rate,
            reaction_time_s=self.reaction_time_s,
        )

    def population(self) -> NovicePopulation:
        """The spreads around :meth:`profile` (today's)."""
        return NovicePopulation()

    def with_value(self, name: str, value: float) -> NoviceModel:
        """A copy with the field ``name`` set to ``value`` (ConfigError for another name)."""
        if name not in {f.name for f in fields(self)}:
            names = ", ".join(f.name for f in fields(self))
            raise ConfigError(f"unknown novice parameter {name!r} (one of {names})")
        return replace(self, **{name: float(value)})


#: The coarse levels tried per parameter, in the order the search visits them: the beliefs
#: and the learning rate first (they set how often the robot loses the dot, which costs time
#: and, where the person gives up, accuracy), then tremor, code errors and lag.
DEFAULT_LEVELS: dict[str, tuple[float, ...]] = {
    "angle_excess_rad": (0.2, 0.35, 0.5),
    "learning_rate": (0.3, 0.15, 0.08),
    "reach_excess_m": (0.5, 1.0),
    "stop_short_m": (0.2, 0.35),
    "tremor_rad": (0.02,),
    "miscount_rate": (0.25,),
    "reaction_time_s": (1.5,),
}


def band_distance(jaccard: float, time_s: float, paper: PaperFigures) -> tuple[float, float]:
    """How far (in the paper's standard deviations, signed) a mean Jaccard index and a mean
    teaching time lie from the paper's means."""
    return (
        (jaccard - paper.jaccard_mean) / paper.jaccard_sd,
        (time_s - paper.time_mean_s) / paper.time_sd_s,
    )


@dataclass(frozen=True)
class Candidate:
    """One evaluated model: its mean figures, their distances from the paper's and the score."""

    model: NoviceModel
    jaccard_mean: float
    time_mean_s: float
    completed: int
    runs: int
    z_jaccard: float
    z_time: float

    @property
    def score(self) -> float:
        """Sum of the squared distances (0 at the paper's means)."""
        return self.z_jaccard**2 + self.z_time**2

    @property
    def in_band(self) -> bool:
        """Both means within one of the paper's standard deviations."""
        return abs(self.z_jaccard) <= 1.0 and abs(self.z_time) <= 1.0

    def as_json(self) -> dict[str, float | int | bool | dict[str, float]]:
        return {
            "model": asdict(self.model),
            "jaccard_mean": self.jaccard_mean,
            "time_mean_s": self.time_mean_s,
            "completed": self.completed,
            "runs": self.runs,
            "z_jaccard": self.z_jaccard,
            "z_time": self.z_time,
            "score": self.score,
            "in_band": self.in_band,
        }


@dataclass(frozen=True)
class FitResult:
    """Every candidate in the order tried, and the best."""

    candidates: tuple[Candidate, ...]

    @property
    def best(self) -> Candidate:
        return min(self.candidates, key=lambda c: c.score)


Evaluate = Callable[[Sequence[RunSpec]], list[RunResult]]
OnCandidate = Callable[[Candidate], None]


def model_specs(model: NoviceModel, users: int, seed: int) -> list[RunSpec]:
    """The multi-user experiment's specs with participants drawn from ``model``."""
    from virtual_borders.evaluation.experiments import multi_user_specs

    return multi_user_specs(users, seed, base=model.profile(), population=model.population())


def score(model: NoviceModel, results: Sequence[RunResult]) -> Candidate:
    """The candidate ``model`` with the figures of its ``results``."""
    summary = summarize(results)
    zj, zt = band_distance(summary.jaccard_mean, summary.time_mean_s, PAPER["multi-user"])
    return Candidate(
        model, summary.jaccard_mean, summary.time_mean_s, summary.completed, summary.runs, zj, zt
    )


def fit_novice(
    users: int = 3,
    seed: int = 1,
    levels: Mapping[str, Sequence[float]] | None = None,
    start: NoviceModel | None = None,
    *,
    evaluate: Evaluate | None = None,
    on_candidate: OnCandidate | None = None,
) -> FitResult:
    """The coarse coordinate search described in the module docstring. ``evaluate`` runs a
    candidate's specs (default: one after the other in this process)."""
    if users < 1:
        raise ConfigError("the fit needs at least one user per candidate")
    grid = dict(DEFAULT_LEVELS if levels is None else levels)
    run = evaluate or (lambda specs: [run_once(s) for s in specs])
    best = start or NoviceModel.current()
    for name in grid:
        best.with_value(name, 0.0)  # every name checked before the first run
    tried: list[Candidate] = []

    def attempt(model: NoviceModel) -> Candidate:
        candidate = score(model, run(model_specs(model, users, seed)))
        tried.append(candidate)
        if on_candidate is not None:
            on_candidate(candidate)
        return candidate

    current = attempt(best)
    for name, values in grid.items():
        if current.in_band:
            break
        for value in values:
            candidate = attempt(current.model.with_value(name, value))
            if candidate.score < current.score:
                current = candidate
            if current.in_band:
                break
    return FitResult(tuple(tried))


def parse_levels(items: Sequence[str]) -> dict[str, tuple[float, ...]]:
    """``NAME=V1,V2`` items as a levels mapping, in the order given (ConfigError when bad)."""
    names = {f.name for f in fields(NoviceModel)}
    levels: dict[str, tuple[float, ...]] = {}
    for item in items:
        name, sep, values = item.partition("=")
        if not sep or name not in names:
            raise ConfigError(
                f"--levels {item!r}: want NAME=V1,V2 with NAME one of {sorted(names)}"
            )
        try:
            levels[name] = tuple(float(v) for v in values.split(",") if v)
        except ValueError as exc:
            raise ConfigError(f"--levels {item!r}: {exc}") from exc
        if not levels[name]:
            raise ConfigError(f"--levels {item!r}: no values")
    return levels


def write_fit(path: Path, tried: Sequence[Candidate], users: int, seed: int) -> None:
    """``fit.json``: the search's set-up, every candidate in order and the best one."""
    best = min(tried, key=lambda c: c.score)
    payload = {
        "simulated": True,
        "users_per_candidate": users,
        "seed": seed,
        "paper": asdict(PAPER["multi-user"]),
        "best": best.as_json(),
        "candidates": [c.as_json() for c in tried],
    }
    write_text_atomic(path, json.dumps(payload, indent=2) + "\n")


def load_fit(path: Path) -> NoviceModel:
    """The best model of a ``fit.json`` (ConfigError when it cannot be read)."""
    try:
        payload = json.loads(path.read_text(encoding="utf-8"))
        model = payload["best"]["model"]
        return NoviceModel(**{f.name: float(model[f.name]) for f in fields(NoviceModel)})
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"{path}: not a fit-novice result ({exc})") from exc
