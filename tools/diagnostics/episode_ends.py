"""Diagnostic study (not a test): how a policy's excavation episodes end, from the simulator's ground truth.

Each episode's last state is sorted into one outcome, in this order: the task's success; the rock on the fork
with the bucket still on the ground (the lever trap of docs/history/prpd_cpu_runs.md: the fork curled on the
floor raises the rock, which the reward pays for and the success test does not); the rock on the fork but not
clear of the ground; the rock raised by ``--raised`` or more but not on the fork (levered or pushed up); the
rock lost off the tray; not raised. For each outcome it prints the share of episodes, the mean rise of the rock
and the median final pitch and height of the bucket's lowest point over the ground, so a trapped policy is
told from a slow one; and, over the second half of every episode, the policy's mean action and how often the
bucket target sits on the workspace floor. ``--lift-last N`` replaces the policy's action in each episode's last
N steps by a straight lift (dz = +1, the rest 0): whether the states the policy ends in are one lift away from
success. The run's own config gives the scene (its env section and options, at ``--resolution``);
the policy file is the run's ``policy.npz``, or ``prpd export --run RUN --out FILE`` of a run still training.

    .venv/bin/prpd export --run runs/experiments/headline_d20/prpd/seed0 --out /tmp/seed0.npz
    .venv/bin/python tools/diagnostics/episode_ends.py --run runs/experiments/headline_d20/prpd/seed0 \\
        --policy /tmp/seed0.npz --resolution 70 --episodes 64
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from prpd_core import contract  # noqa: E402
from prpd_core.provenance import versions  # noqa: E402
from prpd_core.rl.config import load_config  # noqa: E402
from prpd_core.rl.history import with_history  # noqa: E402
from prpd_core.rl.policy_file import load_policy  # noqa: E402
from prpd_core.sim import task  # noqa: E402
from prpd_core.sim.env import ExcavationVecEnv  # noqa: E402
from prpd_core.sim.rl_task import env_config  # noqa: E402

OUTCOMES = ("success", "on the fork, bucket on the ground", "on the fork, rock not clear", "raised, not on the fork",
            "lost", "not raised")


def final_states(run: Path, policy_path: Path, resolution: float, episodes: int, dr: str, seed: int,
                 num_envs: int, lift_last: int = 0) -> dict[str, np.ndarray]:
    """Ground truth of every episode's last state (rounds of ``num_envs`` episodes from one seeded env); the
    last ``lift_last`` steps of each are a straight lift instead of the policy's action."""
    cfg = load_config(run / "config.yaml")
    cfg.env.dr_profile = dr
    env = ExcavationVecEnv(env_config(cfg.env, resolution, num_envs, seed))
    policy = load_policy(policy_path, expected_layout=contract.LAYOUT)
    steps = env.max_episode_length
    env.max_episode_length = steps + 1  # no reset at the last step: its state stays readable
    acting = with_history(env, policy.obs_history)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("success", "in_bucket", "rock_clear", "bucket_clear",
                                                          "rise", "pitch", "bucket_over_ground", "lost",
                                                          "late_action", "late_at_floor")}
    lift = np.zeros((num_envs, env.num_actions), dtype=np.float32)
    lift[:, 2] = 1.0
    try:
        for _ in range(-(-episodes // num_envs)):
            obs = acting.reset()
            start_z = env.ground_truth()["rock_pos"][:, 2].copy()
            policy.reset()
            for step in range(steps):
                action = policy.act_batch(obs.cpu().numpy())
                if step >= steps // 2:
                    parts["late_action"].append(np.clip(action, -1.0, 1.0))
                    parts["late_at_floor"].append(env.bucket_target[:, 2] <= contract.WORKSPACE.low[2] + 1e-4)
                obs, _, _, _ = acting.step(torch.from_numpy(lift if step >= steps - lift_last else action))
            truth = env.ground_truth()
            rock, pose = truth["rock_pos"], truth["bucket_pose"]
            rock_clear, bucket_clear = task.clearances(rock, pose, env.scenes, env.bucket)
            parts["success"].append(task.success(rock, truth["rock_in_bucket"], pose, env.scenes, env.bucket))
            parts["in_bucket"].append(truth["rock_in_bucket"])
            parts["rock_clear"].append(rock_clear)
            parts["bucket_clear"].append(bucket_clear)
            parts["rise"].append(rock[:, 2] - start_z)
            parts["pitch"].append(pose[:, 3])
            parts["bucket_over_ground"].append(task.bucket_lowest_z(pose, env.bucket) - truth["ground_height"])
            parts["lost"].append(rock[:, 2] < np.array([s.floor_z for s in env.scenes]) - task.LOST_DEPTH)
    finally:
        env.close()
    late = {k: np.stack(parts.pop(k)) for k in ("late_action", "late_at_floor")}
    out = {k: np.concatenate(v)[:episodes] for k, v in parts.items()}
    out["late_mean_action"] = late["late_action"].reshape(-1, env.num_actions).mean(axis=0)
    out["late_at_floor_share"] = np.asarray(late["late_at_floor"].mean())
    return out


def outcome_of(s: dict[str, np.ndarray], raised: float) -> np.ndarray:
    """Each episode's index into ``OUTCOMES``."""
    on = s["in_bucket"]
    choices = [s["success"], on & ~s["bucket_clear"], on & ~s["rock_clear"], ~on & (s["rise"] >= raised), s["lost"]]
    return np.select(choices, np.arange(len(choices)), default=len(choices))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", type=Path, required=True, help="run folder (its config.yaml gives the scene)")
    p.add_argument("--policy", type=Path, default=None, help="policy file (default: RUN/policy.npz)")
    p.add_argument("--resolution", type=float, default=70.0)
    p.add_argument("--episodes", type=int, default=64)
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--dr", default="paper")
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--raised", type=float, default=0.02, help="rise [m] that counts as raised (default 0.02)")
    p.add_argument("--lift-last", type=int, default=0, metavar="N",
                   help="replace the last N actions of each episode by a straight lift (default 0: the policy's)")
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args()
    policy = args.policy or args.run / "policy.npz"
    states = final_states(args.run, policy, args.resolution, args.episodes, args.dr, args.seed,
                          min(args.num_envs, args.episodes), args.lift_last)
    which = outcome_of(states, args.raised)
    rows = []
    print(f"{policy} at Δ{args.resolution:g}, dr {args.dr}, {len(which)} episodes, seed {args.seed}"
          + (f", a straight lift in the last {args.lift_last} steps" if args.lift_last else ""))
    print(f"{'outcome':36s} {'share':>6s} {'rise [mm]':>10s} {'pitch [rad]':>12s} {'bucket over ground [mm]':>24s}")
    for i, name in enumerate(OUTCOMES):
        mask = which == i
        if not mask.any():
            continue
        row = {"outcome": name, "episodes": int(mask.sum()), "share": float(mask.mean()),
               "mean_rise_mm": float(1000 * states["rise"][mask].mean()),
               "median_pitch_rad": float(np.median(states["pitch"][mask])),
               "median_bucket_over_ground_mm": float(1000 * np.median(states["bucket_over_ground"][mask]))}
        rows.append(row)
        print(f"{name:36s} {row['share']:6.2f} {row['mean_rise_mm']:10.1f} {row['median_pitch_rad']:12.2f} "
              f"{row['median_bucket_over_ground_mm']:24.1f}")
    action, floor = states["late_mean_action"], float(states["late_at_floor_share"])
    print(f"second half of the episodes: mean action [dx dy dz dpitch] {[round(float(a), 2) for a in action]}, "
          f"bucket target on the workspace floor in {100 * floor:.0f} % of the steps")
    if args.json:
        record = {"policy": str(policy), "run": str(args.run), "resolution": args.resolution, "dr": args.dr,
                  "seed": args.seed, "lift_last": args.lift_last, "rows": rows,
                  "late_mean_action": action.tolist(), "late_at_floor_share": floor, "versions": versions()}
        args.json.write_text(json.dumps(record, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
