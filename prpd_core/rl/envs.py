"""Environment factories: resolution -> VecEnv, for every task the trainer knows, and the "Mix" wrapper.

The trainer only sees ``make_env(resolution, num_envs, seed) -> VecEnv`` (docs/contract.md, "Trainer
environment factory"). The excavation simulator is imported inside its factory, so the trainer, the
toy task and the tests work without it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import torch

from prpd_core import contract
from prpd_core.errors import PrpdError
from prpd_core.rl.config import EnvSection
from prpd_core.values import split_evenly


class VecEnv(Protocol):
    """The batched-environment interface of docs/contract.md (rsl_rl convention)."""

    num_envs: int
    num_obs: int
    num_actions: int
    max_episode_length: int
    device: Any

    def reset(self) -> torch.Tensor: ...

    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]: ...


EnvFactory = Callable[[float, int, int], VecEnv]


def task_layout(task: str) -> dict:
    """The observation/action layout stored in a policy file of ``task``."""
    if task == "excavation":
        return contract.LAYOUT
    if task == "toy":
        from prpd_core.toy import LAYOUT

        return LAYOUT
    raise PrpdError(f"unknown task {task!r} (known: excavation, toy)")


def make_env_factory(env: EnvSection) -> EnvFactory:
    """``make_env(resolution, num_envs, seed)`` for the configured task."""
    if env.task == "toy":
        from prpd_core.toy import HeatRodConfig, HeatRodVecEnv

        def make_toy(resolution: float, num_envs: int, seed: int) -> VecEnv:
            try:
                cfg = HeatRodConfig(resolution_mm=resolution, num_envs=num_envs, dr_profile=env.dr_profile,
                                    device=env.device, seed=seed, **env.params)
            except (TypeError, ValueError) as exc:
                raise PrpdError(f"toy env: {exc}") from exc
            return HeatRodVecEnv(cfg)

        return make_toy
    if env.task == "excavation":

        def make_excavation(resolution: float, num_envs: int, seed: int) -> VecEnv:
            try:
                # lazy: the simulator is optional for the trainer, the toy task and the tests
                from prpd_core.sim.env import EnvConfig
                from prpd_core.sim.sharded import make_excavation_env
            except ImportError as exc:
                raise PrpdError(f"the excavation simulator is not available: {exc}") from exc
            try:
                cfg = EnvConfig(resolution_mm=resolution, num_envs=num_envs, dr_profile=env.dr_profile,
                                backend=env.backend, device=env.device, seed=seed, **env.params)
            except (TypeError, ValueError) as exc:
                raise PrpdError(f"excavation env: {exc}") from exc
            return make_excavation_env(cfg, env.workers)

        return make_excavation
    raise PrpdError(f"unknown task {env.task!r} (known: excavation, toy)")


class ConcatVecEnv:
    """Several VecEnvs side by side as one (the "Mix" baseline: every resolution at once).

    ``resolution_of_env`` (N,) tells which resolution each environment index simulates.
    """

    def __init__(self, envs: list[VecEnv], resolutions: list[float]) -> None:
        if not envs:
            raise ValueError("ConcatVecEnv needs at least one environment")
        first = envs[0]
        for e in envs:
            if (e.num_obs, e.num_actions) != (first.num_obs, first.num_actions):
                raise ValueError("all environments must share the observation and action sizes")
        self.envs = envs
        self.num_envs = sum(e.num_envs for e in envs)
        self.num_obs, self.num_actions = first.num_obs, first.num_actions
        self.max_episode_length = max(e.max_episode_length for e in envs)
        self.device = first.device
        self.resolution_of_env = torch.cat(
            [torch.full((e.num_envs,), float(r)) for e, r in zip(envs, resolutions, strict=True)])
        self._splits = [e.num_envs for e in envs]

    def reset(self) -> torch.Tensor:
        return torch.cat([e.reset() for e in self.envs], 0)

    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        results = [e.step(a) for e, a in zip(self.envs, actions.split(self._splits), strict=True)]
        obs = torch.cat([r[0] for r in results])
        rewards = torch.cat([r[1] for r in results])
        dones = torch.cat([r[2] for r in results])
        n = len(dones)
        extras = {
            "time_outs": torch.cat([r[3].get("time_outs", torch.zeros(len(r[2]), dtype=torch.bool))
                                    for r in results]),
            "success": torch.cat([r[3].get("success", torch.zeros(len(r[2]), dtype=torch.bool))
                                  for r in results]),
        }
        assert extras["success"].shape[0] == n
        if any("final_observation" in r[3] for r in results):
            extras["final_observation"] = torch.cat([r[3].get("final_observation", o) for r, o in
                                                     zip(results, obs.split(self._splits), strict=True)])
        return obs, rewards, dones, extras


def make_mix_env(make_env: EnvFactory, resolutions: list[float], num_envs: int, seed: int) -> ConcatVecEnv:
    """``num_envs`` split over ``resolutions``, one sub-env each (seeds seed, seed + 1, ...)."""
    sizes = split_evenly(num_envs, len(resolutions))
    envs = [make_env(r, n, seed + i) for i, (r, n) in enumerate(zip(resolutions, sizes, strict=True))]
    return ConcatVecEnv(envs, resolutions)
