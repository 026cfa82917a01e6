"""The env sharded over worker processes: same physics as in-process shards, determinism, dead workers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from prpd_core.contract import NUM_ACTIONS, NUM_OBS
from prpd_core.errors import PrpdError
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv
from prpd_core.sim.sharded import ShardedVecEnv, make_excavation_env, resolve_workers, worker_seeds

REPO = Path(__file__).resolve().parents[2]
CONFIG = EnvConfig(resolution_mm=70.0, num_envs=5, dr_profile="paper", seed=7, episode_steps=4)


def _actions(steps: int, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    return [rng.uniform(-1.0, 1.0, (n, NUM_ACTIONS)) for _ in range(steps)]


def _rollout(env, actions: list[np.ndarray]) -> list[tuple]:
    out = []
    for a in actions:
        obs, rew, dones, extras = env.step(torch.as_tensor(a))
        out.append((obs.numpy().copy(), rew.numpy().copy(), dones.numpy().copy(), extras["success"].numpy().copy(),
                    extras.get("final_observation", obs).numpy().copy()))
    return out


def test_each_worker_steps_the_same_physics_as_an_in_process_env_with_its_seed() -> None:
    actions = _actions(6, CONFIG.num_envs)  # crosses one episode end (4 steps) and its auto-reset
    sharded = ShardedVecEnv(CONFIG, 2)
    try:
        assert sharded.describe()["envs_per_worker"] == [3, 2]
        with pytest.raises(PrpdError, match="shape"):  # bad input is refused in the calling process
            sharded.step(np.zeros((CONFIG.num_envs + 1, NUM_ACTIONS)))
        bad = np.zeros((CONFIG.num_envs, NUM_ACTIONS))
        bad[4, 2] = np.nan
        with pytest.raises(PrpdError, match="environment 4"):
            sharded.step(bad)
        got = _rollout(sharded, actions)
        truth = sharded.ground_truth()
        assert truth["rock_pos"].shape == (CONFIG.num_envs, 3) and truth["step"] == 2  # reset after step 4
    finally:
        sharded.close()
    rows = [slice(0, 3), slice(3, 5)]
    for rows_k, seed, n in zip(rows, worker_seeds(CONFIG.seed, 2), (3, 2), strict=True):
        alone = ExcavationVecEnv(EnvConfig(**{**CONFIG.__dict__, "num_envs": n, "seed": seed}))
        want = _rollout(alone, [a[rows_k] for a in actions])
        alone.close()
        for step_got, step_want in zip(got, want, strict=True):
            for g, w in zip(step_got, step_want, strict=True):
                assert np.array_equal(g[rows_k], w)
    assert got[3][2].all() and not got[2][2].any()  # the episode ended at step 4 in every worker
    assert got[0][0].shape == (CONFIG.num_envs, NUM_OBS)
    assert not np.array_equal(got[0][0][0], got[0][0][3])  # the workers draw different scenes


def test_same_seed_and_workers_give_the_same_run() -> None:
    actions = _actions(5, CONFIG.num_envs)
    runs = []
    for _ in range(2):
        env = ShardedVecEnv(CONFIG, 2)
        runs.append(_rollout(env, actions))
        env.close()
    for step_a, step_b in zip(runs[0], runs[1], strict=True):
        assert all(np.array_equal(a, b) for a, b in zip(step_a, step_b, strict=True))


def test_reseed_restarts_each_workers_stream_as_an_in_process_env_reseeded_with_its_seed() -> None:
    actions = _actions(3, CONFIG.num_envs)
    sharded = ShardedVecEnv(CONFIG, 2)
    try:
        sharded.reseed(11)
        first = sharded.reset().numpy().copy(), _rollout(sharded, actions)
        moved_on = sharded.reset().numpy().copy()
        sharded.reseed(11)
        again = sharded.reset().numpy().copy(), _rollout(sharded, actions)
    finally:
        sharded.close()
    assert not np.array_equal(first[0], moved_on)  # without a reseed the next reset draws new scenes
    assert np.array_equal(first[0], again[0])
    for step_a, step_b in zip(first[1], again[1], strict=True):
        assert all(np.array_equal(a, b) for a, b in zip(step_a, step_b, strict=True))
    for rows, seed, n in zip((slice(0, 3), slice(3, 5)), worker_seeds(11, 2), (3, 2), strict=True):
        alone = ExcavationVecEnv(EnvConfig(**{**CONFIG.__dict__, "num_envs": n}))
        alone.reseed(seed)
        assert np.array_equal(first[0][rows], alone.reset().numpy())
        alone.close()

def test_a_killed_worker_stops_the_env_with_one_line_naming_it() -> None:
    env = ShardedVecEnv(CONFIG, 2)
    env.step(np.zeros((CONFIG.num_envs, NUM_ACTIONS)))
    victim = env._procs[1]
    os.kill(victim.pid, signal.SIGKILL)
    victim.join(timeout=10)
    with pytest.raises(PrpdError, match=r"env worker 1 \(pid \d+\) was killed by signal 9 during step") as err:
        env.step(np.zeros((CONFIG.num_envs, NUM_ACTIONS)))
    assert "\n" not in str(err.value) and "--resume" in str(err.value)
    assert not any(p.is_alive() for p in env._procs)  # the other worker was stopped too
    with pytest.raises(PrpdError, match="closed"):
        env.reset()


def test_worker_counts_are_checked() -> None:
    with pytest.raises(PrpdError, match="workers must be"):
        ShardedVecEnv(CONFIG, CONFIG.num_envs + 1)
    with pytest.raises(PrpdError, match="workers must be"):
        resolve_workers(-1, 4)
    assert resolve_workers(8, 3) == 3 and isinstance(make_excavation_env(CONFIG, 1), ExcavationVecEnv)


def test_a_worker_on_sources_other_than_its_parents_refuses_to_start(monkeypatch: pytest.MonkeyPatch) -> None:
    """As after an edit of the tree under a running run: the parent loaded other code than a new worker does."""
    from prpd_core import source_identity

    monkeypatch.setattr(source_identity, "IMPORTED", "0" * 64)
    with pytest.raises(PrpdError, match=r"env worker \d failed during start: the prpd_core sources changed since "
                                        r"the run started.*\(parent 000000000000, this worker [0-9a-f]{12}\)"):
        ShardedVecEnv(EnvConfig(resolution_mm=70, num_envs=2, dr_profile="nominal"), workers=2)


@pytest.mark.timeout(600)
def test_training_stops_on_a_dead_worker_and_resumes_from_its_checkpoint(tmp_path: Path) -> None:
    cfg = {"seed": 0, "env": {"task": "excavation", "num_envs": 4, "dr_profile": "nominal", "workers": 2},
           "schedule": {"mode": "fixed", "fixed_resolution": 70, "ladder": [70], "max_iterations": 100000},
           "ppo": {"num_steps": 8, "num_epochs": 1, "num_mini_batches": 1},
           "policy": {"hidden": [16]}, "transfer": {"q_hidden": [16]},
           "log": {"checkpoint_interval": 1, "tensorboard": False, "progress": False}}
    (tmp_path / "run.yaml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "prpd_core.cli", "train", "--config", str(tmp_path / "run.yaml"), "--out", str(out)]
    proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not (out / "checkpoint.pt").exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.5)
    assert (out / "checkpoint.pt").exists(), proc.stderr.read() if proc.poll() is not None else "no checkpoint"
    workers = _spawned_children(proc.pid)
    assert len(workers) == 2
    os.kill(workers[0], signal.SIGKILL)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 2
    error_lines = [line for line in stderr.splitlines() if line.startswith("prpd: error:")]
    assert len(error_lines) == 1 and "was killed by signal 9" in error_lines[0], stderr[-2000:]
    cfg["schedule"]["max_iterations"] = 3  # the budget may change on resume
    (tmp_path / "run.yaml").write_text(yaml.safe_dump(cfg))
    done = subprocess.run([*argv, "--resume"], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (out / "policy.npz").exists()


def _spawned_children(pid: int) -> list[int]:
    """The pids of ``pid``'s multiprocessing-spawn children (the env workers, not the resource tracker)."""
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    found = []
    for child in map(int, children):
        cmdline = Path(f"/proc/{child}/cmdline").read_bytes().replace(b"\0", b" ")
        if b"spawn_main" in cmdline:
            found.append(child)
    return found
