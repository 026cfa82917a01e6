"""Diagnostic probe (not a test): the smallest reproduction of held-rock creep, a rock alone on a still fork.

No soil, no policy: each environment's rock (one DR draw of shape, mass and friction) is placed resting on
the tines of a bucket that never moves, 50 mm from the back plate, with the fork level or curled back
(``--pitches``). Half of the environments have the DR's horizontal external force, half have none. The
rock's centre is tracked in the bucket frame from 1 s to the end; with static friction (μ 0.8-1.2) and no
tangential load it would not move. ``bench/held_rock_creep.py`` measures the same drift under a policy;
docs/decisions.md ("Known limitation") records both. ``--solver KEY=VALUE`` changes a ``SolverSettings`` field.

    .venv/bin/python tools/diagnostics/rock_on_still_fork.py
    .venv/bin/python tools/diagnostics/rock_on_still_fork.py --solver iterations=32 --seconds 20
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))  # report.py, shared with the benchmarks

from report import emit_json  # noqa: E402

from prpd_core.contract import AGENT_DT  # noqa: E402
from prpd_core.geometry import rot_y  # noqa: E402
from prpd_core.sim.newton_backend import NewtonBackend, settings_for  # noqa: E402
from prpd_core.sim.randomization import sample_episode  # noqa: E402
from prpd_core.sim.scene import BucketGeometry, Scene, generate_scene  # noqa: E402
from prpd_core.sim.task import to_bucket_frame  # noqa: E402

FORK_POSE = np.array([0.0, 0.0, 0.15])
"""Where the fork's root stands in the tray frame [m]: high above the soil's place."""
SETTLE_S = 1.0


def rock_on_fork(scene: Scene, pitch: float, fork: BucketGeometry, along: float = 0.05) -> Scene:
    """``scene`` without soil, its rock resting (1 mm gap) on the tines ``along`` m from the root."""
    height = -scene.rock_cube_offsets[:, 2].min() + scene.resolution / 2 + fork.tine_thickness / 2 + 0.001
    rock = FORK_POSE + rot_y(pitch) @ np.array([along, 0.0, height])  # bucket frame -> tray frame
    return dataclasses.replace(scene, soil_positions=np.zeros((0, 3)), rock_position=rock,
                               bucket_start=np.array([*FORK_POSE, pitch]))


def _solver_overrides(pairs: list[str]) -> dict:
    defaults = dataclasses.asdict(settings_for(30.0))
    out = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        if key not in defaults or not value:
            raise SystemExit(f"--solver {pair!r}: expected KEY=VALUE with KEY one of {', '.join(defaults)}")
        out[key] = type(defaults[key])(value)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=float, default=30.0, help="Δ [mm] (default 30)")
    parser.add_argument("--pitches", type=float, nargs="+", default=[0.0, -0.4, -0.8],
                        help="fork pitches [rad]; negative curls the tines up (default 0 -0.4 -0.8)")
    parser.add_argument("--per-pitch", type=int, default=8, help="environments per pitch (default 8)")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time (default 10)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--solver", nargs="*", default=[], metavar="KEY=VALUE", help="SolverSettings overrides")
    parser.add_argument("--json", type=Path, default=None, help="also write the result here")
    args = parser.parse_args(argv)
    if args.seconds <= SETTLE_S + AGENT_DT:
        parser.error(f"--seconds must exceed {SETTLE_S + AGENT_DT}")
    rng = np.random.default_rng(args.seed)
    fork = BucketGeometry()
    scenes, pitches, forces = [], [], []
    for pitch in args.pitches:
        for k in range(args.per_pitch):
            params = sample_episode("paper", rng)
            if k % 2 == 0:
                params = dataclasses.replace(params, rock_external_force=np.zeros(3))
            scenes.append(rock_on_fork(generate_scene(args.resolution, params, rng), pitch, fork))
            pitches.append(pitch)
            forces.append(float(np.linalg.norm(params.rock_external_force)))
    settings = dataclasses.replace(settings_for(args.resolution), **_solver_overrides(args.solver))
    backend = NewtonBackend(settings=settings, bucket=fork)
    backend.build(scenes)
    still = np.array([s.bucket_start for s in scenes], dtype=np.float32)
    steps, settle = round(args.seconds / AGENT_DT), round(SETTLE_S / AGENT_DT)
    start = None
    for step in range(steps):
        backend.step(still, AGENT_DT)
        if step == settle - 1:
            start = to_bucket_frame(backend.rock_pose()[0], backend.bucket_pose)
    end = to_bucket_frame(backend.rock_pose()[0], backend.bucket_pose)
    drift_mm = 1e3 * np.linalg.norm(end - start, axis=1)
    pitches, forces = np.array(pitches), np.array(forces)
    rows = []
    for pitch in args.pitches:
        for pushed in (False, True):
            sel = (pitches == pitch) & ((forces > 0) == pushed)
            if sel.any():
                rows.append({"pitch": pitch, "external_force": pushed, "envs": int(sel.sum()),
                             "drift_median_mm": float(np.median(drift_mm[sel])),
                             "drift_max_mm": float(drift_mm[sel].max()),
                             "moved_over_5mm": int((drift_mm[sel] > 5.0).sum())})
    result = {"resolution_mm": args.resolution, "seconds_tracked": round(args.seconds - SETTLE_S, 3),
              "solver": dataclasses.asdict(settings), "envs": len(scenes),
              "drift_median_mm": float(np.median(drift_mm)), "drift_max_mm": float(drift_mm.max()),
              "moved_over_5mm": int((drift_mm > 5.0).sum()), "by_case": rows}
    emit_json(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
