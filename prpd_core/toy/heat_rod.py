"""Heat-rod temperature control: a batched 1-D heat equation whose grid spacing is the resolution.

A rod of length 1 m with both ends held at temperature 0 carries a Peltier element at x = 0.3 m (the
action sets its heat flux, heating or cooling) and a thermometer at x = 0.6 m. Each episode draws a
target temperature; the agent must bring the thermometer to it and hold it there. Success: at the
episode's end the thermometer reads within ``tolerance`` of the target.

The resolution knob is the cell size Δ in mm. The explicit finite-difference scheme must take
``dt_sub <= dx^2 / (2 D)``, so one agent step costs about Δ^-3 (cells x substeps): coarse grids are
cheap, and their dynamics differ slightly (the heater and the thermometer are smeared over a cell).
The class follows the VecEnv interface of docs/contract.md (``reset``, ``step``, ``num_envs``,
``num_obs``, ``num_actions``, ``max_episode_length``, ``device``, ``extras["success"]`` at episode
ends); all environments start together and time out together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

OBS_NAMES = ("sensor_temp", "target_temp", "heater_temp", "time_fraction")
ACTION_NAMES = ("heat_flux",)
LAYOUT = {
    "observation": [
        {"name": "sensor_temp", "unit": "K"},
        {"name": "target_temp", "unit": "K"},
        {"name": "heater_temp", "unit": "K"},
        {"name": "time_fraction", "unit": "1"},
    ],
    "action": [{"name": "heat_flux", "unit": "K m/s"}],
    "frame": "rod",
    "agent_dt": 0.25,
    "episode_steps": 32,
}
"""Layout block of toy policy files (unlike ``contract.LAYOUT`` on purpose: the ROS node refuses it)."""


@dataclass(frozen=True)
class HeatRodConfig:
    """Parameters of the heat-rod task; ``resolution_mm`` is the PRPD resolution knob."""

    resolution_mm: float = 20.0
    num_envs: int = 64
    dr_profile: str = "paper"  # "nominal" or "paper" (diffusivity, flux gain, sensor noise and bias)
    device: str = "cpu"
    seed: int = 0
    length: float = 1.0
    heater_x: float = 0.3
    sensor_x: float = 0.6
    diffusivity: float = 0.02
    max_flux: float = 0.5
    agent_dt: float = 0.25
    episode_steps: int = 32
    target_range: tuple[float, float] = (0.2, 0.8)
    tolerance: float = 0.05

    def __post_init__(self) -> None:
        if not 0.5 <= self.resolution_mm <= 200.0:
            raise ValueError(f"resolution_mm must be in [0.5, 200], got {self.resolution_mm}")
        if self.num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {self.num_envs}")
        if self.dr_profile not in ("nominal", "paper"):
            raise ValueError(f"dr_profile must be 'nominal' or 'paper', got {self.dr_profile!r}")


class HeatRodVecEnv:
    """Batched heat-rod environments at one resolution (torch, CPU or GPU)."""

    num_obs = len(OBS_NAMES)
    num_actions = len(ACTION_NAMES)

    def __init__(self, cfg: HeatRodConfig) -> None:
        self.cfg = cfg
        self.num_envs = cfg.num_envs
        self.device = torch.device(cfg.device)
        self.resolution_mm = float(cfg.resolution_mm)
        self.max_episode_length = cfg.episode_steps
        self.dx = cfg.resolution_mm / 1000.0
        self.num_cells = max(3, round(cfg.length / self.dx))
        self.dx = cfg.length / self.num_cells
        centres = (torch.arange(self.num_cells, device=self.device) + 0.5) * self.dx
        self._heater_cell = min(int(cfg.heater_x / self.dx), self.num_cells - 1)
        # Linear interpolation weights of the thermometer between its two neighbouring cell centres.
        j = int(min(max((cfg.sensor_x / self.dx) - 0.5, 0.0), self.num_cells - 1.001))
        w = (cfg.sensor_x - float(centres[j])) / self.dx
        self._sensor_idx, self._sensor_w = (j, j + 1), (1.0 - w, w)
        d_max = cfg.diffusivity * (1.2 if cfg.dr_profile == "paper" else 1.0)
        self.substeps = max(1, math.ceil(cfg.agent_dt * 2.0 * d_max / (0.9 * self.dx**2)))
        self._dt_sub = cfg.agent_dt / self.substeps
        self._gen = torch.Generator(device=self.device).manual_seed(cfg.seed)
        n = self.num_envs
        self.temp = torch.zeros(n, self.num_cells, device=self.device)
        self.target = torch.zeros(n, device=self.device)
        self._diff = torch.full((n, 1), cfg.diffusivity, device=self.device)
        self._gain = torch.ones(n, device=self.device)
        self._bias = torch.zeros(n, device=self.device)
        self._noise = 0.0
        self.step_count = 0

    def _uniform(self, low: float, high: float) -> torch.Tensor:
        return low + (high - low) * torch.rand(self.num_envs, device=self.device, generator=self._gen)

    def _new_episode(self) -> None:
        cfg = self.cfg
        self.target = self._uniform(*cfg.target_range)
        self.temp = self._uniform(0.0, 0.2)[:, None].expand(-1, self.num_cells).clone()
        if cfg.dr_profile == "paper":
            self._diff = cfg.diffusivity * self._uniform(0.8, 1.2)[:, None]
            self._gain = self._uniform(0.8, 1.2)
            self._bias = self._uniform(-0.01, 0.01)
            self._noise = 0.01
        self.step_count = 0

    def _sensor(self) -> torch.Tensor:
        (i, j), (wi, wj) = self._sensor_idx, self._sensor_w
        return wi * self.temp[:, i] + wj * self.temp[:, j]

    def _observe(self) -> torch.Tensor:
        noise = self._noise * torch.randn(self.num_envs, 2, device=self.device, generator=self._gen)
        frac = self.step_count / self.max_episode_length
        time_frac = torch.full((self.num_envs,), frac, device=self.device)
        return torch.stack(
            [
                self._sensor() + self._bias + noise[:, 0],
                self.target,
                self.temp[:, self._heater_cell] + noise[:, 1],
                time_frac,
            ],
            dim=1,
        )

    def reseed(self, seed: int) -> None:
        """Restart the random stream of the next ``reset`` and of what follows it at ``seed``."""
        self._gen.manual_seed(seed)

    def reset(self) -> torch.Tensor:
        """Start new episodes in every environment; returns observations (N, 4)."""
        self._new_episode()
        return self._observe()

    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        """Advance one agent step; actions (N, 1) in [-1, 1]. Finished environments reset automatically."""
        act = actions.to(self.device).reshape(self.num_envs).clamp(-1.0, 1.0)
        flux = self.cfg.max_flux * self._gain * act
        source = flux / self.dx  # point flux smeared over the heater's cell
        rate = self._diff / self.dx**2
        h = self._heater_cell
        for _ in range(self.substeps):
            padded = torch.nn.functional.pad(self.temp, (1, 1))  # Dirichlet T = 0 at both ends
            lap = padded[:, :-2] - 2.0 * self.temp + padded[:, 2:]
            self.temp = self.temp + self._dt_sub * rate * lap
            self.temp[:, h] += self._dt_sub * source
        self.step_count += 1
        error = (self._sensor() - self.target).abs()
        rewards = -error
        done = self.step_count >= self.max_episode_length
        dones = torch.full((self.num_envs,), done, dtype=torch.bool, device=self.device)
        extras: dict = {"time_outs": dones.clone()}
        if done:
            success = error < self.cfg.tolerance
            extras["success"] = success
            extras["episode"] = {"final_error": float(error.mean()), "success": float(success.float().mean())}
            extras["final_observation"] = self._observe()
            obs = self.reset()
        else:
            extras["success"] = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
            obs = self._observe()
        return obs, rewards, dones, extras
