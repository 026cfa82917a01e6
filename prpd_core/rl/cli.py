"""``prpd train``, ``prpd eval``, ``prpd export``: thin wrappers over the runner, policy file and evaluator."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from prpd_core.errors import PrpdError
from prpd_core.interrupts import sigterm_as_interrupt


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``train``, ``eval`` and ``export`` sub-commands."""
    train = subparsers.add_parser("train", help="train a policy with PRPD / fixed-resolution PPO / Mix",
                                  description="Train as the config says; outputs go to --out.")
    train.add_argument("--config", required=True, help="YAML run config (see configs/)")
    train.add_argument("--out", required=True, help="run directory (metrics, checkpoints, policy file)")
    train.add_argument("--resume", action="store_true",
                       help="continue from OUT/checkpoint.pt; the config may differ only in the budget "
                            "(schedule.max_iterations, schedule.max_wall_s)")
    train.add_argument("--fork", default=None, metavar="SHIFT1_PT",
                       help="start from another run's shift1.pt (written at its first resolution shift), taking "
                       "its iterations up to there as this run's; the config may differ only in transfer.alpha, "
                       "alpha0, c3 and kl_samples, in the ladder after its first rung (the same last rung) and in "
                       "the budget, which act after the first shift, so the run is the one it would have been from "
                       "scratch (prpd_core/rl/fork.py)")
    train.add_argument("--seed", type=int, default=None, help="override the config's seed")
    train.add_argument("--workers", type=int, default=None,
                       help="simulator processes the envs are sharded over, for a task that shards (overrides "
                       "env.workers; 0 = one per core). Same seed and workers: the same run; other workers: other "
                       "scenes")
    train.add_argument("--rock", default=None, metavar="SPEC",
                       help="for a task with a rock option (excavation): overrides env.options.rock (random, "
                       "box:LxWxH [mm], mesh:PATH, paper:no1..no9)")
    train.add_argument("--ground", default=None, metavar="NAME",
                       help="for a task with a ground option (excavation): overrides env.options.ground "
                       "(silica_sand, kinetic_sand, plastic_pellets)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(func=cmd_train)

    ev = subparsers.add_parser("eval", help="success rate of a policy file, with a 95 %% confidence interval",
                               description="Deterministic evaluation episodes of a policy file.")
    ev.add_argument("--policy", required=True, help="policy file (.npz) written by `prpd train`")
    ev.add_argument("--resolution", type=float, required=True, help="simulation resolution (Δ in mm for excavation)")
    ev.add_argument("--episodes", type=int, default=100)
    ev.add_argument("--dr", default="paper", metavar="PROFILE",
                    help="domain randomisation profile: paper (default), nominal, or for excavation one factor at "
                    "a time: nominal+FACTOR[,FACTOR...] draws those factors from the paper's ranges, "
                    "paper-FACTOR[,...] holds them nominal (factors: prpd_core/sim/randomization.py)")
    ev.add_argument("--backend", default=None, metavar="NAME",
                    help="the task's physics backend (excavation: newton or pybullet; default: the one the policy "
                    "was trained with); 'both' evaluates on each with the same seeds and reports the gap")
    ev.add_argument("--num-envs", type=int, default=0,
                    help="parallel environments (default min(episodes, 128), the paper's E)")
    ev.add_argument("--seed", type=int, default=12345)
    ev.add_argument("--workers", type=int, default=0,
                    help="simulator processes the envs are sharded over (default 0 = one per core)")
    ev.add_argument("--bucket", action="append", default=[], metavar="FIELD=VALUE",
                    help="excavation: evaluate on another fork than the one the policy was trained on, e.g. "
                    "--bucket width=0.12 --bucket tine_count=5 (fields of prpd_core.sim.scene.BucketGeometry, m)")
    ev.add_argument("--rock", default=None, metavar="SPEC",
                    help="for a task with a rock option (excavation): evaluate on this rock instead of the trained "
                    "one: random, box:LxWxH [mm], mesh:PATH (.obj/.stl, mm), paper:no1..no9")
    ev.add_argument("--ground", default=None, metavar="NAME",
                    help="for a task with a ground option (excavation): evaluate on this ground instead of the "
                    "trained one: silica_sand, kinetic_sand, plastic_pellets")
    ev.add_argument("--rock-density", type=float, default=None, metavar="KG_M3",
                    help="for a task with a rock_density option (excavation): the rock's density, e.g. 600 for "
                    "wood (default: the trained one; 0: the DR's 8,000)")
    ev.add_argument("--json", default=None, help="also write the result to this JSON file")
    ev.set_defaults(func=cmd_eval)

    ex = subparsers.add_parser("export", help="policy file from a run's last checkpoint (a live or killed run)",
                               description="Write the policy file of RUN/checkpoint.pt without touching the run: "
                               "for evaluating a run that is still training, or one that was killed.")
    ex.add_argument("--run", required=True, help="run directory holding checkpoint.pt")
    ex.add_argument("--out", required=True, help="policy file to write (.npz)")
    ex.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    from prpd_core.rl.runner import export_checkpoint

    path = export_checkpoint(args.run, args.out)
    print(f"policy {path} from {Path(args.run) / 'checkpoint.pt'}")
    return 0


def _given_options(args: argparse.Namespace, *names: str) -> dict:
    """The task options among ``names`` given on the command line (``--rock`` ...: None when not given)."""
    return {name: getattr(args, name) for name in names if getattr(args, name) is not None}


def cmd_train(args: argparse.Namespace) -> int:
    from prpd_core.rl.config import config_from_dict, load_config, merge_config
    from prpd_core.rl.runner import CHECKPOINT, POLICY, Runner, export_checkpoint

    cfg = load_config(args.config)
    if args.seed is not None:
        cfg = dataclasses.replace(cfg, seed=args.seed)
    if args.workers is not None:
        cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, workers=args.workers))
        cfg.validate()
    overrides = _given_options(args, "rock", "ground")
    if overrides:
        cfg = config_from_dict(merge_config(cfg.to_dict(), {"env": {"options": overrides}}))
    out = Path(args.out)
    if not args.resume and (out / CHECKPOINT).exists():
        raise PrpdError(f"{out} already holds a run (checkpoint.pt); use --resume or another --out")
    if args.fork is not None and args.resume:
        raise PrpdError("--fork starts a run, --resume continues one: give one of them")
    if args.fork is not None and not Path(args.fork).is_file():
        raise PrpdError(f"--fork: no checkpoint {args.fork}")
    try:
        with sigterm_as_interrupt():  # `kill` stops a background run (which ignores SIGINT) cleanly too
            result = Runner(cfg, out, resume=args.resume, progress=False if args.no_progress else None,
                            fork=args.fork).train()
    except KeyboardInterrupt:
        if (out / CHECKPOINT).exists():  # the iteration in flight is dropped; the last checkpoint is whole
            path = export_checkpoint(out, out / POLICY)
            print(f"interrupted: {path} holds the policy of the last checkpoint; continue with --resume",
                  file=sys.stderr)
        raise
    print(f"{result.stop_reason}: {result.iterations} iterations, {result.samples:,} samples, "
          f"{result.wall_s:.1f} s; policy {result.policy_path}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from prpd_core.rl.evaluate_policy import EvalRequest, evaluate_policy_file

    options = {"bucket": _bucket_overrides(args.bucket)} if args.bucket else {}
    options |= _given_options(args, "rock", "ground", "rock_density")
    record = evaluate_policy_file(EvalRequest(args.policy, args.resolution, args.episodes, args.dr, args.backend,
                                              args.num_envs, args.seed, args.workers, options))
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=2))
    return 0


def _bucket_overrides(items: list[str]) -> dict[str, float | int]:
    """``["width=0.12", "tine_count=5"]`` -> ``{"width": 0.12, "tine_count": 5}`` (checked by the env)."""
    out: dict[str, float | int] = {}
    for item in items:
        name, sep, text = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = int(text) if text.strip().lstrip("-").isdigit() else float(text)
        except ValueError:
            raise PrpdError(f"--bucket takes FIELD=NUMBER, got {item!r}") from None
    return out
