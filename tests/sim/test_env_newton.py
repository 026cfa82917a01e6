"""The batched env on the Newton backend: real physics steps, auto-reset, determinism, bad input."""

import numpy as np
import pytest
import torch

from prpd_core.contract import ACTION_MAX, NUM_ACTIONS, NUM_OBS, WORKSPACE
from prpd_core.errors import PrpdError
from prpd_core.sim import task
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv
from prpd_core.sim.scene import BucketGeometry
from prpd_core.sim.scripted import ScriptedScoop


def _env(**kw) -> ExcavationVecEnv:
    base = {"resolution_mm": 70.0, "num_envs": 2, "dr_profile": "paper", "seed": 0}
    return ExcavationVecEnv(EnvConfig(**{**base, **kw}))


@pytest.mark.parametrize("res", [70.0, 40.0])
def test_short_physics_run_is_finite_and_follows_the_layout(res):
    env = _env(resolution_mm=res, num_envs=2)
    obs = env.reset()
    assert obs.shape == (2, NUM_OBS) and obs.dtype == torch.float32
    start = env.ground_truth()
    for _ in range(5):
        obs, rew, dones, extras = env.step(torch.ones(2, NUM_ACTIONS))
    truth = env.ground_truth()
    assert torch.isfinite(obs).all() and torch.isfinite(rew).all()
    assert rew.shape == (2,) and not dones.any() and extras["time_outs"].dtype == torch.bool
    # Full positive actions for 5 steps move the target by 5 maxima, unless the workspace clamps it.
    expected = WORKSPACE.clamp((start["bucket_target"] + 5 * ACTION_MAX).astype(np.float32))
    assert np.allclose(truth["bucket_target"], expected, atol=1e-5)
    assert np.allclose(obs[:, 4:8].numpy(), truth["bucket_pose"], atol=1e-5)
    # The reward is the rock's height above where it started this episode, floored at 0.
    rise = truth["rock_pos"][:, 2] - start["rock_pos"][:, 2]
    assert np.allclose(rew.numpy(), np.maximum(rise, 0.0), atol=1e-6)


def test_auto_reset_at_episode_end_changes_the_rock():
    env = _env(resolution_mm=20.0, num_envs=2, episode_steps=3)
    shapes_before = [s.rock_cube_offsets.copy() for s in env.scenes]
    for step in range(3):
        obs, _, dones, extras = env.step(np.zeros((2, NUM_ACTIONS)))
        assert bool(dones.all()) == (step == 2)
    assert extras["success"].shape == (2,) and "final_observation" in extras
    assert env.episode_step == 0
    assert np.allclose(obs[:, 4:8].numpy(), [s.bucket_start for s in env.scenes], atol=1e-5)
    changed = [not (a.shape == s.rock_cube_offsets.shape and np.allclose(a, s.rock_cube_offsets))
                for a, s in zip(shapes_before, env.scenes, strict=True)]
    assert any(changed)


def test_same_seed_gives_identical_observations_for_20_steps():
    runs = []
    for _ in range(2):
        env = _env(resolution_mm=50.0, num_envs=2, seed=42)
        rng = np.random.default_rng(7)
        trace = [env.get_observations().clone()]
        for _ in range(20):
            obs, _, _, _ = env.step(rng.uniform(-1, 1, (2, NUM_ACTIONS)))
            trace.append(obs.clone())
        runs.append(torch.stack(trace))
    assert torch.equal(runs[0], runs[1])


def test_scripted_scoop_lifts_the_rock_at_coarse_resolution():
    env = _env(resolution_mm=60.0, num_envs=2, dr_profile="nominal", seed=5)
    policy = ScriptedScoop(2)
    obs = env.get_observations().numpy()
    for _ in range(env.max_episode_length):
        obs, _, _, extras = env.step(policy.act(obs))
        obs = obs.numpy()
    assert extras["success"].all()
    assert extras["episode"]["final_rock_height"] > 0.1


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_action_is_refused(bad):
    env = _env(num_envs=1)
    action = np.zeros((1, NUM_ACTIONS))
    action[0, 2] = bad
    with pytest.raises(PrpdError, match="non-finite action for environment 0"):
        env.step(action)


def test_wrong_action_shape_is_refused():
    env = _env(num_envs=2)
    with pytest.raises(PrpdError, match="shape"):
        env.step(np.zeros((3, NUM_ACTIONS)))


@pytest.mark.parametrize(("field", "value", "needle"), [
    ("resolution_mm", 150.0, "150"), ("resolution_mm", float("nan"), "nan"), ("dr_profile", "wild", "wild"),
    ("backend", "bullet3", "bullet3"), ("device", "tpu:0", "tpu:0"), ("num_envs", 0, "num_envs"),
    ("num_envs", True, "num_envs"), ("episode_steps", True, "episode_steps"), ("episode_steps", 2.5, "episode_steps"),
])
def test_bad_config_is_a_one_line_error_naming_the_value(field, value, needle):
    with pytest.raises(PrpdError) as err:
        EnvConfig(**{field: value}).validated()
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_held_shaping_adds_to_the_paper_reward_along_a_scripted_scoop():
    """The same seeded scoop with and without shaping: rewards differ by the terms worked from the truth."""
    base = {"resolution_mm": 70.0, "num_envs": 2, "dr_profile": "nominal", "seed": 3, "episode_steps": 200}
    plain, shaped = ExcavationVecEnv(EnvConfig(**base)), ExcavationVecEnv(
        EnvConfig(**base, held_bonus=0.2, seat_offset_penalty=2.0))
    scoop = ScriptedScoop(2)
    obs = plain.get_observations()
    held_steps = 0
    for _ in range(110):
        action = scoop.act(obs.numpy())
        obs, r_plain, _, _ = plain.step(action)
        _, r_shaped, _, _ = shaped.step(action)
        truth = shaped.ground_truth()
        held = task.success(truth["rock_pos"], truth["rock_in_bucket"], truth["bucket_pose"], shaped.scenes,
                            shaped.bucket)
        offset = np.abs(task.to_bucket_frame(truth["rock_pos"], truth["bucket_pose"])[:, 1])
        expected = 0.2 * held - 2.0 * offset * truth["rock_in_bucket"]
        np.testing.assert_allclose((r_shaped - r_plain).numpy(), expected, atol=1e-5)
        held_steps += int(held.sum())
    assert held_steps > 0  # the scoop lifted a rock clear, so the bonus was paid


@pytest.mark.parametrize(("field", "value"), [("held_bonus", -0.1), ("held_bonus", 2.0),
                                              ("seat_offset_penalty", float("nan")), ("seat_offset_penalty", "1"),
                                              ("held_bonus", True)])
def test_held_shaping_weights_outside_their_range_are_refused(field, value):
    with pytest.raises(PrpdError, match=field):
        EnvConfig(**{field: value}).validated()


@pytest.mark.parametrize("floor", [0.5, -2.0, float("nan"), "0", False])
def test_a_reward_floor_outside_minus_one_to_zero_is_refused(floor):
    with pytest.raises(PrpdError, match="reward_floor"):
        EnvConfig(reward_floor=floor).validated()


@pytest.mark.parametrize("backend", ["newton", "pybullet"])
def test_configured_fork_reaches_the_backend_and_the_task(backend):
    """``bucket`` given as a mapping (as YAML writes it) is the fork both the engine and the success test use."""
    env = _env(backend=backend, bucket={"width": 0.12, "tine_count": 5})
    try:
        assert env.bucket == env.backend.bucket == BucketGeometry(width=0.12, tine_count=5)
        widths = sorted({round(2 * h[1], 4) for _, h in env.backend.bucket.boxes()})
        assert widths[-1] == 0.12  # the back plate spans the configured width
    finally:
        env.close()


def test_bad_fork_is_refused_before_any_physics():
    with pytest.raises(PrpdError, match=r"bucket\.width"):
        EnvConfig(bucket={"width": 1.0})
