"""Training time at pooled per-iteration costs: the host's speed of the day leaves the estimate, the method's own
overhead and the time outside iterations stay."""

from __future__ import annotations

import pytest

from prpd_core.experiments.pooled_time import pooled_times
from prpd_core.experiments.ratio import POOLED, ratios


def _rows(resolutions: list[float], sim: dict[float, float], rest: float, speed: float = 1.0) -> list[dict]:
    """Iterations at ``resolutions`` on a host ``speed`` times slower than the reference."""
    return [{"resolution": res, "time_sim_s": speed * sim[res], "time_iteration_s": speed * (sim[res] + rest)}
            for res in resolutions]


SIM = {70.0: 2.0, 20.0: 10.0}


def test_the_same_iterations_on_a_slower_host_cost_the_same_and_overhead_and_outside_time_stay() -> None:
    ladder = [70.0] * 4 + [20.0] * 2
    fast, slow = _rows(ladder, SIM, rest=1.0), _rows(ladder, SIM, rest=1.0, speed=3.0)
    fixed = _rows([20.0] * 5, SIM, rest=0.5)
    walls = {"fast": sum(r["time_iteration_s"] for r in fast) + 7.0, "slow": sum(r["time_iteration_s"] for r in slow)}
    got = pooled_times({"prpd": {0: (fast, walls["fast"]), 1: (slow, walls["slow"])},
                        "fixed": {0: (fixed, sum(r["time_iteration_s"] for r in fixed))}})
    sim70 = 4.0  # the median of prpd's four 2 s and four 6 s iterations (fixed has none at Δ70)
    sim20 = 10.0  # the median over both groups: 10 s seven times, 30 s twice
    rest70 = rest20 = 2.0  # prpd's own rest: 1 s on the fast host, 3 s on the slow one
    assert got["prpd"][1] == pytest.approx(4 * (sim70 + rest70) + 2 * (sim20 + rest20))
    assert got["prpd"][0] == pytest.approx(got["prpd"][1] + 7.0)  # outside time is kept as measured
    assert got["fixed"][0] == pytest.approx(5 * (sim20 + 0.5))  # fixed's own, smaller overhead at Δ20


def test_runs_without_iteration_timings_are_left_out_and_the_ratio_skips_a_quantity_not_everyone_has() -> None:
    got = pooled_times({"a": {0: ([{"resolution": 70.0, "time_iteration_s": 1.0}], 1.0)}, "b": {0: ([], 0.0)}})
    assert got == {"a": {}, "b": {}}
    of = {0: {"wall_s": 400.0, "samples": 40.0, "finished": True, POOLED: 300.0}}
    to = {0: {"wall_s": 100.0, "samples": 20.0, "finished": True, POOLED: 150.0}}
    assert [(r.quantity, r.value) for r in ratios(of, to)] == [
        ("training time", 4.0), ("samples", 2.0), ("training time at pooled iteration costs", 2.0)]
    del to[0][POOLED]
    assert [r.quantity for r in ratios(of, to)] == ["training time", "samples"]
