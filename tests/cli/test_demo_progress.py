"""The demo's progress: simulated time, state and the borders committed so far."""

from __future__ import annotations

from virtual_borders.cli.demo_cmd import DemoProgress
from virtual_borders.interaction import TeachingState
from virtual_borders.teaching import TeachingLog

S, R, K = TeachingState.START, TeachingState.RECORD, TeachingState.KEEP_OFF


def _log(states: list[TeachingState], dt: float = 0.5) -> TeachingLog:
    log = TeachingLog()
    for i, state in enumerate(states):
        log.states.append(state)
        log.times_s.append(i * dt)
    return log


def test_progress_counts_commits_not_a_step_back_from_keep_off() -> None:
    progress = DemoProgress(2, every_s=100.0)
    log = _log([S, S, R, R, K, R, K, S, R])  # Keep Off -> Record is "previous", not a commit
    assert progress.update(log)
    assert progress.committed == 1 and progress.state is R
    assert progress.line() == "t=   4.0 s (simulated)  record     borders 1/2"


def test_progress_reads_each_frame_once_and_reports_news_only() -> None:
    progress = DemoProgress(1, every_s=10.0)
    log = _log([S, S, S])
    assert progress.update(log)  # the first state is news
    log.states.append(S)
    log.times_s.append(5.0)
    assert not progress.update(log)  # nothing changed, 5 s is not yet 10 s
    log.states.append(S)
    log.times_s.append(11.0)
    assert progress.update(log)  # 10 s of simulated time since the last line
    for state in (R, K, S):
        log.states.append(state)
        log.times_s.append(12.0)
    assert progress.update(log) and progress.committed == 1
    assert progress.line().endswith("start      borders 1/1")
