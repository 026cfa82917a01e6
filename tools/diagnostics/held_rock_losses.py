"""Diagnostic probe (not a test): how a policy loses rocks it had already lifted clear of the ground.

One episode per environment (the first round of ``prpd eval --seed S --num-envs N``). A rock counts as
held at a step when the task's success test passes there (on the fork, lifted clear, bucket off the
ground); a loss is an episode that was held at some step and not at its end. For every loss the script
reports, over the last held step and the 4 steps after it: the rock's roll and pitch change (world
frame), its sideways (y) travel across the fork, and the soil grains touching it (particle centre within
Δ/2 + 3 mm of one of its cubes). A rock that tips over the fork's side rolls by tens of degrees; one that
slides keeps its roll; grains touching would point at the soil rather than the fork. It also prints
the seat (bucket-frame y when first held) of kept and lost rocks. docs/prpd.md records what it measured.

    .venv/bin/python tools/diagnostics/held_rock_losses.py --policy runs/v5/finetune/policy.npz --seed 12345
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))  # report.py, shared with the benchmarks

from report import emit_json  # noqa: E402

from prpd_core import contract  # noqa: E402
from prpd_core.rl.history import with_history  # noqa: E402
from prpd_core.rl.policy_file import load_policy  # noqa: E402
from prpd_core.sim import task  # noqa: E402
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv  # noqa: E402

TOUCH_GAP = 0.003
"""A grain touches the rock when its centre is within Δ/2 + this of one of the rock's cubes [m]."""
WINDOW = 5
"""Steps from the last held one over which a loss is described."""
ROLLED_DEG = 30.0
"""A loss whose roll changed by more than this over the window counts as tipping over the side."""


def grains_touching(soil: np.ndarray, world: np.ndarray, rock_pos: np.ndarray, rot: Rotation,
                    scenes: list, resolution: float) -> np.ndarray:
    """Per environment, the soil grains touching the rock (``soil`` in each tray frame)."""
    out = np.zeros(len(scenes), dtype=int)
    for i, scene in enumerate(scenes):
        local = rot[i].inv().apply(soil[world == i] - rock_pos[i])
        gap = np.maximum(np.abs(local[:, None, :] - scene.rock_cube_offsets[None]) - resolution / 2, 0.0)
        out[i] = int((np.linalg.norm(gap, axis=2).min(axis=1) < resolution / 2 + TOUCH_GAP).sum())
    return out


def record(policy_path: Path, resolution: float, envs: int, seed: int) -> dict[str, np.ndarray]:
    """Run one episode per environment; per-step arrays (steps, envs, ...) of what the report needs."""
    policy = load_policy(policy_path)
    env = with_history(ExcavationVecEnv(EnvConfig(resolution_mm=resolution, num_envs=envs, dr_profile="paper",
                                                  seed=seed)), policy.obs_history)
    obs = env.reset().numpy()
    policy.reset()
    backend, scenes = env.backend, env.scenes
    rows: dict[str, list] = {"held": [], "frame": [], "euler": [], "touch": []}
    for _ in range(contract.EPISODE_STEPS - 1):  # the last step ends the episode and resets the scenes
        obs = env.step(policy.act_batch(obs))[0].numpy()
        truth = env.ground_truth()
        rot = Rotation.from_quat(truth["rock_quat"])
        rows["held"].append(task.success(truth["rock_pos"], truth["rock_in_bucket"], truth["bucket_pose"],
                                         scenes, env.bucket))
        rows["frame"].append(task.to_bucket_frame(truth["rock_pos"], truth["bucket_pose"]))
        rows["euler"].append(rot.as_euler("xyz", degrees=True))
        rows["touch"].append(grains_touching(backend.soil_positions(), backend.particle_world, truth["rock_pos"],
                                             rot, scenes, resolution * 1e-3))
    env.close()
    return {k: np.array(v) for k, v in rows.items()}


def _angle_change(a: np.ndarray) -> float:
    """Largest change of an angle track [deg] from its first value, unwrapped."""
    unwrapped = np.degrees(np.unwrap(np.radians(a)))
    return float(np.abs(unwrapped - unwrapped[0]).max())


def summarise(rows: dict[str, np.ndarray]) -> dict:
    held = rows["held"]
    ever, at_end = held.any(axis=0), held[-1]
    lost = np.flatnonzero(ever & ~at_end)
    first = {i: int(np.flatnonzero(held[:, i])[0]) for i in np.flatnonzero(ever)}
    losses = []
    for i in lost:
        last = int(np.flatnonzero(held[:, i])[-1])
        w = slice(last, min(last + WINDOW, len(held)))
        losses.append({
            "env": int(i), "held_from": first[i], "last_held": last,
            "roll_change_deg": round(_angle_change(rows["euler"][w, i, 0]), 1),
            "pitch_change_deg": round(_angle_change(rows["euler"][w, i, 1]), 1),
            "sideways_mm": round(1e3 * float(rows["frame"][w, i, 1][-1] - rows["frame"][last, i, 1]), 1),
            "grains_touching_max": int(rows["touch"][w, i].max()),
        })
    seat = {i: 1e3 * abs(float(rows["frame"][s, i, 1])) for i, s in first.items()}
    kept = [seat[i] for i in np.flatnonzero(ever & at_end)]
    return {
        "episodes": int(held.shape[1]), "success": int(at_end.sum()), "held_at_some_step": int(ever.sum()),
        "never_held": int((~ever).sum()), "lost_after_held": len(losses),
        "losses_tipping_over_the_side": sum(x["roll_change_deg"] > ROLLED_DEG for x in losses),
        "losses_with_grains_touching": sum(x["grains_touching_max"] > 0 for x in losses),
        "seat_abs_y_median_mm": {"kept": float(np.median(kept)) if kept else None,
                                 "lost": float(np.median([seat[i] for i in lost])) if len(lost) else None},
        "losses": losses,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", type=Path, required=True, help="policy file")
    parser.add_argument("--resolution", type=float, default=30.0, help="Δ [mm] (default 30)")
    parser.add_argument("--envs", type=int, default=64, help="environments, one episode each (default 64)")
    parser.add_argument("--seed", type=int, default=12345, help="scene seed (default 12345, as the issue's eval)")
    parser.add_argument("--json", type=Path, default=None, help="also write the result here")
    args = parser.parse_args(argv)
    result = {"policy": str(args.policy), "resolution_mm": args.resolution, "seed": args.seed,
              **summarise(record(args.policy, args.resolution, args.envs, args.seed))}
    emit_json(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
