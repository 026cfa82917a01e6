"""One gradient step of each off-policy learner at the excavation task's sizes, without the simulator: the
networks and batch of configs/prpd_cpu.yaml with the study's ``offpolicy`` settings (batch 512, 256 x 256
critics), the contract's observation and action sizes, a random replay batch, after the first shift (so PRPD's
alpha and KL terms are in every step). Milliseconds per step at each torch thread count, and what the study's
512 steps per iteration cost. Timings, never a pass/fail test; on a machine that runs something else they are
indicative only.

    .venv/bin/python bench/offpolicy_step.py --threads 1 2 --steps 20
"""

from __future__ import annotations

import argparse
import time

import torch

from prpd_core.contract import NUM_ACTIONS, NUM_OBS
from prpd_core.rl.config import ALGOS, config_from_dict, load_config, merge_config
from prpd_core.rl.offpolicy import build_actor, build_learner


def step_ms(algo: str, threads: int, steps: int, batch: int) -> float:
    """Mean milliseconds of one ``_step`` of ``algo``'s learner on ``threads`` torch threads."""
    torch.set_num_threads(threads)
    base = load_config("configs/prpd_cpu.yaml").to_dict()
    cfg = config_from_dict(merge_config(base, {"policy": {"algo": algo}, "offpolicy": {"batch_size": batch}}))
    learner = build_learner(cfg, build_actor(cfg, NUM_OBS, NUM_ACTIONS))
    learner.freeze_previous_policy()
    g = torch.Generator().manual_seed(0)
    b = learner._normalised({
        "obs": torch.randn(batch, NUM_OBS, generator=g), "next_obs": torch.randn(batch, NUM_OBS, generator=g),
        "actions": torch.rand(batch, NUM_ACTIONS, generator=g) * 1.8 - 0.9,
        "rewards": torch.randn(batch, generator=g), "not_terminal": torch.ones(batch)})
    for _ in range(3):  # warm-up
        learner._step(b)
    start = time.perf_counter()
    for _ in range(steps):
        learner._step(b)
    return 1000.0 * (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    offpolicy = [a for a in ALGOS if a != "ppo"]
    parser.add_argument("--algos", nargs="+", default=offpolicy, choices=offpolicy)
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2], help="torch thread counts to time")
    parser.add_argument("--steps", type=int, default=20, help="timed gradient steps per learner and count")
    parser.add_argument("--batch", type=int, default=512)
    args = parser.parse_args()
    cols = " | ".join(f"ms/step, {t} thread{'s' if t > 1 else ''}" for t in args.threads)
    print(f"| learner | {cols} | 512 steps [s], {args.threads[0]} thread | speed-up {args.threads[-1]} / "
          f"{args.threads[0]} |")
    print("|---" * (len(args.threads) + 3) + "|")
    for algo in args.algos:
        ms = [step_ms(algo, t, args.steps, args.batch) for t in args.threads]
        print(f"| {algo} | " + " | ".join(f"{v:.1f}" for v in ms) + f" | {0.512 * ms[0]:.1f} | "
              f"{ms[0] / ms[-1]:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
