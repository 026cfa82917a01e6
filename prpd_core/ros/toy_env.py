"""A kinematic stand-in for ``prpd_core.sim.env.ExcavationVecEnv`` (same API, no physics) so the nodes,
the bags and the evaluation plumbing can be tested in seconds. Not a model of excavation: the bucket
reaches its target exactly; the rock is caught when the tine root passes under it with the bucket
low, then rides in the bucket unless the tines tip down (pitch > 0.1 rad)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from prpd_core.contract import ACTION_MAX, EPISODE_STEPS, NUM_ACTIONS, NUM_OBS, WORKSPACE

START_BUCKET = np.array([-0.10, 0.0, 0.08, 0.0])


@dataclass
class ToyEnvConfig:
    resolution_mm: float = 50.0
    num_envs: int = 1
    dr_profile: str = "nominal"
    backend: str = "toy"
    device: str = "cpu"
    seed: int = 0


class ToyVecEnv:
    num_obs = NUM_OBS
    num_actions = NUM_ACTIONS
    max_episode_length = EPISODE_STEPS

    def __init__(self, cfg: ToyEnvConfig) -> None:
        self.cfg = cfg
        self.num_envs = cfg.num_envs
        self.device = cfg.device
        self.resolution_mm = cfg.resolution_mm
        self.rng = np.random.default_rng(cfg.seed)
        self._reset_state()

    def _reset_state(self) -> None:
        n = self.num_envs
        self.step_count = 0
        self.target = np.tile(START_BUCKET, (n, 1))
        self.bucket = self.target.copy()
        ang = self.rng.uniform(0, 2 * np.pi, n)
        self.rock = np.stack([START_BUCKET[0] + 0.1 * np.cos(ang), 0.1 * np.sin(ang), np.full(n, 0.02)], 1)
        self.in_bucket = np.zeros(n, bool)
        self.ground = np.zeros(n)
        self.rock_bias = (
            self.rng.uniform(-0.025, 0.025, (n, 2)) if self.cfg.dr_profile == "paper" else np.zeros((n, 2))
        )

    def _obs(self) -> torch.Tensor:
        rock_xy = self.rock[:, :2] + self.rock_bias
        flag = self.in_bucket.astype(float)
        if self.cfg.dr_profile == "paper":
            rock_xy = rock_xy + self.rng.uniform(-0.025, 0.025, rock_xy.shape)
            flip = self.rng.random(self.num_envs) < 0.2
            flag = np.where(flip, 1.0 - flag, flag)
        obs = np.concatenate([rock_xy, np.zeros((self.num_envs, 1)), flag[:, None], self.bucket], 1)
        return torch.as_tensor(obs, dtype=torch.float32)

    def reset(self) -> torch.Tensor:
        self._reset_state()
        return self._obs()

    def step(self, actions):
        a = np.clip(np.asarray(torch.as_tensor(actions).cpu(), dtype=float).reshape(self.num_envs, 4), -1, 1)
        self.target = WORKSPACE.clamp(self.target + a * ACTION_MAX)
        self.bucket = self.target.copy()
        tip = self.bucket[:, :3]
        near = np.linalg.norm(tip[:, :2] - self.rock[:, :2], axis=1) < 0.03
        self.in_bucket |= near & (tip[:, 2] < 0.0)
        self.in_bucket &= self.bucket[:, 3] < 0.1  # tines tipped down: the rock slides off
        self.rock = np.where(self.in_bucket[:, None], tip + np.array([0.0, 0.0, 0.02]), self.rock)
        self.step_count += 1
        rewards = torch.as_tensor(self.rock[:, 2], dtype=torch.float32)
        done = self.step_count >= EPISODE_STEPS
        dones = torch.full((self.num_envs,), done, dtype=torch.bool)
        success = torch.as_tensor(
            self.in_bucket & (self.rock[:, 2] > self.ground + 0.01) & (self.bucket[:, 2] > self.ground + 0.01)
        )
        extras = {"time_outs": dones.clone(), "success": success, "episode": {}}
        if done:
            extras["episode"] = {"success": float(success.float().mean())}
            self._reset_state()
        return self._obs(), rewards, dones, extras

    def ground_truth(self) -> dict:
        quat = np.tile([0.0, 0.0, 0.0, 1.0], (self.num_envs, 1))
        return {
            "rock_pos": self.rock.copy(),
            "rock_quat": quat,
            "bucket_pose": self.bucket.copy(),
            "bucket_target": self.target.copy(),
            "rock_in_bucket": self.in_bucket.copy(),
            "ground_height": self.ground.copy(),
            "step": self.step_count,
        }
