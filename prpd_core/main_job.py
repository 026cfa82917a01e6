"""``prpd main``: what ``make run`` does -- a short PRPD training run, then sim-in-the-loop evaluation
through the ROS 2 nodes with one rosbag2 per trial, ending with the success table and the bag paths.

Outputs under ``--out`` (default ``runs/main``): ``train/`` (the trainer's run directory: resolved config,
versions, metrics, checkpoints, ``policy.npz``), ``bags-<time>/`` (one bag per trial plus
``summary.json``/``summary.csv``) and ``main_summary.json`` tying both together. Running it again resumes
or reuses the training run in ``train/`` and evaluates into a new bag folder.
"""

from __future__ import annotations

import argparse
import json
import time
from importlib import resources
from pathlib import Path

import yaml

from prpd_core.errors import PrpdError

DEFAULT_CONFIG = "main_job.yaml"
"""The embedded training config (``prpd_core/data/main_job.yaml``)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``main`` sub-command."""
    p = subparsers.add_parser(
        "main", help="the main job: short PRPD training + sim-in-the-loop ROS evaluation with bags",
        description="Train a policy with PRPD on the embedded CPU default (about 12 minutes; or skip with "
                    "--policy), then run evaluation trials through the sim, perception and policy nodes, "
                    "recording every trial to a rosbag2. Prints the success table and the bag paths.")
    p.add_argument("--out", default="runs/main", help="output folder (default: runs/main)")
    p.add_argument("--policy", default=None, help="evaluate this policy file instead of training one")
    p.add_argument("--config", default=None,
                   help="training config (default: the embedded prpd_core/data/main_job.yaml)")
    p.add_argument("--trials", type=int, default=4, help="evaluation trials through the nodes (default 4)")
    p.add_argument("--resolution", type=float, default=None,
                   help="evaluation Δ in mm (default: the finest rung of the training ladder, or the "
                        "policy's training resolution)")
    p.add_argument("--dr", choices=("nominal", "paper"), default="paper", help="DR profile of the trials")
    p.add_argument("--chain", choices=("processed", "hardware"), default="processed",
                   help="processed: sim publishes /prpd/* directly; hardware: rig-level topics through the "
                        "perception nodes")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of training and evaluation (default: the config's seed, 0 with --policy)")
    p.set_defaults(func=cmd_main)


def load_job_config(path: str | None):
    """The training config: ``path`` or the embedded default."""
    from prpd_core.rl.config import config_from_dict, load_config

    if path is not None:
        return load_config(path)
    text = resources.files("prpd_core.data").joinpath(DEFAULT_CONFIG).read_text()
    return config_from_dict(yaml.safe_load(text))


def train_policy(cfg, out_dir: Path) -> tuple[Path, dict]:
    """Run (or resume, or reuse) the training run in ``out_dir``; returns the policy path and its summary."""
    from prpd_core.rl.runner import CHECKPOINT, Runner

    summary_file = out_dir / "summary.json"
    resume = (out_dir / CHECKPOINT).exists()
    if resume and summary_file.exists():
        summary = json.loads(summary_file.read_text())
        if Path(summary["policy_path"]).is_file():
            print(f"[main] reusing the finished training run in {out_dir} ({summary['stop_reason']}, "
                  f"{summary['samples']:,} samples)")
            return Path(summary["policy_path"]), summary
    print(f"[main] {'resuming' if resume else 'starting'} PRPD training in {out_dir}: ladder "
          f"{cfg.schedule.ladder} mm, {cfg.env.num_envs} envs, DR {cfg.env.dr_profile}, budget "
          f"{cfg.schedule.max_wall_s:.0f} s")
    result = Runner(cfg, out_dir, resume=resume).train()
    summary = json.loads(summary_file.read_text())
    ladder = result.schedule["ladder"]
    last = ladder[min(result.schedule["stage"], len(ladder) - 1)]
    print(f"[main] training {result.stop_reason}: {result.iterations} iterations, {result.samples:,} samples, "
          f"{result.wall_s:.0f} s, last Δ {last:g} mm")
    return result.policy_path, summary


def cmd_main(args: argparse.Namespace) -> int:
    from prpd_core.rl.policy_file import read_policy_meta
    from prpd_core.rl.provenance import versions
    from prpd_core.ros.trial_runner import run_eval

    if args.trials < 1:
        raise PrpdError(f"--trials must be at least 1, got {args.trials}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    train_summary: dict | None = None
    if args.policy is None:
        cfg = load_job_config(args.config)
        if args.seed is not None:
            cfg.seed = args.seed
        seed = cfg.seed
        policy, train_summary = train_policy(cfg, out / "train")
        resolution = args.resolution or float(cfg.schedule.resolutions()[-1])
    else:
        policy = Path(args.policy)
        seed = args.seed or 0
        if not policy.is_file():
            raise PrpdError(f"policy file '{policy}' does not exist")
        meta = read_policy_meta(str(policy))
        resolution = args.resolution or float(meta.get("provenance", {}).get("finest_resolution") or 50.0)
    t_train = time.perf_counter() - t0
    bags = out / f"bags-{time.strftime('%Y%m%d-%H%M%S')}"
    print(f"[main] evaluating {policy} through the ROS nodes: {args.trials} trials at Δ {resolution:g} mm, "
          f"DR {args.dr}, {args.chain} chain; bags -> {bags}")
    summary = run_eval(str(policy.resolve()), resolution, args.trials, bags, chain=args.chain,
                       dr_profile=args.dr, seed=seed, log=print)
    print("\nbags:")
    for bag in summary["bags"]:
        print(f"  {bag}")
    job = {"policy": str(policy), "resolution_mm": resolution, "dr_profile": args.dr, "chain": args.chain,
           "seed": seed, "trials": args.trials, "training": train_summary, "evaluation": str(bags),
           "success_rate": summary["success_rate"], "time_train_s": t_train,
           "time_total_s": time.perf_counter() - t0, "versions": versions()}
    (out / "main_summary.json").write_text(json.dumps(job, indent=2, default=str))
    print(f"\n[main] done in {job['time_total_s'] / 60:.1f} min; summary {out / 'main_summary.json'}")
    return 0 if summary["completed"] == summary["trials"] else 1
