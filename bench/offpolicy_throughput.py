"""Throughput of each learner on the toy task: simulation, acting and update time per iteration, gradient
steps per sample, and wall time per 1,000 samples (PPO for reference). The off-policy learners run the
``offpolicy`` section's defaults (batch 512, one gradient step per vectorised step, 256 x 256 critics), the
networks of configs/toy_smoke.yaml, fixed Δ20, 64 envs x 32 steps; acting on one torch thread, the gradient
steps on ``offpolicy.update_threads`` (default: the run's cores, the toy's 1). Timings, never a pass/fail test; on a
machine that runs something else they are indicative only.

    .venv/bin/python bench/offpolicy_throughput.py --iterations 3 --resolution 20
"""

from __future__ import annotations

import argparse
import tempfile

import torch

from prpd_core.rl.config import ALGOS, config_from_dict, load_config, merge_config
from prpd_core.rl.metrics import Throughput, read_metrics, throughput
from prpd_core.rl.runner import Runner


def measure(algo: str, iterations: int, resolution: float, updates_per_step: float) -> Throughput:
    base = load_config("configs/toy_smoke.yaml").to_dict()
    overlay = {"policy": {"algo": algo}, "schedule": {"mode": "fixed", "fixed_resolution": resolution,
                                                      "max_iterations": iterations + 1, "final_target": 1.0},
               "offpolicy": {"updates_per_step": updates_per_step}, "log": {"eval_interval": 0}}
    cfg = config_from_dict(merge_config(base, overlay))
    with tempfile.TemporaryDirectory() as out:
        Runner(cfg, out).train()
        rows = read_metrics(f"{out}/metrics.jsonl")[1:]  # the first iteration warms up
    return throughput(rows, cfg)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--resolution", type=float, default=20.0)
    parser.add_argument("--updates-per-step", type=float, default=1.0)
    parser.add_argument("--algos", nargs="+", default=list(ALGOS))
    args = parser.parse_args()
    torch.set_num_threads(1)
    print("| learner | samples/it | sim s/it | act s/it | update s/it | grad steps/it | updates/sample | "
          "wall s per 1,000 samples |")
    print("|---|---|---|---|---|---|---|---|")
    for algo in args.algos:
        m = measure(algo, args.iterations, args.resolution, args.updates_per_step)
        print(f"| {algo} | {m.samples_per_iteration:.0f} | {m.sim_s:.2f} | {m.act_s:.2f} | {m.update_s:.2f} | "
              f"{m.gradient_steps:g} | {m.updates_per_sample:.4f} | {m.wall_s_per_1000:.2f} |", flush=True)


if __name__ == "__main__":
    main()
