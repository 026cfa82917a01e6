"""Whether a report's groups compare seed for seed: where each group's runs trained (the git commit and CPU model of
each start, from ``run_info.json``), and for how many iterations each run agrees to the last digit with the run of
the same seed in the first group that has one (its metrics), with the ratio of the time those iterations took each.

The trainer is deterministic given seed, config, code and CPU model, so an ablated run and its baseline at one
seed are the same run until their configs part (α = 0 and the baseline: through the first rung), and then a
paired comparison. At other code, or on another CPU model (floating point in the update differs between
models), they part at once and are independent draws, compared only by their means. A run forked from another
(``fork:``, prpd_core/rl/fork.py) holds that run's rows up to the fork: its starts include the source's, and
those rows agree by copy, not by a second computation, so no time ratio is given for them.
"""

from __future__ import annotations

from pathlib import Path

from prpd_core.experiments import rundir
from prpd_core.experiments.spec import ExperimentSpec

AGREE_KEYS = ("surrogate", "reward_per_step")
"""The metrics two iterations must share exactly to count as the same iteration."""


def fork_record(run_dir: Path) -> dict | None:
    """What a forked run's first start recorded of its source (``run_info.json``), or None."""
    first = (rundir.run_starts(run_dir) or [{}])[0]
    return first.get("fork")


def starts(run_dir: Path) -> list[str]:
    """Each start of the run (a resumed run has several, a forked one its source's first), oldest first, as
    "COMMIT (CPU)"."""
    shown = []
    for s in [*(fork_record(run_dir) or {}).get("source_starts", []), *rundir.run_starts(run_dir)]:
        v = s.get("versions", {})
        cpu = f"{v['cpu_model']}, {v.get('cpu_capability', '?')}" if v.get("cpu_model") else "CPU not recorded"
        shown.append(f"{str(v.get('git_commit') or 'unknown')[:12]} ({cpu})")
    return shown


def agreeing_iterations(first: list[dict], second: list[dict]) -> int:
    """How many leading iterations of two runs' metrics are the same to the last digit."""
    n = 0
    for a, b in zip(first, second, strict=False):
        if a.get("iteration") != b.get("iteration") or any(a.get(k) != b.get(k) for k in AGREE_KEYS):
            break
        n += 1
    return n


def shared_time_ratio(first: list[dict], second: list[dict], n: int) -> float | None:
    """The time the second run's first ``n`` iterations took over the first run's: the same work, so the ratio is
    how fast the host ran each (None without shared iterations or their times)."""
    times = [[r.get("time_iteration_s") for r in rows[:n]] for rows in (first, second)]
    if n == 0 or any(t is None for ts in times for t in ts) or not sum(times[0]):
        return None
    return sum(times[1]) / sum(times[0])


def _agreement(ref: list[dict], other: list[dict], fork: dict | None) -> str:
    n = agreeing_iterations(ref, other)
    if fork is not None:
        return f"{n} (forked at iteration {fork['iteration']}: those rows are its source's)"
    ratio = shared_time_ratio(ref, other, n)
    return f"{n}" + (f" (in {ratio:.2f}x the time)" if ratio is not None else "")


def pairing_lines(spec: ExperimentSpec, results: list) -> list[str]:
    """The report's paragraph on where the groups trained and how far their runs of one seed agree; empty before
    any run has trained."""
    labels = {g.name: g.label for g in spec.groups}
    order = {g.name: i for i, g in enumerate(spec.groups)}
    trained = sorted((r for r in results if r.metrics), key=lambda r: (order[r.job.group], r.job.seed))
    if not trained:
        return []
    where: dict[str, list[str]] = {}
    for r in trained:
        found = where.setdefault(r.job.group, [])
        found += [s for s in dict.fromkeys(starts(r.job.run_dir)) if s not in found]
    text = ("Commit and CPU of each start of each group's runs: "
            + "; ".join(f"{labels[g]}: {', '.join(found) or 'not recorded'}" for g, found in where.items()) + ".")
    seeds = []
    for seed in sorted({r.job.seed for r in trained}):
        runs = [r for r in trained if r.job.seed == seed]
        if len(runs) < 2:
            continue
        ref = runs[0]
        counts = ", ".join(f"{labels[r.job.group]} for {_agreement(ref.metrics, r.metrics, fork_record(r.job.run_dir))}"
                           for r in runs[1:])
        seeds.append(f"seed {seed}, with {labels[ref.job.group]}: {counts}")
    if seeds:
        text += (" Iterations each run agrees to the last digit (update surrogate and reward) with the run of its "
                 "seed in the first group that has one, which it does until their configs part if it trained at the "
                 "same code on the same CPU model, and not at all otherwise; in brackets, the time those iterations "
                 "took it over the time they took the first run, which is the same work, so how fast the host ran "
                 "each (a wall-time difference within it is the host's): " + "; ".join(seeds) + ".")
    return [text, ""]
