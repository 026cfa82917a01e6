"""``prpd main``: what ``make run`` does -- a short PRPD training run, then sim-in-the-loop evaluation of
two policies (the shipped reference policy and the one just trained) through the ROS 2 nodes, in the
processed and the hardware chain, one rosbag2 per trial. It ends with one success table (policy x chain,
Wilson 95 %), a PNG (the short run's learning curve and every trial's outcome) and the list of bags.

Outputs under ``--out`` (default ``runs/main``): ``train/`` (the trainer's run directory: resolved config,
versions, metrics, checkpoints, ``policy.npz``), ``eval-<time>/<policy>-<chain>/`` (one bag per trial plus
``summary.json``/``summary.csv``), ``eval-<time>/summary.png`` and ``main_summary.json``. Running it
again resumes or reuses the training run in ``train/`` and evaluates into a new folder.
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
REFERENCE_POLICY = "policies/prpd_cpu_seed1/policy.npz"
"""The shipped reference policy, relative to the repository root (its model card beside it)."""
CHAINS = ("processed", "hardware")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``main`` sub-command."""
    p = subparsers.add_parser(
        "main", help="the main job: short PRPD training + evaluation of two policies through the ROS nodes",
        description="Train a policy with PRPD on the embedded CPU default (about 7 minutes; or skip with "
                    "--policy), then evaluate it and the shipped reference policy through the sim, "
                    "perception and policy nodes in the processed and the hardware chain, recording every "
                    "trial to a rosbag2. Ends with the success table, a PNG summary and the bag paths "
                    "(about 11 minutes in all on 2 cores from a fresh clone).")
    p.add_argument("--out", default="runs/main", help="output folder (default: runs/main)")
    p.add_argument("--policy", default=None, help="evaluate this policy file instead of training one")
    p.add_argument("--reference", default=REFERENCE_POLICY,
                   help=f"the reference policy evaluated beside it (default {REFERENCE_POLICY}; 'none' skips it)")
    p.add_argument("--config", default=None,
                   help="training config (default: the embedded prpd_core/data/main_job.yaml)")
    p.add_argument("--trials", type=int, default=4, help="trials per policy and chain (default 4)")
    p.add_argument("--chains", default=",".join(CHAINS),
                   help="comma-separated chains: processed (sim publishes /prpd/* directly), hardware (rig-level "
                        "topics through the perception nodes and the UR5e bridge); default both")
    p.add_argument("--resolution", type=float, default=None,
                   help="evaluation Δ in mm (default: each policy's finest training resolution)")
    p.add_argument("--dr", choices=("nominal", "paper"), default="paper", help="DR profile of the trials")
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


def policy_resolution(path: Path, override: float | None) -> float:
    """``override``, or the finest resolution the policy was trained at (50 mm if the file does not say)."""
    from prpd_core.rl.policy_file import read_policy_meta

    if override is not None:
        return override
    return float(read_policy_meta(str(path)).get("provenance", {}).get("finest_resolution") or 50.0)


def parse_chains(text: str) -> list[str]:
    chains = [c.strip() for c in text.split(",") if c.strip()]
    bad = [c for c in chains if c not in CHAINS]
    if not chains or bad:
        raise PrpdError(f"--chains must name {' and/or '.join(CHAINS)}, got '{text}'")
    return chains


def cmd_main(args: argparse.Namespace) -> int:
    from prpd_core.main_summary import Evaluation, plot_summary, success_table
    from prpd_core.provenance import versions
    from prpd_core.rl.metrics import read_metrics
    from prpd_core.ros.trial_runner import EvalSettings, run_eval

    if args.trials < 1:
        raise PrpdError(f"--trials must be at least 1, got {args.trials}")
    chains = parse_chains(args.chains)
    policies: list[tuple[str, Path]] = []
    if args.reference.lower() != "none":
        reference = Path(args.reference)
        if not reference.is_file():
            raise PrpdError(f"reference policy '{reference}' does not exist (run from the repository root, or "
                            "give --reference FILE or --reference none)")
        policies.append(("reference", reference))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    train_summary: dict | None = None
    metrics: list[dict] = []
    if args.policy is None:
        cfg = load_job_config(args.config)
        if args.seed is not None:
            cfg.seed = args.seed
        seed = cfg.seed
        trained, train_summary = train_policy(cfg, out / "train")
        metrics = read_metrics(out / "train" / "metrics.jsonl")
        policies.append(("short run", trained))
    else:
        trained = Path(args.policy)
        seed = args.seed or 0
        if not trained.is_file():
            raise PrpdError(f"policy file '{trained}' does not exist")
        policies.append(("--policy", trained))
    t_train = time.perf_counter() - t0
    folder = out / f"eval-{time.strftime('%Y%m%d-%H%M%S')}"
    evals: list[Evaluation] = []
    for name, path in policies:
        resolution = policy_resolution(path, args.resolution)
        for chain in chains:
            bags = folder / f"{name.replace(' ', '_').strip('-')}-{chain}"
            print(f"[main] {name} policy ({path}) through the {chain} chain: {args.trials} trials at "
                  f"Δ {resolution:g} mm, DR {args.dr}; bags -> {bags}", flush=True)
            summary = run_eval(EvalSettings(str(path.resolve()), resolution, args.trials, bags, chain=chain,
                                            dr_profile=args.dr, seed=seed))
            evals.append(Evaluation(name, chain, resolution, [r["success"] for r in summary["results"]],
                                    summary["bags"]))
    table = success_table(evals)
    png = plot_summary(metrics, evals, folder / "summary.png")
    print(f"\n{table}\n\nsummary plot: {png}\nbags:")
    for e in evals:
        for bag in e.bags:
            print(f"  {bag}")
    job = {"policies": {name: str(path) for name, path in policies}, "chains": chains, "dr_profile": args.dr,
           "seed": seed, "trials": args.trials, "training": train_summary, "evaluation": str(folder),
           "results": [{"policy": e.policy, "chain": e.chain, "resolution_mm": e.resolution_mm,
                        "successes": e.successes, "completed": e.completed, "outcomes": e.outcomes}
                       for e in evals],
           "table": table, "plot": str(png), "time_train_s": t_train,
           "time_total_s": time.perf_counter() - t0, "versions": versions()}
    (out / "main_summary.json").write_text(json.dumps(job, indent=2, default=str))
    print(f"\n[main] done in {job['time_total_s'] / 60:.1f} min; summary {out / 'main_summary.json'}")
    return 0 if all(e.completed == len(e.outcomes) for e in evals) else 1
