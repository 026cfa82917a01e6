"""The report's paragraph on whether its groups compare seed for seed: where each group trained (run_info.json)
and how many leading iterations each run shares to the last digit with the first group's run of its seed."""

from __future__ import annotations

import json
from pathlib import Path

from prpd_core.experiments.pairing import agreeing_iterations, pairing_lines, shared_time_ratio
from prpd_core.experiments.report import FINISHED, MISSING, RunResult
from prpd_core.experiments.spec import load_spec
from tests.experiments.conftest import TOY_BASE, write_spec

EPYC = {"git_commit": "a" * 40, "cpu_model": "AMD EPYC", "cpu_capability": "AVX512"}
OLDER = {"git_commit": "b" * 40}  # a start from before runs recorded their CPU


def _rows(*values: float) -> list[dict]:
    return [{"iteration": i, "surrogate": v, "reward_per_step": 2 * v} for i, v in enumerate(values)]


def _results(specs: Path, tmp_path: Path, runs: dict[tuple[str, int], tuple[list[dict], list[dict]]]) -> tuple:
    """A two-group spec at seeds 0 and 1; ``runs`` maps (group, seed) to (its starts' versions, its metrics)."""
    write_spec(specs, "pair", TOY_BASE.replace("seeds: [0]", "seeds: [0, 1]") +
               "runs:\n  a: {label: A}\n  b: {label: B}\nreport: {table: [runs], figure: learning_time}\n")
    spec = load_spec("pair", specs)
    results = []
    for job in spec.jobs(tmp_path / "runs"):
        if (job.group, job.seed) not in runs:
            results.append(RunResult(job, MISSING))
            continue
        versions, rows = runs[job.group, job.seed]
        job.run_dir.mkdir(parents=True)
        starts = [{"iteration": 0, "versions": v} for v in versions]
        (job.run_dir / "run_info.json").write_text(json.dumps({"starts": starts}))
        results.append(RunResult(job, FINISHED, summary={"wall_s": 1.0}, metrics=rows))
    return spec, results


def test_runs_of_a_seed_agree_until_their_first_differing_iteration() -> None:
    assert agreeing_iterations(_rows(1, 2, 3), _rows(1, 2, 4)) == 2
    assert agreeing_iterations(_rows(1, 2), _rows(1, 2, 3)) == 2  # the shorter run's end
    assert agreeing_iterations(_rows(1, 2), _rows(1.0000001, 2)) == 0
    shifted = [{**r, "iteration": r["iteration"] + 1} for r in _rows(1, 2)]
    assert agreeing_iterations(_rows(1, 2), shifted) == 0  # a resumed run's rows are matched by iteration


def test_the_paragraph_names_where_each_group_trained_and_counts_per_seed(specs: Path, tmp_path: Path) -> None:
    spec, results = _results(specs, tmp_path, {("a", 0): ([EPYC], _rows(1, 2, 3, 4)),
                                               ("b", 0): ([EPYC, EPYC], _rows(1, 2, 3, 9, 9)),
                                               ("a", 1): ([OLDER], _rows(5, 6)),  # seed 1: A alone, no count
                                               ("b", 1): ([], [])})
    text, blank = pairing_lines(spec, results)
    assert blank == ""
    assert text.startswith(f"Commit and CPU of each start of each group's runs: A: {'a' * 12} (AMD EPYC, AVX512), "
                           f"{'b' * 12} (CPU not recorded); B: {'a' * 12} (AMD EPYC, AVX512).")
    assert text.endswith("(a wall-time difference within it is the host's): seed 0, with A: B for 3.")


def test_no_paragraph_before_any_run_has_trained(specs: Path, tmp_path: Path) -> None:
    spec, results = _results(specs, tmp_path, {})
    assert pairing_lines(spec, results) == []


def test_the_shared_iterations_time_ratio_measures_the_hosts_speed(specs: Path, tmp_path: Path) -> None:
    base = [{**r, "time_iteration_s": 2.0} for r in _rows(1, 2, 3)]
    slower = [{**r, "time_iteration_s": t} for r, t in zip(_rows(1, 2, 7), (3.0, 2.5, 9.0), strict=True)]
    assert shared_time_ratio(base, slower, 2) == 5.5 / 4.0  # the iterations after they part do not count
    assert shared_time_ratio(base, slower, 0) is None and shared_time_ratio(_rows(1), _rows(1), 1) is None
    spec, results = _results(specs, tmp_path, {("a", 0): ([EPYC], base), ("b", 0): ([EPYC], slower)})
    assert pairing_lines(spec, results)[0].endswith("seed 0, with A: B for 2 (in 1.38x the time).")


def test_a_forked_run_names_its_sources_starts_and_gives_no_time_ratio_for_its_copied_rows(
        specs: Path, tmp_path: Path) -> None:
    base = [{**r, "time_iteration_s": 2.0} for r in _rows(1, 2, 3)]
    spec, results = _results(specs, tmp_path, {("a", 0): ([OLDER], base), ("b", 0): ([EPYC], base[:2] + _rows(8))})
    info = results[1].job.run_dir / "run_info.json"
    started = json.loads(info.read_text())
    started["starts"][0]["fork"] = {"iteration": 2, "source_starts": [{"iteration": 0, "versions": OLDER}]}
    info.write_text(json.dumps(started))
    text = pairing_lines(spec, results)[0]
    assert f"B: {'b' * 12} (CPU not recorded), {'a' * 12} (AMD EPYC, AVX512)." in text  # the prefix's start first
    assert text.endswith("seed 0, with A: B for 2 (forked at iteration 2: those rows are its source's).")
