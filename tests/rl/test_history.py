"""Observation history (``policy.obs_history``): stacking, the widened warm start, the policy file, eval."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from prpd_core.cli import main
from prpd_core.errors import PrpdError
from prpd_core.rl.checkpoint import load_checkpoint
from prpd_core.rl.history import HistoryVecEnv, shift_in, widen_history
from prpd_core.rl.networks import ActorCritic, QNetwork
from prpd_core.rl.policy_file import PolicyFileError, load_policy, save_policy
from prpd_core.rl.runner import Runner, export_checkpoint
from prpd_core.toy import LAYOUT as TOY_LAYOUT
from prpd_core.toy import HeatRodConfig, HeatRodVecEnv
from tests.rl.conftest import toy_config


def test_shift_in_puts_the_newest_first_and_restarts_rows() -> None:
    history = torch.tensor([[1.0, 10.0, 2.0, 20.0, 3.0, 30.0],
                            [4.0, 40.0, 5.0, 50.0, 6.0, 60.0]])  # 2 envs, 3 frames of 2 values
    obs = torch.tensor([[0.0, 0.5], [7.0, 70.0]])
    out = shift_in(history, obs, torch.tensor([False, True]))
    assert out.tolist() == [[0.0, 0.5, 1.0, 10.0, 2.0, 20.0],
                            [7.0, 70.0, 7.0, 70.0, 7.0, 70.0]]
    assert shift_in(history, obs)[1].tolist() == [7.0, 70.0, 4.0, 40.0, 5.0, 50.0]


def test_history_env_stacks_the_toy_task_and_restarts_at_episode_end() -> None:
    raw = HeatRodVecEnv(HeatRodConfig(resolution_mm=20.0, num_envs=3, episode_steps=4, seed=1))
    twin = HeatRodVecEnv(HeatRodConfig(resolution_mm=20.0, num_envs=3, episode_steps=4, seed=1))
    env = HistoryVecEnv(raw, 3)
    n = raw.num_obs
    assert env.num_obs == 3 * n and env.num_envs == 3 and env.max_episode_length == 4
    first = env.reset()
    seen = [twin.reset()]
    assert torch.equal(first, seen[0].repeat(1, 3))
    actions = torch.full((3, raw.num_actions), 0.3)
    for step in range(4):
        stacked, _, dones, extras = env.step(actions)
        obs, _, twin_dones, twin_extras = twin.step(actions)
        assert torch.equal(dones, twin_dones)
        if step < 3:
            seen.insert(0, obs)
            padded = (seen + [seen[-1]] * 2)[:3]  # the first observation fills the frames before it
            assert torch.equal(stacked, torch.cat(padded, 1)), step
    assert bool(dones.all())
    # the episode's last stacked observation, and a fresh history for the next episode
    final = torch.cat([twin_extras["final_observation"], *seen[:2]], 1)  # seen[0] is step 2's
    assert torch.equal(extras["final_observation"], final)
    assert torch.equal(stacked, obs.repeat(1, 3))


def test_widened_networks_compute_what_the_originals_did() -> None:
    torch.manual_seed(0)
    ac1 = ActorCritic(5, 2, hidden=(16, 8))
    ac1.normalizer.update(torch.randn(200, 5) * 3 + 1)
    q1 = QNetwork(5, 2, (16,))
    ac4, q4 = ActorCritic(20, 2, hidden=(16, 8), obs_history=4), QNetwork(20, 2, (16,))
    ac_state, q_state = widen_history(ac1.state_dict(), q1.state_dict(), 5, 1, 4)
    ac4.load_state_dict(ac_state)
    q4.load_state_dict(q_state)
    obs = torch.randn(30, 5) * 3 + 1
    stacked = torch.cat([obs, torch.randn(30, 15) * 5], 1)  # older frames must not matter yet
    f1, _ = ac1.features(obs, None)
    f4, _ = ac4.features(stacked, None)
    assert torch.allclose(ac1.distribution(f1).loc, ac4.distribution(f4).loc)
    assert torch.allclose(ac1.value(f1), ac4.value(f4))
    actions = torch.rand(30, 2) * 2 - 1
    assert torch.allclose(q1(ac1.normalizer(obs), actions), q4(ac4.normalizer(stacked), actions))
    with pytest.raises(ValueError, match="fewer frames"):
        widen_history(ac_state, q_state, 5, 4, 2)


def test_warm_start_widens_trains_and_writes_a_policy_that_keeps_its_history(tmp_path, capsys) -> None:
    source = tmp_path / "source"
    Runner(toy_config(schedule={"max_iterations": 2}), source).train()
    saved, _ = load_checkpoint(source / "checkpoint.pt")
    cfg = toy_config(schedule={"mode": "fixed", "fixed_resolution": 20.0, "max_iterations": 2},
                     policy={"obs_history": 3}, warm_start={"checkpoint": str(source / "checkpoint.pt")})
    runner = Runner(cfg, tmp_path / "tuned")
    assert runner.num_obs == 3 * len(TOY_LAYOUT["observation"])
    frame = len(TOY_LAYOUT["observation"])
    assert torch.equal(runner.ac.state_dict()["actor.0.weight"][:, :frame], saved["actor_critic"]["actor.0.weight"])
    assert not runner.ac.state_dict()["actor.0.weight"][:, frame:].any()
    start = json.loads((tmp_path / "tuned" / "run_info.json").read_text())["starts"][0]
    assert start["warm_start"]["source_obs_history"] == 1
    assert runner.train().iterations == 2
    assert runner.ac.state_dict()["actor.0.weight"][:, frame:].abs().sum() > 0  # training used the history

    policy = load_policy(tmp_path / "tuned" / "policy.npz", expected_layout=TOY_LAYOUT)
    assert (policy.obs_history, policy.frame_obs, policy.num_obs) == (3, frame, 3 * frame)
    rng = np.random.default_rng(0)
    frames = rng.normal(size=(5, frame))
    history = np.tile(frames[0], 3)
    for i, obs in enumerate(frames):
        if i:
            history = np.concatenate([obs, history[:-frame]])
        assert np.allclose(policy.act(obs), policy.act_batch(history[None])[0]), i
    policy.reset()
    assert np.allclose(policy.act(frames[4]), policy.act_batch(np.tile(frames[4], 3)[None])[0])
    exported = load_policy(export_checkpoint(tmp_path / "tuned", tmp_path / "exported.npz"), TOY_LAYOUT)
    assert exported.obs_history == 3
    assert np.array_equal(exported.act_batch(history[None]), policy.act_batch(history[None]))
    with pytest.raises(ValueError, match=rf"shape \({frame},\)"):
        policy.act(history)

    assert main(["eval", "--policy", str(tmp_path / "tuned" / "policy.npz"), "--resolution", "20",
                 "--episodes", "16", "--dr", "nominal"]) == 0
    line = capsys.readouterr().out
    assert line.startswith("success ") and "/16)" in line


def test_bad_histories_are_refused_and_old_files_have_none(tmp_path) -> None:
    with pytest.raises(PrpdError, match=r"policy\.obs_history must be an integer in \[1, 32\]"):
        toy_config(policy={"obs_history": 0})
    with pytest.raises(PrpdError, match="lstm has its own memory"):
        toy_config(policy={"arch": "lstm", "obs_history": 2})
    source = tmp_path / "source"
    Runner(toy_config(schedule={"max_iterations": 1}, policy={"obs_history": 4}), source).train()
    narrower = toy_config(policy={"obs_history": 2}, warm_start={"checkpoint": str(source / "checkpoint.pt")})
    with pytest.raises(PrpdError, match=r"policy\.obs_history \(4 frames, this run 2\)"):
        Runner(narrower, tmp_path / "a")
    old_file = ActorCritic(4, 1, hidden=(4,))
    arch = old_file.architecture()
    del arch["obs_history"]  # as in every policy file written before 2026-12-14
    save_policy(tmp_path / "old.npz", old_file.state_dict(), arch, TOY_LAYOUT, [1.0], {})
    assert load_policy(tmp_path / "old.npz", expected_layout=TOY_LAYOUT).obs_history == 1
    ac = ActorCritic(9, 1, hidden=(4,), obs_history=3)
    arch = dict(ac.architecture(), obs_history=2)  # 9 inputs are not 2 whole observations
    save_policy(tmp_path / "p.npz", ac.state_dict(), arch, TOY_LAYOUT, [1.0], {})
    with pytest.raises(PolicyFileError, match="bad architecture block: obs_history 2 does not divide"):
        load_policy(tmp_path / "p.npz", expected_layout=None)
    save_policy(tmp_path / "q.npz", ac.state_dict(), ac.architecture(), TOY_LAYOUT, [1.0], {})
    with pytest.raises(PolicyFileError, match="are not 3 observation"):
        load_policy(tmp_path / "q.npz", expected_layout=TOY_LAYOUT)
