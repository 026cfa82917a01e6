"""Any Gymnasium environment with a resolution keyword as a PRPD task (``env.task: gymnasium``).

The environment is made ``num_envs`` times with ``{resolution_kwarg: resolution, **kwargs}`` and batched by
Gymnasium's own ``SyncVectorEnv`` with same-step autoreset; ``GymnasiumVecEnv`` turns that into the
trainer's VecEnv (torch tensors, actions in [-1, 1] mapped onto a bounded Box, the episode's success from
``info[success_key]`` at its last step, the last observation of a finished episode in
``extras["final_observation"]``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from prpd_core.errors import PrpdError
from prpd_core.rl.tasks import Task


@dataclasses.dataclass(frozen=True)
class GymnasiumOptions:
    """``env.options`` of ``env.task: gymnasium``."""

    env_id: str = ""
    """A registered id; ``module:Name-v0`` imports ``module`` first (Gymnasium's own convention)."""
    resolution_kwarg: str = "resolution"
    """The constructor keyword that takes the PRPD resolution."""
    success_key: str = "is_success"
    """The ``info`` key that says, at an episode's last step, whether it succeeded."""
    kwargs: dict = dataclasses.field(default_factory=dict)
    """Further constructor keywords."""
    episode_steps: int = 0
    """Steps per episode (Gymnasium's time limit); 0 takes the registered ``max_episode_steps``."""


class GymnasiumVecEnv:
    """``num_envs`` copies of a Gymnasium env as the trainer's VecEnv (CPU tensors)."""

    def __init__(self, make_one: Callable[[], Any], num_envs: int, seed: int, success_key: str,
                 episode_steps: int, name: str) -> None:
        from gymnasium import spaces
        from gymnasium.vector import AutoresetMode, SyncVectorEnv

        self.name, self.success_key, self.seed = name, success_key, seed
        self.vec = SyncVectorEnv([make_one for _ in range(num_envs)], autoreset_mode=AutoresetMode.SAME_STEP)
        obs_space, act_space = self.vec.single_observation_space, self.vec.single_action_space
        for what, space in (("observation", obs_space), ("action", act_space)):
            if not isinstance(space, spaces.Box) or len(space.shape) != 1:
                self.vec.close()
                raise PrpdError(f"gymnasium env {name}: its {what} space must be a 1-D Box, got {space}")
        steps = episode_steps or getattr(self.vec.envs[0].spec, "max_episode_steps", None) or 0
        if steps < 1:
            self.vec.close()
            raise PrpdError(f"gymnasium env {name}: no max_episode_steps registered; set env.options.episode_steps")
        self.num_envs, self.num_obs, self.num_actions = num_envs, obs_space.shape[0], act_space.shape[0]
        self.max_episode_length = int(steps)
        self.device = torch.device("cpu")
        low, high = act_space.low.astype(np.float64), act_space.high.astype(np.float64)
        bounded = np.isfinite(low) & np.isfinite(high)
        self._centre = np.where(bounded, (low + high) / 2, 0.0)
        self._half = np.where(bounded, (high - low) / 2, 1.0)
        self._dtype = act_space.dtype

    def reseed(self, seed: int) -> None:
        """Seed the next ``reset`` (Gymnasium's ``reset(seed=...)``) with ``seed``."""
        self.seed = seed

    def reset(self) -> torch.Tensor:
        obs, _ = self.vec.reset(seed=self.seed)
        return torch.as_tensor(obs, dtype=torch.float32)

    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        a = np.clip(actions.detach().cpu().numpy().astype(np.float64), -1.0, 1.0)
        obs, rewards, terminated, truncated, infos = self.vec.step((self._centre + a * self._half).astype(self._dtype))
        dones = np.logical_or(terminated, truncated)
        final_obs = np.array(obs, dtype=np.float32, copy=True)
        success = np.zeros(self.num_envs, dtype=bool)
        if dones.any():
            final_info = infos.get("final_info", {})
            present = final_info.get(f"_{self.success_key}", np.zeros(self.num_envs, dtype=bool))
            missing = dones & ~present
            if missing.any():
                raise PrpdError(f"gymnasium env {self.name}: an episode ended without info[{self.success_key!r}] "
                                f"(set env.options.success_key)")
            success = dones & np.asarray(final_info[self.success_key], dtype=bool)
            for i in np.flatnonzero(dones):
                final_obs[i] = infos["final_obs"][i]
        extras = {
            "time_outs": torch.as_tensor(truncated & ~terminated),
            "success": torch.as_tensor(success),
            "final_observation": torch.as_tensor(final_obs),
        }
        return (torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(rewards, dtype=torch.float32),
                torch.as_tensor(dones), extras)

    def close(self) -> None:
        self.vec.close()


def _build(env: Any, resolution: float, num_envs: int, seed: int) -> GymnasiumVecEnv:
    import gymnasium as gym

    o: GymnasiumOptions = env.options
    kwargs = {**o.kwargs, o.resolution_kwarg: resolution}

    limit = {"max_episode_steps": o.episode_steps} if o.episode_steps else {}

    def make_one() -> Any:
        return gym.make(o.env_id, **limit, **kwargs)

    try:
        make_one().close()  # a bad id or keyword fails here, with Gymnasium's own message
    except Exception as exc:
        raise PrpdError(f"gymnasium env {o.env_id!r} with {kwargs}: {str(exc).splitlines()[0]}") from None
    return GymnasiumVecEnv(make_one, num_envs, seed, o.success_key, o.episode_steps, o.env_id)


def _check(options: GymnasiumOptions) -> None:
    if not options.env_id:
        raise PrpdError("config: env.options.env_id is required for env.task gymnasium (a registered id)")


TASK = Task("gymnasium", GymnasiumOptions, _build, check=_check)
