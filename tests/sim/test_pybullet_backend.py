"""The pybullet backend: real short physics runs at two Δ, the bucket passing through soil, touching the rock,
the Newton-style torque limit, worker processes."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
import torch

from prpd_core.contract import ACTION_MAX, NUM_ACTIONS, NUM_OBS, WORKSPACE
from prpd_core.sim.checks import sweep_check
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv
from prpd_core.sim.pybullet_backend import PybulletBackend
from prpd_core.sim.randomization import sample_episode
from prpd_core.sim.scene import generate_scene
from prpd_core.sim.scripted import ScriptedScoop


def _env(**kw) -> ExcavationVecEnv:
    base = {"resolution_mm": 50.0, "num_envs": 2, "dr_profile": "paper", "backend": "pybullet", "seed": 0}
    return ExcavationVecEnv(EnvConfig(**{**base, **kw}))


@pytest.mark.parametrize("res", [50.0, 30.0])
def test_short_physics_run_is_finite_and_follows_the_layout(res):
    env = _env(resolution_mm=res)
    try:
        start = env.ground_truth()
        counts = np.bincount(env.backend.particle_world, minlength=2)
        assert list(counts) == [len(s.soil_positions) for s in env.scenes]
        for _ in range(4):
            obs, rew, dones, _ = env.step(torch.ones(2, NUM_ACTIONS))
        truth = env.ground_truth()
        assert obs.shape == (2, NUM_OBS) and torch.isfinite(obs).all() and not dones.any()
        expected = WORKSPACE.clamp((start["bucket_target"] + 4 * ACTION_MAX).astype(np.float32))
        assert np.allclose(truth["bucket_target"], expected, atol=1e-5)  # nothing in the way: no hold-back
        rise = truth["rock_pos"][:, 2] - start["rock_pos"][:, 2]
        assert np.allclose(rew.numpy(), np.maximum(rise, 0.0), atol=1e-6)  # the rock's rise, floored at 0
        # The constraint-driven body follows the commanded pose closely.
        assert np.abs(env.backend.bucket_actual() - truth["bucket_pose"]).max() < 2e-3
        soil = env.backend.soil_positions()
        assert np.isfinite(soil).all() and len(soil) == counts.sum()
    finally:
        env.close()


def test_bucket_passes_through_the_soil():
    env = _env(resolution_mm=50.0, dr_profile="nominal")
    try:
        results = sweep_check(env)
    finally:
        env.close()
    failed = [f"{r.name}: {r.value:.3f} {r.unit}" for r in results if not r.passed]
    assert results and not failed, failed


def test_bucket_touches_the_rock_and_scoops_it():
    env = _env(resolution_mm=50.0, num_envs=1, dr_profile="nominal", seed=1)
    policy = ScriptedScoop(1)
    try:
        obs = env.get_observations().numpy()
        ground = env.scenes[0].ground_z
        start_z = env.ground_truth()["rock_pos"][0, 2]
        lifted = 0.0
        for _ in range(60):
            obs, _, _, _ = env.step(policy.act(obs))
            obs = obs.numpy()
            lifted = max(lifted, env.ground_truth()["rock_pos"][0, 2] - start_z)
        truth = env.ground_truth()
    finally:
        env.close()
    assert lifted > 0.1  # the bucket carried the rock up: it collides with the rock
    assert truth["rock_in_bucket"][0] and truth["rock_pos"][0, 2] - env.scenes[0].rock_half_height > ground


def _lift(backend: PybulletBackend, scenes, steps: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Slide the tines under each rock and raise them; returns (final bucket pose, final target)."""
    backend.build(scenes)
    rock = backend.rock_pose()[0]
    pose = backend.bucket_pose.astype(np.float64).copy()
    legs = [(rock[:, 0] - 0.17, 0.05), (rock[:, 0] - 0.17, -0.045), (rock[:, 0] - 0.06, -0.045),
            (rock[:, 0] - 0.06, 0.15)]
    target = pose.copy()
    for x, z in legs:
        goal = pose.copy()
        goal[:, 0], goal[:, 1], goal[:, 2] = x, rock[:, 1], z
        for _ in range(steps):
            target = target + np.clip(goal - target, -ACTION_MAX, ACTION_MAX)
            backend.step(target.astype(np.float32), 0.1)
            target = backend.bucket_pose.astype(np.float64)  # as the env does: the held-back pose
    return backend.bucket_pose.copy(), goal


def test_torque_limit_holds_the_bucket_back_under_a_heavy_rock():
    rng = np.random.default_rng(5)
    scene = generate_scene(50.0, sample_episode("nominal", rng), rng)
    heavy = dataclasses.replace(scene, rock_mass=scene.rock_mass * 20, rock_inertia=scene.rock_inertia * 20)
    backend = PybulletBackend(resolution_mm=50.0, workers=1)
    try:
        pose, goal = _lift(backend, [scene, heavy])
        rock_z = backend.rock_pose()[0][:, 2]
        load = backend.bucket_load()
    finally:
        backend.close()
    assert abs(pose[0, 2] - goal[0, 2]) < 1e-4 and rock_z[0] > 0.1  # 1 kg: lifted to the goal
    assert pose[1, 2] < goal[1, 2] - 0.05 and rock_z[1] < 0.05  # 20 kg > 30 N: the arm stalls
    assert load[1, 2] < -backend.settings.bucket_load_limit


def test_workers_are_one_client_per_env_in_separate_processes_and_exit_on_close():
    env = _env(resolution_mm=70.0, num_envs=3)
    pids = env.backend.worker_pids
    assert len(pids) == min(3, env.backend.max_workers) and os.getpid() not in pids
    env.close()
    assert env.backend.worker_pids == []
    for pid in pids:
        with pytest.raises(OSError):
            os.kill(pid, 0)  # reaped: the process no longer exists


def test_same_seed_same_trajectory():
    runs = []
    for _ in range(2):
        env = _env(resolution_mm=50.0, seed=42)
        rng = np.random.default_rng(7)
        trace = [env.get_observations().clone()]
        for _ in range(8):
            trace.append(env.step(rng.uniform(-1, 1, (2, NUM_ACTIONS)))[0].clone())
        env.close()
        runs.append(torch.stack(trace))
    assert torch.equal(runs[0], runs[1])
