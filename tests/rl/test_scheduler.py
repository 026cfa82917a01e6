"""Resolution scheduler transitions along arbitrary ladders."""

from __future__ import annotations

import pytest

from prpd_core.rl.scheduler import ResolutionScheduler


def test_paper_ladder_walks_with_middle_and_final_targets() -> None:
    s = ResolutionScheduler([70, 60, 50, 40, 30, 20, 10], middle_target=0.8, final_target=0.95)
    assert (s.resolution, s.target) == (70, 0.8)
    assert s.observe(0.5, 100) == "stay"
    assert s.observe(None, 100) == "stay"  # no finished episode: nothing to judge
    assert s.observe(0.8, 100) == "shift"  # reaching the target is enough
    assert s.resolution == 60
    for _ in range(5):  # 60 -> 50 -> 40 -> 30 -> 20 -> 10
        assert s.observe(0.9, 10) == "shift"
    assert (s.resolution, s.is_final, s.target) == (10, True, 0.95)
    assert s.observe(0.94, 10) == "stay"  # the middle target no longer suffices
    assert s.observe(0.95, 10) == "done"
    assert s.finished and s.observe(1.0, 10) == "done"
    assert [h.resolution for h in s.history] == [70, 60, 50, 40, 30, 20, 10]
    assert s.history[0].iterations == 3 and s.history[0].samples == 300
    assert s.history[0].last_success == 0.8 and s.history[-1].reached_target


def test_coarse_interval_ladder_and_single_rung() -> None:
    s = ResolutionScheduler([70, 40, 10], 0.5, 0.95)
    assert s.observe(0.6, 1) == "shift" and s.resolution == 40
    assert s.observe(0.6, 1) == "shift" and s.resolution == 10
    fixed = ResolutionScheduler([10], 0.5, 0.95)
    assert fixed.is_final and fixed.target == 0.95
    assert fixed.observe(0.6, 1) == "stay"
    assert fixed.observe(0.96, 1) == "done"


def test_state_round_trip() -> None:
    s = ResolutionScheduler([70, 50, 30], 0.7, 0.9)
    s.observe(0.75, 5)
    s.observe(0.1, 5)
    t = ResolutionScheduler.from_state_dict(s.state_dict())
    assert t == s and t.state_dict() == s.state_dict()
    assert t.observe(0.7, 5) == "shift" and t.resolution == 30


def test_empty_ladder_is_refused() -> None:
    with pytest.raises(ValueError):
        ResolutionScheduler([], 0.5, 0.9)


def test_a_confirming_evaluation_must_reach_the_final_target_too():
    sched = ResolutionScheduler([40.0, 20.0], middle_target=0.5, final_target=0.9)
    results = iter([0.8, 0.95])
    assert sched.observe(0.6, 10, confirm=lambda: 0.0) == "shift"  # middle rungs are never confirmed
    assert sched.observe(0.95, 10, confirm=lambda: next(results)) == "stay"  # a lucky iteration: refused
    assert sched.observe(0.5, 10, confirm=lambda: 1.0) == "stay"  # below the target: no evaluation is run
    assert sched.observe(0.92, 10, confirm=lambda: next(results)) == "done"
    assert sched.history[-1].final_tests == [0.8, 0.95] and sched.history[-1].reached_target
    again = ResolutionScheduler.from_state_dict(sched.state_dict())
    assert again.history[-1].final_tests == [0.8, 0.95] and again.finished
    old = sched.state_dict()
    for h in old["history"]:
        del h["final_tests"]  # checkpoints written before the final test existed still load
    assert ResolutionScheduler.from_state_dict(old).history[-1].final_tests == []


def test_a_periodic_evaluation_at_the_final_target_ends_only_the_last_rung():
    sched = ResolutionScheduler([40.0, 20.0], middle_target=0.5, final_target=0.9)
    assert not sched.accept_evaluation(1.0)  # a coarse rung: the scheduler walks on as before
    assert sched.observe(0.6, 10) == "shift"
    assert not sched.accept_evaluation(0.89) and not sched.finished
    assert sched.accept_evaluation(0.9) and sched.finished
    assert sched.history[-1].reached_target and sched.history[-1].ended_by_evaluation
    assert not sched.history[0].ended_by_evaluation
    assert not sched.accept_evaluation(1.0) and sched.observe(0.1, 10) == "done"  # finished stays finished
    again = ResolutionScheduler.from_state_dict(sched.state_dict())
    assert again == sched
    old = sched.state_dict()
    for h in old["history"]:
        del h["ended_by_evaluation"]  # checkpoints written before the option existed still load
    assert not ResolutionScheduler.from_state_dict(old).history[-1].ended_by_evaluation


def test_auto_interval_skips_the_rungs_the_policy_already_masters():
    sched = ResolutionScheduler([70.0, 60.0, 50.0, 40.0, 30.0], middle_target=0.9, final_target=0.95)
    at = {60.0: 0.95, 50.0: 0.91, 40.0: 0.5}
    asked: list[float] = []

    def probe(resolution: float) -> float:
        asked.append(resolution)
        return at[resolution]

    assert sched.observe(0.92, 10, probe=probe) == "shift"
    assert sched.resolution == 40.0 and asked == [60.0, 50.0, 40.0]  # the first rung below the target
    assert sched.history[0].probes == [[60.0, 0.95], [50.0, 0.91], [40.0, 0.5]]
    asked.clear()
    assert sched.observe(0.93, 10, probe=lambda r: 1.0) == "shift"
    assert [h.resolution for h in sched.history] == [70.0, 60.0, 50.0, 40.0, 30.0]  # skipped rungs: 0 iterations
    assert sched.history[1].iterations == 0 and sched.history[1].last_success == 0.95
    assert sched.resolution == 30.0 and sched.history[3].probes == []  # the last rung is never skipped
    assert ResolutionScheduler.from_state_dict(sched.state_dict()).history[0].probes == sched.history[0].probes
    plain = ResolutionScheduler([70.0, 60.0, 50.0], middle_target=0.9, final_target=0.95)
    assert plain.observe(0.92, 10) == "shift" and plain.resolution == 60.0  # without a probe: the next rung
