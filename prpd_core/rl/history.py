"""Observation history: a memoryless network sees its last ``k`` observations side by side, newest first.

The excavation observation carries per-step noise (rock position +-25 mm, a flag flipped with
probability 0.2; the paper's DR table). One observation cannot tell noise from motion; a few consecutive
ones can. ``policy.obs_history: k`` gives the MLP that much memory at the cost of a k-times wider input.

Layout of a stacked observation (N, k * n): frame 0 is the newest observation, frame j the one j agent
steps before. At an episode's first step every frame holds that step's observation. The policy file
(``LoadedPolicy.act``) keeps the same history for one environment, so the ROS policy node is unchanged.
"""

from __future__ import annotations

from typing import Any

import torch

from prpd_core.rl.envs import VecEnv


def shift_in(history: torch.Tensor, obs: torch.Tensor, restart: torch.Tensor | None = None) -> torch.Tensor:
    """History (N, k * n) after observation ``obs`` (N, n); rows where ``restart`` is True start over."""
    n = obs.shape[-1]
    k = history.shape[-1] // n
    shifted = torch.cat([obs, history[..., : (k - 1) * n]], dim=-1)
    if restart is None:
        return shifted
    return torch.where(restart.view(-1, 1), obs.repeat(1, k), shifted)


class HistoryVecEnv:
    """A VecEnv whose observations are the last ``length`` observations of ``env``, newest first."""

    def __init__(self, env: VecEnv, length: int) -> None:
        if length < 1:
            raise ValueError(f"history length must be >= 1, got {length}")
        self.env, self.length = env, length
        self.num_obs = env.num_obs * length
        self._history: torch.Tensor | None = None

    def __getattr__(self, name: str) -> Any:
        # num_envs, num_actions, max_episode_length, device, resolution_of_env, close, ...
        return getattr(self.env, name)

    def reset(self) -> torch.Tensor:
        obs = self.env.reset()
        self._history = obs.repeat(1, self.length)
        return self._history.clone()

    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        if self._history is None:
            raise RuntimeError("HistoryVecEnv.step before reset")
        obs, rewards, dones, extras = self.env.step(actions)
        if "final_observation" in extras:
            # the finished episodes' last stacked observation: their history plus the final frame
            extras = {**extras, "final_observation": shift_in(self._history, extras["final_observation"])}
        self._history = shift_in(self._history, obs, dones)
        return self._history.clone(), rewards, dones, extras


def with_history(env: VecEnv, length: int) -> VecEnv:
    """``env`` itself for ``length`` 1, else ``HistoryVecEnv(env, length)``."""
    return env if length == 1 else HistoryVecEnv(env, length)


def widen_history(actor_critic: dict[str, torch.Tensor], q_net: dict[str, torch.Tensor], frame_obs: int,
                  old: int, new: int) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
    """State dicts of networks trained on ``old`` stacked observations, extended to ``new`` > ``old``.

    The added (older) frames get zero input weights, so the widened networks compute exactly what the
    originals did until training uses the extra frames; their normaliser statistics repeat the oldest
    frame's. Keys: ``normalizer.*``, ``actor.0.weight``, ``critic.0.weight`` and Q's ``net.0.weight``.
    """
    if not 1 <= old < new:
        raise ValueError(f"can only widen an observation history from fewer frames: {old} -> {new}")
    at, extra = frame_obs * old, frame_obs * (new - old)

    def zero_columns(weight: torch.Tensor) -> torch.Tensor:
        pad = torch.zeros(weight.shape[0], extra, dtype=weight.dtype)
        return torch.cat([weight[:, :at], pad, weight[:, at:]], dim=1)

    ac = dict(actor_critic)
    for key in ("normalizer.mean", "normalizer.var"):
        ac[key] = torch.cat([ac[key], ac[key][at - frame_obs: at].repeat(new - old)])
    for key in ("actor.0.weight", "critic.0.weight"):
        ac[key] = zero_columns(ac[key])
    q = dict(q_net)
    q["net.0.weight"] = zero_columns(q["net.0.weight"])
    return ac, q
