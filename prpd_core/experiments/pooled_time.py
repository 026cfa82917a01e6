"""Training time at pooled per-iteration costs: each run's time to target as if every run had trained on one host.

Runs of one study train in different sessions on a shared host whose speed varies (steal, other load): the same
Δ70 rollout took 2.9 s in one session and 7.3 s in another. Wall time then mixes the method with the host of
the day. This re-times every run from its own iterations: each iteration at Δ costs the median simulation time
at Δ over every iteration of every run compared (``time_sim_s``: the same simulator in every group) plus the
median of the rest of an iteration (acting, the update, logging) over its own group's iterations at Δ, so a
method's own overhead stays its own. The run's time outside iterations (final-test evaluations, checkpoints)
is added as measured. It is an estimate beside the measured wall time, not a replacement for it.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

SIM, ITERATION = "time_sim_s", "time_iteration_s"


def _timed(rows: list[dict]) -> bool:
    return bool(rows) and all(SIM in r and ITERATION in r and "resolution" in r for r in rows)


def pooled_times(runs: dict[str, dict[int, tuple[list[dict], float]]]) -> dict[str, dict[int, float]]:
    """group -> seed -> time to target at pooled costs, from group -> seed -> (its metrics rows, its wall time to
    target). Runs whose rows lack the iteration timings are left out."""
    timed = {g: {s: run for s, run in seeds.items() if _timed(run[0])} for g, seeds in runs.items()}
    sim: dict[float, list[float]] = defaultdict(list)
    rest: dict[tuple[str, float], list[float]] = defaultdict(list)
    for group, seeds in timed.items():
        for rows, _ in seeds.values():
            for r in rows:
                sim[r["resolution"]].append(r[SIM])
                rest[group, r["resolution"]].append(r[ITERATION] - r[SIM])
    sim_cost = {res: float(np.median(v)) for res, v in sim.items()}
    rest_cost = {key: float(np.median(v)) for key, v in rest.items()}
    out: dict[str, dict[int, float]] = {}
    for group, seeds in timed.items():
        out[group] = {}
        for seed, (rows, wall_s) in seeds.items():
            outside = max(0.0, wall_s - sum(r[ITERATION] for r in rows))
            out[group][seed] = outside + sum(sim_cost[r["resolution"]] + rest_cost[group, r["resolution"]]
                                             for r in rows)
    return out
