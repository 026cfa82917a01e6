"""The report's tables without training: the seed-for-seed table appears only when the groups' finished seeds
differ, and covers only the seeds every group has finished."""

from __future__ import annotations

from pathlib import Path

from prpd_core.experiments.report import FINISHED, MISSING, RunResult, same_seeds_lines, table
from prpd_core.experiments.spec import load_spec
from tests.experiments.conftest import TOY_BASE, write_spec


def _results(specs: Path, tmp_path: Path, finished: dict[str, dict[int, float]]) -> tuple[object, list[RunResult]]:
    """A two-group spec at seeds 0-2, with the given runs finished after the given hours."""
    write_spec(specs, "pair", TOY_BASE.replace("seeds: [0]", "seeds: [0, 1, 2]") +
               "runs:\n  a: {label: A}\n  b: {label: B}\nreport: {table: [runs, wall_h], figure: learning_time}\n")
    spec = load_spec("pair", specs)
    results = []
    for job in spec.jobs(tmp_path / "runs"):
        hours = finished[job.group].get(job.seed)
        summary = None if hours is None else {"wall_s": hours * 3600, "finished": True}
        results.append(RunResult(job, MISSING if hours is None else FINISHED, summary=summary))
    return spec, results


def test_groups_finished_at_other_seeds_are_compared_again_on_the_common_ones(specs: Path, tmp_path: Path) -> None:
    spec, results = _results(specs, tmp_path, {"a": {0: 1.0, 1: 2.0, 2: 9.0}, "b": {1: 4.0}})
    lines = same_seeds_lines(spec, results)
    assert lines[0] == "The same over the seeds every group has finished (seed 1), seed for seed:"
    assert lines[2].splitlines()[2:] == ["| A | 1/1 | 2.00 |", "| B | 1/1 | 4.00 |"]  # seed 1 alone


def test_no_second_table_when_the_seeds_agree_or_none_are_shared(specs: Path, tmp_path: Path) -> None:
    spec, results = _results(specs, tmp_path, {"a": {0: 1.0, 1: 2.0}, "b": {0: 3.0, 1: 4.0}})
    assert same_seeds_lines(spec, results) == []
    spec, results = _results(specs, tmp_path, {"a": {0: 1.0}, "b": {2: 3.0}})
    assert same_seeds_lines(spec, results) == []


def _timed(specs: Path, tmp_path: Path, runs: dict[tuple[str, int], tuple[int, float, float]]) -> tuple:
    """A two-group spec at seeds 0 and 1 with the pooled-time column; ``runs`` maps each finished (group, seed) to
    (its iterations at Δ70, each one's simulation seconds, each one's seconds beside the simulation)."""
    write_spec(specs, "pooled", TOY_BASE.replace("seeds: [0]", "seeds: [0, 1]") +
               "runs:\n  a: {label: A}\n  b: {label: B}\n"
               "report: {table: [wall_h, wall_h_pooled], figure: learning_time}\n")
    spec = load_spec("pooled", specs)
    results = []
    for job in spec.jobs(tmp_path / "runs"):
        if (job.group, job.seed) not in runs:
            results.append(RunResult(job, MISSING))
            continue
        count, sim, rest = runs[job.group, job.seed]
        rows = [{"resolution": 70.0, "time_sim_s": sim, "time_iteration_s": sim + rest}] * count
        results.append(RunResult(job, FINISHED, summary={"wall_s": count * (sim + rest), "finished": True},
                                 metrics=rows))
    return spec, results


def test_the_pooled_time_column_removes_the_host_speed_and_keeps_the_method(specs: Path, tmp_path: Path) -> None:
    """Group B's two iterations ran on a host twice as slow to simulate: at pooled costs both groups take the same
    time, while B's measured time is longer; runs not finished are left out of the column."""
    spec, results = _timed(specs, tmp_path, {("a", 0): (2, 3600.0, 1800.0), ("b", 0): (2, 7200.0, 1800.0)})
    lines = table(spec, results).splitlines()
    assert lines[0] == "| run group | training time [h] | training time at pooled iteration costs [h] |"
    assert lines[2:] == ["| A | 3.00 (n=1) | 4.00 (n=1) |", "| B | 5.00 (n=1) | 4.00 (n=1) |"]


def test_a_run_reads_the_same_pooled_time_in_the_seed_for_seed_table(specs: Path, tmp_path: Path) -> None:
    """A's seed 0 simulated at 1,000 s an iteration, every seed-1 run at 3,000 s: pooled over every finished run the
    Δ70 cost is 2,000 s, and seed 1's runs keep that cost in the table over seed 1 alone (pooled over seed 1's
    runs alone it would be 3,000 s, and the same run would read 1.67 h there and 1.11 h above)."""
    spec, results = _timed(specs, tmp_path, {("a", 0): (4, 1000.0, 0.0), ("a", 1): (2, 3000.0, 0.0),
                                             ("b", 1): (2, 3000.0, 0.0)})
    assert table(spec, results).splitlines()[2:] == ["| A | 1.39 ± 0.39 | 1.67 ± 0.79 |",
                                                     "| B | 1.67 (n=1) | 1.11 (n=1) |"]
    assert same_seeds_lines(spec, results)[2].splitlines()[2:] == ["| A | 1.67 | 1.11 |", "| B | 1.67 | 1.11 |"]
