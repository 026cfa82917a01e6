"""Diagnostic probe (not a test): how far a held rock slides on a bucket that stands still.

A controller (the scripted scoop, or a policy file) drives every environment until ``--freeze-step``;
from then on the action is zero, so the bucket target and pose stay put. The rock's centre is tracked
in the bucket frame (x along the tines, y across them, z normal to them). A rock counts as held when,
at the freeze, the task's own test says it is on the fork (``task.rock_in_bucket``) and the bucket is
above ``--min-lift`` in the tray frame; it has left when that test fails at the episode's end.
The script prints the drift of the held rocks from 5 steps after the freeze to the episode's end:
median, p90, max, how many moved more than 5 mm, and how many left the fork. With static friction
the drift would be zero; docs/decisions.md ("Known limitation") records what it measured.

    .venv/bin/python tools/diagnostics/held_rock_creep.py                                 # scripted scoop, Δ30, 64 envs
    .venv/bin/python tools/diagnostics/held_rock_creep.py --policy runs/v3/cpu/policy.npz --freeze-step 50 --seed 11
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))  # report.py, shared with the benchmarks

from report import emit_json  # noqa: E402

from prpd_core import contract  # noqa: E402
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv  # noqa: E402
from prpd_core.sim.scripted import ScriptedScoop  # noqa: E402
from prpd_core.sim.task import to_bucket_frame  # noqa: E402

MOVED_M = 0.005
"""A held rock that moved more than this in the bucket frame [m] counts as creeping."""


def measure(env: ExcavationVecEnv, controller, freeze_step: int, min_lift: float) -> dict:
    """Drive to ``freeze_step``, hold still to the episode's end; drift statistics of the held rocks."""
    obs = env.get_observations().numpy()
    frames, poses, on_fork = [], [], []
    for step in range(contract.EPISODE_STEPS - 1):
        action = np.zeros((env.num_envs, contract.NUM_ACTIONS), dtype=np.float32)
        if step < freeze_step:
            action = np.asarray(controller(obs), dtype=np.float32)
        obs_t, _, _, _ = env.step(action)
        obs = obs_t.numpy()
        truth = env.ground_truth()
        frames.append(to_bucket_frame(truth["rock_pos"], truth["bucket_pose"]))
        poses.append(truth["bucket_pose"].copy())
        on_fork.append(truth["rock_in_bucket"].copy())
    frames, poses, on_fork = np.array(frames), np.array(poses), np.array(on_fork)
    start, end = freeze_step + 5, len(frames) - 1
    held = on_fork[freeze_step] & (poses[freeze_step, :, 2] > min_lift)
    drift = np.linalg.norm(frames[end] - frames[start], axis=1)[held]
    left = ~on_fork[end, held]
    bucket_motion = float(np.abs(poses[end] - poses[start]).max()) if held.any() else 0.0
    seconds = round((end - start) * contract.AGENT_DT, 3)
    result = {"envs": env.num_envs, "held": int(held.sum()), "seconds": seconds,
              "bucket_motion_max": bucket_motion}
    if held.any():
        lateral = np.abs(frames[end, held, 1] - frames[start, held, 1])
        result.update({
            "drift_median_mm": 1e3 * float(np.median(drift)), "drift_p90_mm": 1e3 * float(np.percentile(drift, 90)),
            "drift_max_mm": 1e3 * float(drift.max()), "moved_over_5mm": int((drift > MOVED_M).sum()),
            "lateral_share_of_drift": float(lateral.sum() / max(drift.sum(), 1e-12)),
            "left_the_fork": int(left.sum()),
        })
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=float, default=30.0, help="Δ [mm] (default 30)")
    parser.add_argument("--envs", type=int, default=64, help="environments, one episode each (default 64)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dr", choices=("nominal", "paper"), default="paper", help="DR profile (default paper)")
    parser.add_argument("--policy", type=Path, default=None, help="policy file; default: the scripted scoop")
    parser.add_argument("--freeze-step", type=int, default=60,
                        help="agent step from which the action is zero (default 60)")
    parser.add_argument("--min-lift", type=float, default=0.1,
                        help="bucket height at the freeze for a rock to count as held [m] (default 0.1)")
    parser.add_argument("--json", type=Path, default=None, help="also write the result here")
    args = parser.parse_args(argv)
    if not 0 < args.freeze_step < contract.EPISODE_STEPS - 10:
        parser.error(f"--freeze-step must lie in 1..{contract.EPISODE_STEPS - 11}")
    env = ExcavationVecEnv(EnvConfig(resolution_mm=args.resolution, num_envs=args.envs, dr_profile=args.dr,
                                     seed=args.seed))
    if args.policy is None:
        script = ScriptedScoop(args.envs, env.bucket)
        script.reset()
        controller, name = script.act, "scripted scoop"
    else:
        from prpd_core.rl.policy_file import load_policy

        policy = load_policy(args.policy)
        if policy.obs_history > 1:
            parser.error(f"{args.policy} takes {policy.obs_history} stacked observations; this bench feeds one")
        policy.reset()
        controller, name = policy.act_batch, str(args.policy)
    result = {"controller": name, "resolution_mm": args.resolution, "dr": args.dr, "seed": args.seed,
              "freeze_step": args.freeze_step, **measure(env, controller, args.freeze_step, args.min_lift)}
    env.close()
    emit_json(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
