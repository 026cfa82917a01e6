"""The Newton backend's speed-ups change no result: graph replay and contact buffers sized to the scene."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from prpd_core.errors import PrpdError
from prpd_core.sim import newton_backend
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv
from prpd_core.sim.scripted import ScriptedScoop


def _scoop(resolution: float, steps: int, num_envs: int = 2, **settings) -> np.ndarray:
    """Observations of ``steps`` scripted-scoop steps (episodes of 6 steps, so resets are crossed)."""
    env = ExcavationVecEnv(EnvConfig(resolution_mm=resolution, num_envs=num_envs, dr_profile="paper", seed=3,
                                     episode_steps=6))
    env.backend.settings = dataclasses.replace(newton_backend.settings_for(resolution), **settings)
    env.reset()
    policy = ScriptedScoop(num_envs)
    obs, out = env.get_observations().numpy(), []
    for _ in range(steps):
        o, _, dones, _ = env.step(policy.act(obs))
        obs = o.numpy()
        out.append(obs.copy())
        if bool(dones.all()):
            policy.reset()
    backend = env.backend
    assert bool(backend._graphs) == backend.settings.capture  # the path under test was the one taken
    env.close()
    return np.array(out)


@pytest.mark.parametrize(("resolution", "substeps"), [(50.0, 5), (30.0, 10)])
def test_graph_replay_is_bit_identical_to_launching_every_kernel(resolution: float, substeps: int) -> None:
    replayed = _scoop(resolution, 14, capture=True, substeps=substeps)  # an odd count swaps the states
    launched = _scoop(resolution, 14, capture=False, substeps=substeps)
    assert np.array_equal(replayed, launched)


def test_an_overflowing_contact_buffer_is_an_error_not_lost_contacts() -> None:
    env = ExcavationVecEnv(EnvConfig(resolution_mm=30.0, num_envs=1, dr_profile="nominal", seed=0))
    env.backend._contact_budget = (10, 10**6)  # far fewer soft-contact slots than grains on the floor
    with pytest.raises(PrpdError, match=r"soft contact buffer overflow at Δ30 mm: \d+ contacts for 10 slots"):
        env.step(np.zeros((1, 4)))
