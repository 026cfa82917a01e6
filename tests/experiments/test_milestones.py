"""Samples and time to a training success level at the finest Δ: the window, the rung, censored runs."""

from __future__ import annotations

from pathlib import Path

from prpd_core.experiments import report
from prpd_core.experiments.milestones import Reached, first_reach
from prpd_core.experiments.spec import load_spec
from prpd_core.rl.config import config_from_dict
from tests.experiments.conftest import TOY_BASE, write_spec

PRPD = config_from_dict({"schedule": {"ladder": [40, 20], "final_target": 0.9}})


def _rows(successes: list[float], resolution: float = 20.0, start: int = 0) -> list[dict]:
    return [{"iteration": start + i, "resolution": resolution, "samples": 100_000 * (start + i + 1),
             "wall_s": 360.0 * (start + i + 1), "success": s} for i, s in enumerate(successes)]


def test_a_level_is_reached_when_the_windowed_mean_at_the_finest_rung_gets_there() -> None:
    coarse = _rows([0.9] * 5, resolution=40.0)  # high success on the coarse rung does not count
    fine = _rows([0.0, 0.6, 0.0, 0.4, 0.5, 0.5, 0.6], start=5)  # one lucky 0.6, then a climb
    rows = coarse + fine
    assert first_reach(rows, PRPD, 0.5, window=1) == Reached(6, 700_000, 2520.0)
    assert first_reach(rows, PRPD, 0.5, window=3) == Reached(11, 1_200_000, 4320.0)  # mean of 0.5, 0.5, 0.6
    assert first_reach(rows, PRPD, 0.7, window=3) is None
    assert first_reach(rows[:7], PRPD, 0.1, window=3) is None  # only 2 iterations at Δ20 so far
    fixed = config_from_dict({"schedule": {"mode": "fixed", "fixed_resolution": 40, "ladder": [40, 20]}})
    assert first_reach(coarse, fixed, 0.9, window=5) == Reached(4, 500_000, 1800.0)  # a fixed run's finest is its Δ


def _result(spec, rows: list[dict], summary: dict | None) -> report.RunResult:
    job = spec.jobs(Path("/nonexistent"))[0]
    return report.RunResult(job, report.FINISHED if summary else report.PARTIAL, summary=summary, metrics=rows)


def test_the_column_bounds_the_mean_by_runs_that_ended_without_reaching(specs: Path) -> None:
    write_spec(specs, "m", TOY_BASE + "runs:\n  a: {}\nreport: {table: [milestones], figure: learning_time,\n"
                                      "         milestones: {levels: [0.5, 0.95], window: 2}}\n")
    spec = load_spec("m", specs)
    assert report.COLUMN_HEADERS["milestones"](spec) == [
        "samples to success 0.5 at Δ20 [M]", "time to success 0.5 at Δ20 [h]",
        "samples to success 0.95 at Δ20 [M]", "time to success 0.95 at Δ20 [h]"]
    write_spec(specs, "rungs", TOY_BASE + "runs:\n  a: {}\n"
                                          "  b: {overlay: {schedule: {mode: fixed, fixed_resolution: 40}}}\n"
                                          "report: {table: [milestones], figure: learning_time,\n"
                                          "         milestones: {levels: [0.5]}}\n")
    assert report.COLUMN_HEADERS["milestones"](load_spec("rungs", specs)) == [  # b's finest is Δ40, a's Δ20
        "samples to success 0.5 at each run's finest Δ [M]", "time to success 0.5 at each run's finest Δ [h]"]
    reached = _result(spec, _rows([0.2, 0.6, 0.6]), {"samples": 300_000, "wall_s": 1080.0, "finished": False})
    never = _result(spec, _rows([0.1, 0.2, 0.1, 0.2]), {"samples": 1_000_000, "wall_s": 3600.0, "finished": False})
    going = _result(spec, _rows([0.1]), None)  # still running, not there yet: left out
    # passed a final test at a target above 0.5 within one iteration at Δ20: reached by its end
    quick = _result(spec, _rows([0.9]), {"samples": 100_000, "wall_s": 7200.0, "finished": True})
    assert report._milestone_cells([reached, going], 0.5, 2) == ["0.30 (1/2)", "0.30 (1/2)"]
    assert report._milestone_cells([reached, never, quick], 0.5, 2) == ["≥ 0.47 ± 0.47 (2/3)",
                                                                           "≥ 1.10 ± 0.85 (2/3)"]
    assert quick.job.config.schedule.final_target < 0.95  # so `quick`'s final test says nothing about 0.95
    assert report._milestone_cells([quick], 0.95, 2) == ["≥ 0.10 (0/1)", "≥ 2.00 (0/1)"]
    assert report._milestone_cells([going], 0.5, 2) == ["–", "–"]
