"""Batched excavation environment (rsl_rl VecEnv convention) over a physics backend.

``step`` takes (N, 4) actions in [-1, 1] and returns ``(obs, rewards, dones, extras)`` as torch tensors;
environments that finish are reset automatically (see docs/contract.md, "Batched environment API").
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from prpd_core.contract import ACTION_MAX, AGENT_DT, EPISODE_STEPS, NUM_ACTIONS, NUM_OBS, WORKSPACE
from prpd_core.errors import PrpdError
from prpd_core.sim import task
from prpd_core.sim.backend import BACKENDS, make_backend
from prpd_core.sim.grounds import DEFAULT_GROUND, parse_ground
from prpd_core.sim.randomization import EpisodeParams, check_profile, sample_episode
from prpd_core.sim.rocks import parse_rock
from prpd_core.sim.scene import BucketGeometry, Scene, check_resolution_mm, generate_scene, shaped_rock_cells
from prpd_core.values import is_count, is_number

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class EnvConfig:
    """What one batched environment simulates."""

    resolution_mm: float = 50.0
    num_envs: int = 16
    dr_profile: str = "paper"
    backend: str = "newton"
    device: str = "cpu"
    seed: int = 0
    episode_steps: int = EPISODE_STEPS
    reward_floor: float = task.REWARD_FLOOR
    held_bonus: float = 0.0
    seat_offset_penalty: float = 0.0
    bucket: BucketGeometry = field(default_factory=BucketGeometry)
    """The fork; a mapping of :class:`BucketGeometry` fields (as in YAML ``env.options``) is converted."""
    rock: str = "random"
    """The rock library's spec (``prpd_core.sim.rocks``): random, box:LxWxH, mesh:PATH, paper:noN."""
    rock_density: float = 0.0
    """The rock's density [kg/m³] (e.g. 600 for the paper's wooden blocks); 0: the DR's (8,000 nominal)."""
    rock_mass: float = 0.0
    """The rock's nominal mass [kg] whatever its size, keeping the DR's spread (the paper's simulator: 1 kg);
    0: from its volume and density. Not with ``rock_density``."""
    ground: str = DEFAULT_GROUND
    """The ground library's preset (``prpd_core.sim.grounds``): silica_sand, kinetic_sand, plastic_pellets."""
    bucket_starts: list[list[float]] = field(default_factory=list)
    """Fixed bucket starts [x, y, z, pitch] (tray, m and rad), environment i taking entry i mod their count,
    instead of the nominal start plus the DR's bias; the rig protocol's are
    ``prpd_core.robot.rig_positions.bucket_starts_around()``. Each is clamped into the workspace and lifted
    above the rock, as the DR's are. [] (default): the DR's."""

    def __post_init__(self) -> None:
        if isinstance(self.bucket, Mapping):
            object.__setattr__(self, "bucket", BucketGeometry.from_params(self.bucket))

    def validated(self) -> EnvConfig:
        """Return self after checking every field, raising a one-line error naming a bad value."""
        check_resolution_mm(self.resolution_mm)
        check_profile(self.dr_profile)
        if self.backend not in BACKENDS:
            raise PrpdError(f"unknown backend {self.backend!r}; choose one of {', '.join(BACKENDS)}")
        if not is_count(self.num_envs):
            raise PrpdError(f"num_envs must be a positive integer, got {self.num_envs!r}")
        self.check_task_fields()
        spec = parse_rock(self.rock)
        if not spec.is_random:
            shaped_rock_cells(spec, self.resolution_mm * 1e-3)  # refuses a rock thinner than one cube here
        if self.backend == "pybullet":
            if self.device != "cpu":
                raise PrpdError(f"the pybullet backend runs on the CPU only, not on {self.device!r}")
        else:
            check_device(self.device)
        return self

    def check_task_fields(self) -> None:
        """Check the episode, reward and fork fields (what a run config's ``env.options`` sets)."""
        if not is_count(self.episode_steps):
            raise PrpdError(f"episode_steps must be a positive integer, got {self.episode_steps!r}")
        if not (is_number(self.reward_floor) and -1.0 <= self.reward_floor <= 0.0):
            raise PrpdError(f"reward_floor must be a number in [-1, 0] m, got {self.reward_floor!r}")
        for name, high in (("held_bonus", 1.0), ("seat_offset_penalty", 100.0)):
            value = getattr(self, name)
            if not (is_number(value) and 0.0 <= value <= high):
                raise PrpdError(f"{name} must be a number in [0, {high:g}], got {value!r}")
        BucketGeometry.from_params(self.bucket)
        parse_rock(self.rock)
        parse_ground(self.ground)
        _check_starts(self.bucket_starts)
        if not (is_number(self.rock_mass) and 0.0 <= self.rock_mass <= 100.0):
            raise PrpdError(f"rock_mass must be a number in [0, 100] kg (0: from the volume), got {self.rock_mass!r}")
        if self.rock_mass and self.rock_density:
            raise PrpdError("give rock_mass or rock_density, not both")
        if not (is_number(self.rock_density) and 0.0 <= self.rock_density <= 50_000.0):
            raise PrpdError(f"rock_density must be a number in [0, 50000] kg/m³ (0: the DR's), "
                            f"got {self.rock_density!r}")


def _check_starts(starts: object) -> None:
    if not isinstance(starts, (list, tuple)) or not all(
            isinstance(s, (list, tuple)) and len(s) == 4 and all(is_number(v) for v in s) for s in starts):
        raise PrpdError(f"bucket_starts must be a list of [x, y, z, pitch] starts, got {starts!r}")
    for s in starts:
        if not WORKSPACE.contains(np.asarray(s, dtype=float)):
            raise PrpdError(f"bucket_starts: {list(s)} is outside the workspace {WORKSPACE.low} .. {WORKSPACE.high}")


def check_device(device: str) -> str:
    """Return ``device`` if Warp and torch both know it ('cpu', 'cuda', 'cuda:N'), else raise."""
    import warp as wp

    from prpd_core.progress import quiet_warp

    quiet_warp()  # before Warp initialises: its banner and kernel-load lines only with prpd --verbose
    try:
        wp.get_device(device)
        torch.device(device)
    except (RuntimeError, ValueError) as exc:
        raise PrpdError(f"unknown or unavailable device {device!r} ({str(exc).splitlines()[0]})") from None
    return device


def checked_actions(actions: torch.Tensor | np.ndarray, num_envs: int) -> np.ndarray:
    """``actions`` as a float64 (num_envs, 4) array, or a one-line error naming the bad shape or environment."""
    a = np.asarray(actions.detach().cpu() if isinstance(actions, torch.Tensor) else actions, dtype=np.float64)
    if a.shape != (num_envs, NUM_ACTIONS):
        raise PrpdError(f"actions must have shape ({num_envs}, {NUM_ACTIONS}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = int(np.argwhere(~np.isfinite(a))[0, 0])
        raise PrpdError(f"non-finite action for environment {bad}: {a[bad].tolist()}")
    return a


class ExcavationVecEnv:
    """N rock-excavation environments at one resolution, stepped together."""

    num_obs = NUM_OBS
    num_actions = NUM_ACTIONS

    def __init__(self, config: EnvConfig):
        self.config = config.validated()
        self.num_envs = config.num_envs
        self.max_episode_length = config.episode_steps
        self.resolution_mm = float(config.resolution_mm)
        self.device = torch.device(config.device)
        self.bucket = config.bucket
        self.rng = np.random.default_rng(config.seed)
        self.backend = make_backend(config.backend, config.device, self.resolution_mm, self.bucket)
        self.rock = parse_rock(config.rock)
        self.ground = parse_ground(config.ground)
        self.bucket_starts = [np.asarray(s, dtype=float) for s in config.bucket_starts]
        if self.ground.cohesion and config.backend == "pybullet":
            log.warning("ground %s: pybullet's contacts have no cohesion; its grains are dry here (density %.0f "
                        "kg/m³, friction %g)", self.ground.name, self.ground.bulk_density, self.ground.grain_friction)
        self.episode_step = 0
        self.scenes: list[Scene] = []
        self.params: list[EpisodeParams] = []
        self._obs = self.reset()

    # ------------------------------------------------------------------ VecEnv
    def reset(self) -> torch.Tensor:
        """Start new episodes in every environment (new rock shapes and placements)."""
        self.params = [sample_episode(self.config.dr_profile, self.rng) for _ in range(self.num_envs)]
        starts = self.bucket_starts
        self.scenes = [generate_scene(self.resolution_mm, p, self.rng, self.bucket, self.rock, self.ground,
                                      self.config.rock_density, starts[i % len(starts)] if starts else None,
                                      self.config.rock_mass)
                       for i, p in enumerate(self.params)]
        self.backend.build(self.scenes)
        self.bucket_target = np.array([s.bucket_start for s in self.scenes], dtype=np.float32)
        self.episode_step = 0
        self._rock_half = np.array([s.rock_half_height for s in self.scenes])
        self._rock_start_z = self.backend.rock_pose()[0][:, 2].copy()
        self._lost_z = np.array([s.floor_z for s in self.scenes]) - task.LOST_DEPTH
        self._lost = np.zeros(self.num_envs, dtype=bool)
        self._obs = self._observe()
        return self._obs

    def get_observations(self) -> torch.Tensor:
        """The current observation (N, 8)."""
        return self._obs

    def step(self, actions: torch.Tensor | np.ndarray) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        """Apply (N, 4) actions for one agent step; returns ``(obs, rewards, dones, extras)``."""
        a = checked_actions(actions, self.num_envs)
        delta = np.clip(a, -1.0, 1.0) * ACTION_MAX
        self.bucket_target = WORKSPACE.clamp((self.bucket_target + delta).astype(np.float32))
        self.backend.step(self.bucket_target, AGENT_DT)
        self.bucket_target = self.backend.bucket_pose.astype(np.float32)  # the torque limit may hold it back
        self.episode_step += 1
        truth = self.ground_truth()
        rock_pos = truth["rock_pos"]
        if not np.all(np.isfinite(rock_pos)):
            raise PrpdError("the physics produced a non-finite rock state; lower the time step")
        succ = task.success(rock_pos, truth["rock_in_bucket"], truth["bucket_pose"], self.scenes, self.bucket)
        reward = task.reward(rock_pos[:, 2], self._rock_start_z, self.config.reward_floor)
        if self.config.held_bonus or self.config.seat_offset_penalty:
            reward = reward + task.held_shaping(succ, rock_pos, truth["bucket_pose"], truth["rock_in_bucket"],
                                                self.config.held_bonus, self.config.seat_offset_penalty)
        rewards = torch.as_tensor(reward, dtype=torch.float32, device=self.device)
        self._note_lost_rocks(rock_pos)
        done = self.episode_step >= self.max_episode_length
        dones = torch.full((self.num_envs,), done, dtype=torch.bool, device=self.device)
        extras: dict = {"time_outs": dones.clone()}
        if done:
            extras["success"] = torch.as_tensor(succ, device=self.device)
            extras["final_observation"] = self._observation(truth)
            extras["episode"] = {"success": float(succ.mean()), "final_rock_height": float(rock_pos[:, 2].mean()),
                                 "rock_lost": int(self._lost.sum())}
            self._obs = self.reset()
        else:
            extras["success"] = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
            self._obs = self._observation(truth)
        return self._obs, rewards, dones, extras

    def reseed(self, seed: int) -> None:
        """Restart the random stream of the next ``reset`` and of what follows it (scenes, DR, pushes) at ``seed``."""
        self.rng = np.random.default_rng(seed)

    def close(self) -> None:
        """Release the backend (worker processes, if any)."""
        self.backend.close()

    def _note_lost_rocks(self, rock_pos: np.ndarray) -> None:
        """Flag and log (once per episode) environments whose rock fell below the tray floor and the table."""
        new = (rock_pos[:, 2] < self._lost_z) & ~self._lost
        for i in np.flatnonzero(new):
            log.warning("env %d: rock lost at step %d (Δ%g mm, rock at %s, bucket at %s)", i, self.episode_step,
                        self.resolution_mm, np.round(rock_pos[i], 3).tolist(),
                        np.round(self.backend.bucket_pose[i], 3).tolist())
        self._lost |= new

    # ------------------------------------------------------------------ state
    def ground_truth(self) -> dict[str, np.ndarray]:
        """Noise-free state for the sim node and checks (see docs/contract.md)."""
        rock_pos, rock_quat = self.backend.rock_pose()
        bucket_pose = self.backend.bucket_pose.astype(np.float64)
        return {
            "rock_pos": rock_pos,
            "rock_quat": rock_quat,
            "bucket_pose": bucket_pose,
            "bucket_target": self.bucket_target.astype(np.float64),
            "rock_in_bucket": task.rock_in_bucket(rock_pos, bucket_pose, self._rock_half, self.bucket),
            "ground_height": np.array([s.ground_z for s in self.scenes]),
            "step": self.episode_step,
        }

    def _observe(self) -> torch.Tensor:
        return self._observation(self.ground_truth())

    def _observation(self, truth: dict[str, np.ndarray]) -> torch.Tensor:
        obs = task.observe(truth["rock_pos"], truth["rock_quat"], truth["rock_in_bucket"], truth["bucket_pose"],
                           self.params, self.rng)
        return torch.as_tensor(obs, device=self.device)

    def describe(self) -> dict:
        """Resolved configuration and scene sizes, for logs and run records."""
        return {
            **asdict(self.config),
            "particles_per_env": [len(s.soil_positions) for s in self.scenes],
            "rock_cubes_per_env": [len(s.rock_cube_offsets) for s in self.scenes],
            "agent_dt": AGENT_DT,
            "backend_settings": asdict(self.backend.settings),
        }

