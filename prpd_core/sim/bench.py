"""Simulator speed: wall time per agent step and per sample for each (Δ, number of environments)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from prpd_core.sim.env import EnvConfig
from prpd_core.sim.scripted import ScriptedScoop
from prpd_core.sim.sharded import make_excavation_env


@dataclass
class BenchRow:
    """One measured (or skipped) pair."""

    resolution_mm: float
    num_envs: int
    workers: int = 1
    particles_per_env: float = float("nan")
    ms_per_step: float = float("nan")
    ms_per_sample: float = float("nan")
    ratio_to_coarsest: float = float("nan")
    speedup_vs_one_worker: float = float("nan")
    """Samples per second against the same (Δ, envs) with one worker, measured in the same run."""
    build_s: float = float("nan")
    skipped: str = ""

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)


def bench_pair(resolution_mm: float, num_envs: int, steps: int, backend: str, device: str,
               budget_s: float, workers: int = 1) -> BenchRow:
    """Time ``steps`` agent steps of the scripted scoop (it digs under and lifts the rock, so the costly
    rock-soil contacts and woken grains are in the timing) with the envs sharded over ``workers``
    processes; skip, with a reason, pairs that would exceed ``budget_s``."""
    row = BenchRow(resolution_mm, num_envs, workers)
    start = time.perf_counter()
    env = make_excavation_env(EnvConfig(resolution_mm=resolution_mm, num_envs=num_envs, dr_profile="paper",
                                        backend=backend, device=device, seed=0, episode_steps=10**9), workers)
    row.build_s = time.perf_counter() - start
    row.particles_per_env = float(np.mean(env.describe()["particles_per_env"]))
    policy = ScriptedScoop(num_envs)
    obs = env.get_observations().numpy()
    probe = time.perf_counter()
    obs = env.step(policy.act(obs))[0].numpy()  # warm-up, also the cost probe
    per_step = time.perf_counter() - probe
    if row.build_s + per_step * (steps + 1) > budget_s:
        row.skipped = (f"one step took {per_step:.2f} s: {steps} steps would exceed the {budget_s:.0f} s "
                       "budget per pair")
        env.close()
        return row
    t0 = time.perf_counter()
    for _ in range(steps):
        obs = env.step(policy.act(obs))[0].numpy()
    elapsed = time.perf_counter() - t0
    env.close()
    row.ms_per_step = elapsed / steps * 1e3
    row.ms_per_sample = row.ms_per_step / num_envs
    return row


def add_ratios(rows: list[BenchRow]) -> None:
    """Per-sample cost of each Δ relative to the coarsest Δ at the same envs and workers, and the speed-up of
    each worker count over one worker at the same Δ and envs."""
    for row in rows:
        if not np.isfinite(row.ms_per_sample):
            continue
        same = [r for r in rows if (r.num_envs, r.workers) == (row.num_envs, row.workers)
                and np.isfinite(r.ms_per_sample)]
        base = max(same, key=lambda r: r.resolution_mm)
        row.ratio_to_coarsest = row.ms_per_sample / base.ms_per_sample
        one = [r for r in rows if (r.resolution_mm, r.num_envs, r.workers) == (row.resolution_mm, row.num_envs, 1)
               and np.isfinite(r.ms_per_sample)]
        if one:
            row.speedup_vs_one_worker = one[0].ms_per_sample / row.ms_per_sample
