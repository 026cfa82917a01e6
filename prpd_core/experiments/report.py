"""``prpd experiment report NAME``: a spec's results so far as a markdown table, a figure and the commands.

Every run folder is read whatever its state: finished runs fill the table (mean ± std over seeds), the figure
draws each run's metrics as far as they go, and the "Missing" list says which runs and evaluations are not
there yet and why (not started, interrupted or running, failed, a folder of another config).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from prpd_core.experiments import drop, periodic_stop, ratio, rundir
from prpd_core.experiments.figures import draw
from prpd_core.experiments.milestones import Reached, first_reach
from prpd_core.experiments.pairing import pairing_lines
from prpd_core.experiments.pooled_time import pooled_times
from prpd_core.experiments.spec import REPO, Evaluation, ExperimentSpec, RunJob
from prpd_core.rl.metrics import throughput

FINISHED, PARTIAL, FAILED, MISSING, CONFLICT = "finished", "partial", "failed", "missing", "conflict"


@dataclass
class RunResult:
    """What one run folder holds now."""

    job: RunJob
    state: str
    note: str = ""
    summary: dict | None = None
    metrics: list[dict] = field(default_factory=list)
    evals: dict[Evaluation, dict] = field(default_factory=dict)

    @property
    def finished(self) -> bool:
        return self.state == FINISHED


def collect(spec: ExperimentSpec, runs_root: Path) -> list[RunResult]:
    """Every run of ``spec`` as its folder has it."""
    results = []
    for job in spec.jobs(runs_root):
        found = rundir.assess(job)
        status = rundir.read_json(job.run_dir / rundir.STATUS) or {}
        failed = status.get("error") if status.get("state") == "failed" else None
        result = RunResult(job, MISSING, "not started", metrics=rundir.read_metrics(job.run_dir))
        if found.state in (rundir.DONE, rundir.EVALUATE):
            result.state, result.note = FINISHED, f"its last task failed: {failed}" if failed else ""
            result.summary = rundir.read_json(job.run_dir / rundir.SUMMARY)
            result.evals = {ev: rec for ev in job.evaluations if (rec := rundir.read_eval(job, ev)) is not None}
        elif found.state == rundir.CONFLICT:
            result.state, result.note = CONFLICT, found.detail
        elif failed:
            result.state, result.note = FAILED, f"failed: {failed} (log: {job.run_dir / rundir.LOG})"
        elif found.state == rundir.RESUME:
            result.state = PARTIAL
            result.note = f"{_so_far(result.metrics)}: running, or interrupted (`run` resumes it)"
        results.append(result)
    return results


def _so_far(metrics: list[dict]) -> str:
    """Where an unfinished run stands, from its last metrics record."""
    if not metrics:
        return "stopped at iteration 0"
    last = metrics[-1]
    recent = [m["success"] for m in metrics[-10:] if m.get("resolution") == last["resolution"]]
    return (f"stopped at iteration {last['iteration'] + 1} ({last['samples'] / 1e6:.2f} M samples, "
            f"{last['wall_s'] / 3600:.2f} h so far; at Δ{last['resolution']:g}, training success "
            f"{np.mean(recent):.2f}, the mean of its last {len(recent)} iterations there)")


def mean_std(values: list[float], digits: int, planned: int) -> str:
    """``m ± s`` (sample std) of ``values``; ``(n=k)`` when fewer than ``planned`` runs gave a value."""
    if not values:
        return "–"
    arr = np.asarray(values, dtype=float)
    text = f"{arr.mean():.{digits}f}" + (f" ± {arr.std(ddof=1):.{digits}f}" if len(arr) > 1 else "")
    return text + (f" (n={len(arr)})" if len(arr) < planned else "")


def _rungs(spec: ExperimentSpec) -> list[float]:
    """Every rung any group trains at, coarse to fine."""
    return sorted({r for g in spec.groups for c in g.configs.values() for r in c.schedule.resolutions()}, reverse=True)


def _milestone_rung(spec: ExperimentSpec) -> str:
    """Where the milestones are measured: each run's finest rung, named when every group shares it."""
    finest = {c.schedule.resolutions()[-1] for g in spec.groups for c in g.configs.values()}
    return f"Δ{finest.pop():g}" if len(finest) == 1 else "each run's finest Δ"


COLUMN_HEADERS: dict[str, Callable[[ExperimentSpec], list[str]]] = {
    "runs": lambda spec: ["runs finished"],
    "reached": lambda spec: ["reached the final target"],
    "iterations": lambda spec: ["iterations"],
    "samples": lambda spec: ["samples [M]"],
    "wall_h": lambda spec: ["training time [h]"],
    "wall_h_pooled": lambda spec: [f"{ratio.POOLED_NAME} [h]"],
    "rung_samples": lambda spec: [f"samples at Δ{r:g} [M]" for r in _rungs(spec)],
    "throughput": lambda spec: ["simulation [s/it]", "update [s/it]", "updates per sample",
                                "wall per 1,000 samples [s]"],
    "milestones": lambda spec: [f"{what} to success {level:g} at {_milestone_rung(spec)} [{unit}]" for level in
                                spec.milestones.levels for what, unit in (("samples", "M"), ("time", "h"))],
    "evaluations": lambda spec: [ev.label for ev in spec.evaluations],
}
"""Table column (``report.table`` in a spec) -> its header cells."""
_SUMMARY_COLUMNS = {"iterations": ("iterations", 1, 0), "samples": ("samples", 1e6, 2), "wall_h": ("wall_s", 3600, 2),
                    "wall_h_pooled": (ratio.POOLED, 3600, 2)}
"""Table column -> (its summary key, scale, digits); a run whose summary lacks the key (the pooled time of a run
without iteration timings) is left out of the column."""


def _row(spec: ExperimentSpec, runs: list[RunResult]) -> list[str]:
    """One group's cells for the columns ``spec.table`` names."""
    done = [r.summary for r in runs if r.finished and r.summary]
    n = len(runs)
    bound = "≥ " if any(not s.get("finished") for s in done) else ""
    row = []
    for column in spec.table:
        if column == "runs":
            row.append(f"{len(done)}/{n}")
        elif column == "reached":
            row.append(f"{sum(bool(s.get('finished')) for s in done)}/{len(done)}")
        elif column in _SUMMARY_COLUMNS:
            key, scale, digits = _SUMMARY_COLUMNS[column]
            row.append(bound + mean_std([s[key] / scale for s in done if key in s], digits, n))
        elif column == "rung_samples":
            row += [mean_std([h["samples"] / 1e6 for s in done for h in s["schedule"]["history"]
                              if h["resolution"] == rung and h["reached_target"]], 2, n) for rung in _rungs(spec)]
        elif column == "throughput":  # every run with metrics, finished or not
            measured = [t for r in runs if (t := throughput(r.metrics, r.job.config)) is not None]
            row += [mean_std([getattr(t, name) for t in measured], digits, n) for name, digits in (
                ("sim_s", 2), ("update_s", 2), ("updates_per_sample", 4), ("wall_s_per_1000", 2))]
        elif column == "milestones":
            row += [cell for level in spec.milestones.levels
                    for cell in _milestone_cells(runs, level, spec.milestones.window)]
        else:
            row += [mean_std([r.evals[ev]["success_rate"] for r in runs if ev in r.evals], 3, n)
                    for ev in spec.evaluations]
    return row


def _milestone_cells(runs: list[RunResult], level: float, window: int) -> list[str]:
    """(samples [M], time [h]) to a training success ``level`` at the finest Δ (``milestones.py``), the mean ±
    std over the runs that reached it and ``(k/n)`` of them; a finished run that did not reach it counts with
    its end, and makes the mean a lower bound (``≥``). Runs still going that have not reached it are left out."""
    reached: list[Reached] = []
    ended: list[Reached] = []
    for r in runs:
        hit = first_reach(r.metrics, r.job.config, level, window)
        end = Reached(-1, r.summary["samples"], r.summary["wall_s"]) if r.finished and r.summary else None
        if hit is None and end is not None and r.summary.get("finished") \
                and r.job.config.schedule.final_target >= level:
            hit = end  # passed its final test above the level, in fewer than `window` iterations at the finest Δ
        if hit is not None:
            reached.append(hit)
        elif end is not None:
            ended.append(end)
    if not reached and not ended:
        return ["–", "–"]
    bound, tail = ("≥ " if ended else ""), f" ({len(reached)}/{len(runs)})"
    both = reached + ended
    return [bound + mean_std([h.samples / 1e6 for h in both], 2, 0) + tail,
            bound + mean_std([h.wall_s / 3600 for h in both], 2, 0) + tail]


POOLED_LINE = (
    "Training time at pooled iteration costs (`prpd_core/experiments/pooled_time.py`): each finished run re-timed "
    "from its own iterations, each at the median simulation time at its Δ over every finished run of the table, "
    "plus the median rest of an iteration of its own group at that Δ, and its time outside iterations as measured. "
    "The runs trained in different sessions on a host whose speed drifts, so this removes the host's speed of the "
    "day and keeps each run's iterations per Δ and each method's own overhead. It is an estimate beside the "
    "measured time.")


def milestone_line(spec: ExperimentSpec) -> str:
    """What the milestone columns mean."""
    window = spec.milestones.window
    return (f"Samples and time to success X: to the first iteration at the finest Δ at which the mean training "
            f"success over its last {window} iterations there reached X (`prpd_core/experiments/milestones.py`), "
            "or to the end of a run whose final test passed at a target of at least X; `(k/n)`: k of the n runs "
            "reached X, and runs still training that have not are left out; `≥`: the mean counts the ends of runs "
            "that finished without reaching X, so it is a lower bound.")


def table(spec: ExperimentSpec, results: list[RunResult]) -> str:
    """The markdown table: one row per run group, its pooled times (``wall_h_pooled``) pooled over every finished
    run of ``results``."""
    return _markdown_table(spec, _pooled_if_shown(spec, results))


def _pooled_if_shown(spec: ExperimentSpec, results: list[RunResult]) -> list[RunResult]:
    return _with_pooled_results(spec, results) if "wall_h_pooled" in spec.table else results


def _markdown_table(spec: ExperimentSpec, results: list[RunResult]) -> str:
    header = ["run group", *(h for column in spec.table for h in COLUMN_HEADERS[column](spec))]
    rows = [[g.label, *_row(spec, [r for r in results if r.job.group == g.name])] for g in spec.groups]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def same_seeds_lines(spec: ExperimentSpec, results: list[RunResult]) -> list[str]:
    """The table again over the seeds every group has finished, when the groups' finished seeds differ: a group
    mean over other seeds than another's mixes the seeds' spread into the comparison. A run's pooled time is the
    main table's (pooled over every finished run), so that one run reads the same in both."""
    finished = [{r.job.seed for r in results if r.job.group == g.name and r.finished and r.summary}
                for g in spec.groups]
    common = set.intersection(*finished) if len(finished) > 1 else set()
    if not common or all(seeds == common for seeds in finished):
        return []
    seeds = ("seed " if len(common) == 1 else "seeds ") + ", ".join(str(s) for s in sorted(common))
    return [f"The same over the seeds every group has finished ({seeds}), seed for seed:", "",
            _markdown_table(spec, [r for r in _pooled_if_shown(spec, results) if r.job.seed in common]), ""]


def missing_lines(results: list[RunResult]) -> list[str]:
    """One line per run that is not finished and per evaluation that is not there."""
    lines = []
    for r in results:
        if not r.finished:
            lines.append(f"- `{r.job.name}`: {r.note}")
            continue
        for ev in r.job.evaluations:
            if ev not in r.evals:
                lines.append(f"- `{r.job.name}`: evaluation {ev.label} not made" + (f" ({r.note})" if r.note else ""))
    return lines


def _shown(path: Path) -> str:
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


FINAL_TEST_RULES = {
    "iteration": "the paper's rule: one iteration's training episodes at the final target",
    "evaluation": "training episodes at the final target, confirmed by {n} deterministic episodes at the finest Δ",
    "any_evaluation": "training episodes at the final target, confirmed by {n} deterministic episodes at the finest "
                      "Δ, or a periodic evaluation at the finest Δ at the final target",
}


def final_test_line(spec: ExperimentSpec) -> str:
    """Which final-test rule (``schedule.final_test``) each group's time to target used."""
    parts = []
    for group in spec.groups:
        sched = next(iter(group.configs.values())).schedule
        parts.append(f"{group.label}: {FINAL_TEST_RULES[sched.final_test].format(n=sched.final_test_episodes)}")
    return "Final test (`schedule.final_test`) of each group: " + "; ".join(parts) + "."


def load_line(results: list[RunResult]) -> str:
    """What else the machine did while each run trained, from its metrics: the mean 1-minute load average
    (``load_1m``), the mean share of CPU time the hypervisor stole (``cpu_steal``) and the core count
    (``run_info.json``), so that wall times are read beside them; empty when no run has recorded them."""
    parts = []
    for r in sorted(results, key=lambda r: (r.job.group, r.job.seed)):
        loads = [m["load_1m"] for m in r.metrics if "load_1m" in m]
        if not loads:
            continue
        steal = [m["cpu_steal"] for m in r.metrics if "cpu_steal" in m]
        starts = rundir.run_starts(r.job.run_dir) or [{}]
        cpus = starts[-1].get("versions", {}).get("cpus")
        parts.append(f"{r.job.group}/seed{r.job.seed} load {np.mean(loads):.1f}" + (f" on {cpus} cores" if cpus else "")
                     + (f", steal {100 * np.mean(steal):.0f} %" if steal else ""))
    if not parts:
        return ""
    return ("The machine while each run trained (means over its iterations of the 1-minute load average and of "
            "the CPU time the hypervisor stole; a run alone loads about as many cores as it has simulator "
            "workers, and steal lengthens wall time without more work): " + "; ".join(parts) + ".")


def _with_pooled(runs: dict[str, dict[int, tuple[dict, list[dict]]]]) -> dict[str, dict[int, dict]]:
    """group -> seed -> summary with the time at pooled iteration costs added where known, from group -> seed ->
    (summary, metrics rows)."""
    pooled = pooled_times({name: {seed: (rows, summary["wall_s"]) for seed, (summary, rows) in seeds.items()}
                           for name, seeds in runs.items()})
    return {name: {seed: {**summary, **({ratio.POOLED: pooled[name][seed]} if seed in pooled[name] else {})}
                   for seed, (summary, _) in seeds.items()} for name, seeds in runs.items()}


def _with_pooled_results(spec: ExperimentSpec, results: list[RunResult]) -> list[RunResult]:
    """``results`` with each finished run's summary given its time at pooled iteration costs, pooled over every
    finished run of ``spec``'s groups."""
    finished = {g.name: {r.job.seed: (r.summary, r.metrics) for r in results
                         if r.job.group == g.name and r.finished and r.summary} for g in spec.groups}
    pooled = _with_pooled(finished)
    return [replace(r, summary=pooled[r.job.group][r.job.seed]) if r.job.seed in pooled.get(r.job.group, {}) else r
            for r in results]


def ratio_lines(spec: ExperimentSpec, results: list[RunResult]) -> list[str]:
    """The ratio section, when the spec asks for one (``report.ratio``); when every run compared can be read as a
    ``final_test: any_evaluation`` run (``periodic_stop``), the same ratio under that rule below it."""
    if spec.ratio is None:
        return []
    labels = {g.name: g.label for g in spec.groups}
    finished = {name: {r.job.seed: r for r in results if r.job.group == name and r.finished and r.summary}
                for name in spec.ratio}
    of, to = spec.ratio
    done = _with_pooled({name: {seed: (r.summary, r.metrics) for seed, r in runs.items()}
                         for name, runs in finished.items()})
    lines = ["## Ratio of time and samples to the final target", "",
             *ratio.markdown(labels[of], labels[to], done[of], done[to]), ""]
    compared = [r for runs in finished.values() for r in runs.values()]
    if not compared or not all(periodic_stop.applies(r.job.config) for r in compared):
        return lines
    cut = {name: {seed: periodic_stop.as_any_evaluation(r.summary, r.metrics, r.job.config)
                  for seed, r in runs.items()} for name, runs in finished.items()}
    ended = sorted(f"{name}/seed{seed}" for name, seeds in cut.items() for seed, (s, _) in seeds.items()
                   if s.get("ended_by_evaluation"))
    redone = _with_pooled(cut)
    return [*lines, "### Had a periodic evaluation at the target also ended the run", "",
            "The same runs under `schedule.final_test: any_evaluation`: a periodic evaluation at the finest Δ on the "
            "last rung at or above the final target ends the run too. The runs are the same up to that evaluation, "
            "so each is cut at its first one (`prpd_core/experiments/periodic_stop.py`): exact, not an estimate. "
            + (f"Cut: {', '.join(ended)}." if ended else "No run is cut: none had such an evaluation before its end."),
            "", *ratio.markdown(labels[of], labels[to], redone[of], redone[to]), ""]


def drop_lines(spec: ExperimentSpec, results: list[RunResult]) -> list[str]:
    """The drop section, when the spec asks for one (``report.drop``)."""
    if spec.drop is None:
        return []
    labels = {g.name: g.label for g in spec.groups}

    def rates(group: str, ev: Evaluation) -> list[float]:
        return [r.evals[ev]["success_rate"] for r in results if r.job.group == group and r.finished and ev in r.evals]

    rows = [(ev.label, rates(spec.drop.start, ev), rates(spec.drop.end, ev)) for ev in spec.evaluations]
    return drop.markdown(labels[spec.drop.start], labels[spec.drop.end], rows, spec.drop.paper)


def write_report(spec: ExperimentSpec, runs_root: Path, out_dir: Path, command: str, run_command: str) -> Path:
    """Write ``out_dir/README.md`` and ``out_dir/NAME.png``; returns the README's path."""
    from prpd_core.provenance import git_commit

    results = collect(spec, runs_root)
    out_dir.mkdir(parents=True, exist_ok=True)
    figure = out_dir / f"{spec.name}.png"
    draw(spec, results, figure)
    counts = {s: sum(r.state == s for r in results) for s in (FINISHED, PARTIAL, FAILED, MISSING, CONFLICT)}
    missing = missing_lines(results)
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    text = [
        f"# Experiment `{spec.name}`", "",
        spec.description[0].upper() + spec.description[1:] + (f". Mirrors the paper's {spec.paper}." if spec.paper
                                                               else "."), "",
        f"Spec `{_shown(spec.path)}`, runs in `{_shown(runs_root)}`: {counts[FINISHED]} of {len(results)} runs "
        f"finished ({counts[PARTIAL]} partial, {counts[FAILED]} failed, {counts[MISSING]} not started, "
        f"{counts[CONFLICT]} conflicting).", "",
        table(spec, results), "",
        "Mean ± sample std over the finished runs' seeds; `(n=k)`: only k of the group's runs have the value; "
        "`≥`: some runs stopped at their budget before the final target, so the mean is a lower bound. "
        "Training time is the trainer's own clock (resumed runs add their parts).", "",
        *same_seeds_lines(spec, results),
        *([POOLED_LINE, ""] if "wall_h_pooled" in spec.table else []),
        *([milestone_line(spec), ""] if spec.milestones else []),
        final_test_line(spec), "",
        *([line, ""] if (line := load_line(results)) else []),
        *pairing_lines(spec, results),
        *ratio_lines(spec, results),
        *drop_lines(spec, results),
        f"![{spec.name}]({figure.name})", "",
        "## Missing", "", *(missing or ["Nothing: every run and evaluation is there."]), "",
        "## Commands", "",
        f"- this report: `{command}` (commit {git_commit()[:12]}, {when})",
        f"- its runs and evaluations: `{run_command}` (each run's resolved config is `config.yaml` in its folder, "
        "each evaluation's `prpd eval` command is in its `train.log`)", "",
    ]
    path = out_dir / "README.md"
    path.write_text("\n".join(text))
    return path
