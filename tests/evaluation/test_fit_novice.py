"""The novice fit: the model's numbers, the coarse search (on a stand-in for the runs), and
its file."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.experiments import multi_user_specs
from virtual_borders.evaluation.fit_novice import (
    NoviceModel,
    band_distance,
    fit_novice,
    load_fit,
    parse_levels,
    write_fit,
)
from virtual_borders.evaluation.report import PAPER
from virtual_borders.evaluation.runs import RunResult, RunSpec
from virtual_borders.sim.person.profile import NovicePopulation, PersonProfile


def _result(spec: RunSpec, jaccard: float, time_s: float) -> RunResult:
    return RunResult(
        scenario=spec.scenario,
        run=spec.run,
        seed=spec.seed,
        start_index=spec.start_index,
        jaccard=jaccard,
        border_length_m=6.5,
        taught_length_m=6.5,
        teaching_time_s=time_s,
        total_time_s=time_s + 30.0,
        borders_expected=1,
        borders_taught=1,
        completed=True,
        wall_time_s=0.0,
    )


def _stand_in(specs: Sequence[RunSpec]) -> list[RunResult]:
    """Accuracy falls with each drawn user's believed extra half angle, time grows with how
    much nearer than it does they believe the robot stops."""
    return [
        _result(
            s,
            0.9 - 0.6 * s.profile.believed_angle_excess_rad,
            35.0 + 250.0 * s.profile.believed_stop_short_m,
        )
        for s in specs
    ]


def test_the_current_model_is_todays_novice() -> None:
    model = NoviceModel.current()
    assert model.profile() == PersonProfile.novice()
    assert model.population() == NovicePopulation()
    assert multi_user_specs(3, 0) == multi_user_specs(
        3, 0, base=model.profile(), population=model.population()
    )


def test_users_are_drawn_around_the_models_numbers() -> None:
    model = NoviceModel.current().with_value("angle_excess_rad", 0.3).with_value("stop_short_m", 0)
    drawn = [s.profile for s in multi_user_specs(40, 0, base=model.profile())]
    angles = [p.believed_angle_excess_rad for p in drawn]
    assert float(np.exp(np.mean(np.log(angles)))) == pytest.approx(0.3, rel=0.25)
    # where the model has no wrong belief, no participant has one
    assert all(p.believed_stop_short_m == model.stop_short_m for p in drawn)
    with pytest.raises(ConfigError, match="unknown novice parameter 'lead_m'"):
        model.with_value("lead_m", 1.0)


def test_a_model_the_profile_refuses_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="believed_stop_short_m"):
        NoviceModel.current().with_value("stop_short_m", 0.7).profile()
    with pytest.raises(ConfigError, match="learning rates"):
        NoviceModel.current().with_value("learning_rate", 1.5).profile()


def test_band_distance_is_in_the_papers_standard_deviations() -> None:
    paper = PAPER["multi-user"]
    assert band_distance(0.664 + 0.083, 112.0 - 48.0, paper) == pytest.approx((1.0, -2.0))


def test_the_search_moves_one_number_at_a_time_and_stops_in_the_band() -> None:
    start = NoviceModel.current().with_value("angle_excess_rad", 0.1).with_value("stop_short_m", 0)
    levels = {"stop_short_m": (0.1, 0.3), "angle_excess_rad": (0.2, 0.4, 0.6)}
    result = fit_novice(users=4, seed=1, levels=levels, start=start, evaluate=_stand_in)
    tried = [(c.model.stop_short_m, c.model.angle_excess_rad) for c in result.candidates]
    assert tried[:3] == [(0.0, 0.1), (0.1, 0.1), (0.3, 0.1)]
    best = result.best
    assert best.in_band
    assert best is result.candidates[-1]  # it stopped at the first candidate in the band
    assert best.model.stop_short_m == 0.3
    assert best.model.angle_excess_rad > 0.1
    assert all(not c.in_band for c in result.candidates[:-1])


def test_the_fit_file_round_trips_and_bad_files_are_config_errors(tmp_path: Path) -> None:
    result = fit_novice(users=2, levels={"stop_short_m": (0.3,)}, evaluate=_stand_in)
    path = tmp_path / "fit.json"
    write_fit(path, result.candidates, 2, 1)
    assert load_fit(path) == result.best.model
    (tmp_path / "bad.json").write_text('{"best": {}}', encoding="utf-8")
    with pytest.raises(ConfigError, match="not a fit-novice result"):
        load_fit(tmp_path / "bad.json")


def test_levels_parse_in_order_and_bad_ones_are_refused() -> None:
    assert parse_levels(["tremor_rad=0.02,0.03", "learning_rate=0.1"]) == {
        "tremor_rad": (0.02, 0.03),
        "learning_rate": (0.1,),
    }
    for bad in ("tremor_rad", "lead_m=1", "tremor_rad=", "tremor_rad=x"):
        with pytest.raises(ConfigError, match="--levels"):
            parse_levels([bad])
    with pytest.raises(ConfigError, match="unknown novice parameter"):
        fit_novice(levels={"lead_m": (1.0,)}, evaluate=_stand_in)


def test_cli_refuses_bad_levels_and_a_missing_fit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from virtual_borders.cli import main

    out = str(tmp_path / "out")
    assert main(["evaluate", "fit-novice", "--levels", "lead_m=1", "--out", out]) == 2
    assert "error: --levels 'lead_m=1'" in capsys.readouterr().err
    missing = str(tmp_path / "none.json")
    assert main(["evaluate", "multi-user", "--novice", missing, "--out", out, "--quiet"]) == 2
    assert "not a fit-novice result" in capsys.readouterr().err


def test_cli_refuses_a_start_the_profile_refuses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from virtual_borders.cli import main

    out = str(tmp_path / "out")
    args = ["evaluate", "fit-novice", "--start", "stop_short_m=0.9", "--out", out, "--quiet"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("error:")
    assert "believed_stop_short_m" in err[0]
