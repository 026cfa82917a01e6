"""Benchmark (not a test): Newton and pybullet side by side at each Δ, and the camera renderer's frame time.

Physics: wall time per agent step (0.1 s simulated) of the scripted scoop with the paper's DR
(``prpd_core.sim.bench.bench_pair``), per sample (ms per env-step) at 1 and 16 environments, both engines
in one run on the same machine. A pair
whose first step predicts more than ``--budget-s`` is skipped and says so. Render: ms per frame of a
generated scene at each Δ at 640x480 and 320x240 (the first frame of a scene builds its bodies; later
frames of the same scene only move them, as in a running episode).

    .venv/bin/python bench/backends.py                      # Δ 70,50,30,20,10; 1 and 16 envs
    .venv/bin/python bench/backends.py --resolutions 50,30 --envs 1,16 --json bench_backends.json
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from prpd_core.render import PRESETS, CameraConfig, CameraRenderer, RenderConfig, SceneState  # noqa: E402
from prpd_core.sim.bench import bench_pair  # noqa: E402
from prpd_core.sim.randomization import sample_episode  # noqa: E402
from prpd_core.sim.scene import generate_scene  # noqa: E402

BACKENDS = ("newton", "pybullet")


def _numbers(text: str, kind=float) -> list:
    return [kind(v) for v in text.split(",") if v.strip()]


def physics_rows(resolutions: list[float], envs: list[int], steps: int, budget_s: float) -> list[dict]:
    """One row per (Δ, envs) with each backend's ms/sample (NaN + note where skipped)."""
    rows = []
    for n in envs:
        for res in resolutions:
            row: dict = {"resolution_mm": res, "num_envs": n}
            for backend in BACKENDS:
                r = bench_pair(res, n, steps, backend, "cpu", budget_s)
                row[backend] = r.as_dict()
                print(f"Δ={res:g} envs={n} {backend}: {r.ms_per_sample:.1f} ms/sample {r.skipped}", flush=True)
            rows.append(row)
    return rows


def render_rows(resolutions: list[float], frames: int) -> list[dict]:
    """ms per frame at both image sizes, first frame (build) and steady state, for a scene at each Δ."""
    rows = []
    for preset in ("d435_640", "d435_320"):
        with CameraRenderer(RenderConfig(camera=CameraConfig(intrinsics=PRESETS[preset]))) as renderer:
            for res in resolutions:
                rng = np.random.default_rng(0)
                state = SceneState.from_scene(generate_scene(res, sample_episode("paper", rng), rng))
                t0 = time.perf_counter()
                renderer.render(state)
                first = time.perf_counter() - t0
                t0 = time.perf_counter()
                for i in range(frames):
                    moved = np.asarray(state.rock_position) + np.array([0.0, 0.0, 0.001 * i])
                    renderer.render(SceneState(**{**state.__dict__, "rock_position": moved}))
                steady = (time.perf_counter() - t0) / frames
                rows.append({"preset": preset, "resolution_mm": res, "bodies": len(state.soil_positions)
                             + len(state.rock_cube_offsets), "first_frame_ms": first * 1e3,
                             "frame_ms": steady * 1e3})
                print(f"render {preset} Δ={res:g}: {steady * 1e3:.0f} ms/frame (first {first * 1e3:.0f})",
                      flush=True)
    return rows


def markdown(physics: list[dict], render: list[dict]) -> str:
    """The two tables for docs/backends.md."""
    lines = ["| Δ [mm] | envs | particles/env | Newton ms/sample | pybullet ms/sample | pybullet ÷ Newton |",
             "|---|---|---|---|---|---|"]
    for row in physics:
        nw, pb = row["newton"], row["pybullet"]
        cell = {k: (f"{v['ms_per_sample']:.1f}" if np.isfinite(v["ms_per_sample"]) else "skipped (budget)")
                for k, v in (("newton", nw), ("pybullet", pb))}
        ratio = pb["ms_per_sample"] / nw["ms_per_sample"]
        lines.append(f"| {row['resolution_mm']:g} | {row['num_envs']} | {nw['particles_per_env']:.0f} | "
                     f"{cell['newton']} | {cell['pybullet']} | {ratio:.2f} |" if np.isfinite(ratio) else
                     f"| {row['resolution_mm']:g} | {row['num_envs']} | {nw['particles_per_env']:.0f} | "
                     f"{cell['newton']} | {cell['pybullet']} | - |")
    lines += ["", "| image | Δ [mm] | bodies | ms/frame (same scene) | first frame (builds bodies) |",
              "|---|---|---|---|---|"]
    for row in render:
        lines.append(f"| {row['preset']} | {row['resolution_mm']:g} | {row['bodies']} | {row['frame_ms']:.0f} | "
                     f"{row['first_frame_ms']:.0f} |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", type=_numbers, default=[70.0, 50.0, 30.0, 20.0, 10.0])
    parser.add_argument("--envs", type=lambda t: _numbers(t, int), default=[1, 16])
    parser.add_argument("--steps", type=int, default=10, help="timed agent steps per pair (default 10)")
    parser.add_argument("--budget-s", type=float, default=60.0, help="skip a pair predicted to exceed this")
    parser.add_argument("--frames", type=int, default=5, help="timed frames per scene and size")
    parser.add_argument("--skip", choices=("physics", "render"), default=None, help="leave one part out")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    t0 = time.perf_counter()
    physics = [] if args.skip == "physics" else physics_rows(args.resolutions, args.envs, args.steps, args.budget_s)
    render = [] if args.skip == "render" else render_rows(args.resolutions, args.frames)
    table = markdown(physics, render)
    print(f"\n{platform.processor() or platform.machine()}, {time.perf_counter() - t0:.0f} s in all\n\n{table}")
    if args.json:
        args.json.write_text(json.dumps({"physics": physics, "render": render, "steps": args.steps}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
