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
from prpd_core.rl.metrics import read_metrics
from prpd_core.rl.runner import Runner


def measure(algo: str, iterations: int, resolution: float, updates_per_step: float) -> dict:
    base = load_config("configs/toy_smoke.yaml").to_dict()
    overlay = {"policy": {"algo": algo}, "schedule": {"mode": "fixed", "fixed_resolution": resolution,
                                                      "max_iterations": iterations + 1, "final_target": 1.0},
               "offpolicy": {"updates_per_step": updates_per_step}, "log": {"eval_interval": 0}}
    cfg = config_from_dict(merge_config(base, overlay))
    with tempfile.TemporaryDirectory() as out:
        Runner(cfg, out).train()
        rows = read_metrics(f"{out}/metrics.jsonl")[1:]  # the first iteration warms up
    per_it = cfg.ppo.num_steps * cfg.env.num_envs
    sim = sum(r["time_sim_s"] for r in rows) / len(rows)
    act = sum(r["time_act_s"] for r in rows) / len(rows)
    upd = sum(r["time_update_s"] for r in rows) / len(rows)
    wall = sum(r["time_iteration_s"] for r in rows) / len(rows)
    steps = rows[-1].get("gradient_steps", cfg.ppo.num_epochs * cfg.ppo.num_mini_batches)
    return {"algo": algo, "samples_per_iteration": per_it, "sim_s": sim, "act_s": act, "update_s": upd,
            "gradient_steps": steps, "updates_per_sample": steps / per_it, "wall_s_per_1000": 1000 * wall / per_it}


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
        print(f"| {m['algo']} | {m['samples_per_iteration']:.0f} | {m['sim_s']:.2f} | {m['act_s']:.2f} | "
              f"{m['update_s']:.2f} | {m['gradient_steps']} | {m['updates_per_sample']:.4f} | "
              f"{m['wall_s_per_1000']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
