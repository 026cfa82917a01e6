"""Same policy, same Δ and DR profile: success through the nodes (both chains) vs the batched env.

    .venv/bin/python bench/ros_equivalence.py --policy builtin:scripted --resolution 50 --dr-profile paper \
        --episodes 40 --out runs/ros/equivalence

Direct: ``prpd_core.rl.evaluate.run_episodes`` on ``ExcavationVecEnv`` (num_envs 16), the evaluation
``prpd eval`` runs. Through the nodes: ``prpd_core.ros.trial_runner.run_eval`` (lockstep), chains
``processed`` and ``hardware``. Writes ``equivalence.json`` with the three rates and their Wilson 95 %
intervals; exit code 1 when a chain differs from the batched env by more than ``--tolerance`` points.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch


def direct_success(policy: str, resolution: float, episodes: int, dr: str, seed: int, num_envs: int) -> dict:
    from prpd_core.rl.evaluate import run_episodes, wilson_interval
    from prpd_core.ros import policies
    from prpd_core.sim.env import EnvConfig, ExcavationVecEnv

    env = ExcavationVecEnv(EnvConfig(resolution_mm=resolution, num_envs=num_envs, dr_profile=dr, seed=seed))
    if policy == "builtin:scripted":
        from prpd_core.sim.scripted import ScriptedScoop

        script = ScriptedScoop(num_envs)
        act, reset = (lambda obs: torch.as_tensor(script.act(obs.cpu().numpy()), dtype=torch.float32)), script.reset
    elif policy.startswith("builtin:"):
        pols = [policies.load(policy) for _ in range(num_envs)]

        def act(obs):
            return torch.as_tensor(np.stack([p.act(o) for p, o in zip(pols, obs.cpu().numpy(), strict=True)]))

        def reset():
            for p in pols:
                p.reset()
    else:
        from prpd_core.rl.policy_file import load_policy

        lp = load_policy(policy)
        act = lambda obs: torch.as_tensor(lp.act_batch(obs.cpu().numpy()), dtype=torch.float32)  # noqa: E731

        reset = lp.reset  # a fresh recurrent state per round

    t0 = time.monotonic()
    succ, n = run_episodes(env, act, episodes, reset)
    env.close()
    lo, hi = wilson_interval(succ, n)
    return {"successes": succ, "episodes": n, "rate": succ / n, "wilson95": [lo, hi], "wall_s": time.monotonic() - t0}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="builtin:scripted")
    ap.add_argument("--resolution", type=float, default=50.0)
    ap.add_argument("--dr-profile", default="paper")
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--chains", default="processed,hardware")
    ap.add_argument("--tolerance", type=float, default=5.0, help="points")
    ap.add_argument("--out", default="runs/ros/equivalence")
    args = ap.parse_args()

    from prpd_core.rl.evaluate import wilson_interval
    from prpd_core.ros.trial_runner import run_eval

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {"policy": args.policy, "resolution_mm": args.resolution, "dr_profile": args.dr_profile,
              "episodes": args.episodes, "tolerance_points": args.tolerance}
    result["batched"] = direct_success(args.policy, args.resolution, max(args.episodes, args.num_envs),
                                       args.dr_profile, args.seed + 1000, args.num_envs)
    print(f"batched env: {result['batched']}", flush=True)
    (out / "equivalence.json").write_text(json.dumps(result, indent=2))
    ok = True
    for chain in args.chains.split(","):
        t0 = time.monotonic()
        s = run_eval(args.policy, args.resolution, args.episodes, out / f"bags_{chain}", chain=chain,
                     dr_profile=args.dr_profile, seed=args.seed)
        lo, hi = wilson_interval(s["successes"], s["completed"])
        rate = s["successes"] / max(1, s["completed"])
        diff = 100 * (rate - result["batched"]["rate"])
        result[chain] = {"successes": s["successes"], "episodes": s["completed"], "rate": rate,
                         "wilson95": [lo, hi], "diff_points": diff, "wall_s": time.monotonic() - t0}
        ok &= abs(diff) <= args.tolerance and s["completed"] == args.episodes
        print(f"{chain}: {result[chain]}", flush=True)
        (out / "equivalence.json").write_text(json.dumps(result, indent=2))
    result["within_tolerance"] = ok
    (out / "equivalence.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
