"""Whole simulated teaching runs: a simulated person, rendered frames, the real pipeline."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.borders import BorderKind
from virtual_borders.evaluation.runs import RunSpec, ground_truth_layer, teach
from virtual_borders.interaction import TeachingState


@pytest.fixture(scope="module")
def carpet_run():  # type: ignore[no-untyped-def]
    return teach(RunSpec(scenario="carpet", seed=3))


@pytest.fixture(scope="module")
def demo_run():  # type: ignore[no-untyped-def]
    return teach(RunSpec(scenario="demo", seed=1))


def test_expert_teaches_the_carpet_as_a_closed_border(carpet_run) -> None:  # type: ignore[no-untyped-def]
    result = carpet_run.result
    assert result.completed
    assert [b.kind for b in carpet_run.session.layer.borders] == [BorderKind.POLYGON]
    assert result.jaccard >= 0.85
    states = [s for _, s, _ in carpet_run.feedback.states]
    assert states == [
        TeachingState.START,
        TeachingState.RECORD,
        TeachingState.KEEP_OFF,
        TeachingState.START,
    ]


def test_the_separating_curve_keeps_off_the_side_the_person_pointed_at(demo_run) -> None:  # type: ignore[no-untyped-def]
    layer = demo_run.session.layer
    assert [b.kind for b in layer.borders] == [BorderKind.POLYGON, BorderKind.SEPARATING]
    grid = demo_run.scenario.prior
    separating = layer.results[1].keep_off_mask
    truth = demo_run.scenario.ground_truth[1]
    keep_col, keep_row = grid.cell_at(*truth.keep_off)
    assert separating[keep_row, keep_col]
    # the other side of the cupboard-end line (x = 4.7 m) stays free
    free_col, free_row = grid.cell_at(4.0, 1.75)
    assert not separating[free_row, free_col]
    assert demo_run.session.posterior.cells[free_row, free_col] == 0
    truth_mask = ground_truth_layer(demo_run.scenario).results[1].keep_off_mask
    overlap = np.count_nonzero(separating & truth_mask) / np.count_nonzero(separating | truth_mask)
    assert overlap >= 0.85
