"""``prpd train`` and ``prpd eval``: thin wrappers over the runner, the policy file and the evaluator."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import torch

from prpd_core.errors import PrpdError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``train`` and ``eval`` sub-commands."""
    train = subparsers.add_parser("train", help="train a policy with PRPD / fixed-resolution PPO / Mix",
                                  description="Train as the config says; outputs go to --out.")
    train.add_argument("--config", required=True, help="YAML run config (see configs/)")
    train.add_argument("--out", required=True, help="run directory (metrics, checkpoints, policy file)")
    train.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    train.add_argument("--seed", type=int, default=None, help="override the config's seed")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(func=cmd_train)

    ev = subparsers.add_parser("eval", help="success rate of a policy file, with a 95 %% confidence interval",
                               description="Deterministic evaluation episodes of a policy file.")
    ev.add_argument("--policy", required=True, help="policy file (.npz) written by `prpd train`")
    ev.add_argument("--resolution", type=float, required=True, help="simulation resolution (Δ, mm)")
    ev.add_argument("--episodes", type=int, default=100)
    ev.add_argument("--dr", choices=("nominal", "paper"), default="paper",
                    help="domain randomisation profile")
    ev.add_argument("--backend", choices=("newton", "pybullet"), default=None,
                    help="excavation physics backend (default: the one the policy was trained with)")
    ev.add_argument("--num-envs", type=int, default=0,
                    help="parallel environments (default min(episodes, 64))")
    ev.add_argument("--seed", type=int, default=12345)
    ev.add_argument("--json", default=None, help="also write the result to this JSON file")
    ev.set_defaults(func=cmd_eval)


def cmd_train(args: argparse.Namespace) -> int:
    from prpd_core.rl.config import load_config
    from prpd_core.rl.runner import Runner

    cfg = load_config(args.config)
    if args.seed is not None:
        cfg = dataclasses.replace(cfg, seed=args.seed)
    out = Path(args.out)
    if not args.resume and (out / "checkpoint.pt").exists():
        raise PrpdError(f"{out} already holds a run (checkpoint.pt); use --resume or another --out")
    result = Runner(cfg, out, resume=args.resume, progress=False if args.no_progress else None).train()
    print(f"{result.stop_reason}: {result.iterations} iterations, {result.samples:,} samples, "
          f"{result.wall_s:.1f} s; policy {result.policy_path}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from prpd_core.rl.config import EnvSection
    from prpd_core.rl.envs import make_env_factory, task_layout
    from prpd_core.rl.evaluate import run_episodes, wilson_interval
    from prpd_core.rl.policy_file import PolicyFileError, load_policy, read_policy_meta

    if args.episodes < 1:
        raise PrpdError(f"--episodes must be >= 1, got {args.episodes}")
    if args.resolution <= 0:
        raise PrpdError(f"--resolution must be > 0, got {args.resolution}")
    meta = read_policy_meta(args.policy)
    prov = meta.get("provenance", {})
    task = prov.get("task")
    if task not in ("excavation", "toy"):
        raise PolicyFileError(f"policy file {args.policy} names no known task (provenance.task = {task!r})")
    policy = load_policy(args.policy, expected_layout=task_layout(task))
    env_cfg = dict(prov.get("config", {}).get("env", {}))
    env_cfg.update(task=task, dr_profile=args.dr)
    if args.backend is not None:
        env_cfg["backend"] = args.backend
    known = {f.name for f in dataclasses.fields(EnvSection)}
    env_section = EnvSection(**{k: v for k, v in env_cfg.items() if k in known})
    env_section.validate()
    num_envs = args.num_envs or min(args.episodes, 64)
    env = make_env_factory(env_section)(args.resolution, num_envs, args.seed)

    def act(obs: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(policy.act_batch(obs.cpu().numpy()))

    successes, n = run_episodes(env, act, args.episodes, policy.reset)
    lo, hi = wilson_interval(successes, n)
    line = (f"success {successes / n:.3f} ({successes}/{n}), 95% CI [{lo:.3f}, {hi:.3f}] at resolution "
            f"{args.resolution:g}, dr {args.dr}")
    if task == "excavation":
        line += f", backend {env_section.backend}"
    print(line)
    if args.json:
        Path(args.json).write_text(json.dumps({
            "success_rate": successes / n, "successes": successes, "episodes": n, "ci95": [lo, hi],
            "resolution": args.resolution, "dr": args.dr, "policy_sha256": policy.sha256,
            "seed": args.seed, "task": task}, indent=2))
    if hasattr(env, "close"):
        env.close()
    return 0
