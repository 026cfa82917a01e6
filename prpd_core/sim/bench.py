"""Simulator speed: wall time per agent step and per sample for each (Δ, number of environments)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from prpd_core.sim.env import EnvConfig, ExcavationVecEnv
from prpd_core.sim.scripted import ScriptedScoop


@dataclass
class BenchRow:
    """One measured (or skipped) pair."""

    resolution_mm: float
    num_envs: int
    particles_per_env: float = float("nan")
    ms_per_step: float = float("nan")
    ms_per_sample: float = float("nan")
    ratio_to_coarsest: float = float("nan")
    build_s: float = float("nan")
    skipped: str = ""

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)


def bench_pair(resolution_mm: float, num_envs: int, steps: int, backend: str, device: str,
               budget_s: float) -> BenchRow:
    """Time ``steps`` agent steps of the scripted scoop (it digs under and lifts the rock, so the costly
    rock-soil contacts and woken grains are in the timing); skip, with a reason, pairs that would exceed
    ``budget_s``."""
    row = BenchRow(resolution_mm, num_envs)
    start = time.perf_counter()
    env = ExcavationVecEnv(EnvConfig(resolution_mm=resolution_mm, num_envs=num_envs, dr_profile="paper",
                                     backend=backend, device=device, seed=0, episode_steps=10**9))
    row.build_s = time.perf_counter() - start
    row.particles_per_env = float(np.mean([len(s.soil_positions) for s in env.scenes]))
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
    """Per-sample cost of each Δ relative to the coarsest Δ measured at the same number of envs."""
    for row in rows:
        same_n = [r for r in rows if r.num_envs == row.num_envs and np.isfinite(r.ms_per_sample)]
        if same_n and np.isfinite(row.ms_per_sample):
            base = max(same_n, key=lambda r: r.resolution_mm)
            row.ratio_to_coarsest = row.ms_per_sample / base.ms_per_sample
