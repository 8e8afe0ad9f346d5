"""One simulated teaching run, scored (evaluation/runs.py)."""

from __future__ import annotations

from virtual_borders.evaluation.runs import RunSpec, teach
from virtual_borders.interaction.feedback import TeachingState


def test_the_hardest_lab_map_is_taught_completely_and_accurately() -> None:
    # lab-10 (a sun patch under the star's bottom edges, a red object, a standby LED and a
    # glossy highlight near the borders), run 0 of the single-user evaluation: the person
    # used to lose the dot on the sunlit floor and never finish the star. Now all three
    # borders are taught, each with one code per state change, and the Jaccard index is at
    # least 0.85 (spot checks: 0.92-0.93).
    run = teach(RunSpec("lab-10", seed=4206527951, start_index=0))
    result = run.result
    assert result.completed and result.borders_taught == result.borders_expected == 3
    assert result.jaccard >= 0.85
    kinds = sorted(c.border.kind.value for c in run.session.committed)
    assert kinds == ["polygon", "polygon", "separating"]
    commits = [t for _, t in run.session.transitions if t.target is TeachingState.START]
    assert len(commits) == 3
