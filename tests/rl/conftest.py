"""Shared fixtures of the trainer tests: one torch thread (the machine has 2 shared cores), toy configs."""

from __future__ import annotations

import pytest
import torch

from prpd_core.rl.config import RunConfig, config_from_dict

torch.set_num_threads(1)


def toy_config(**overrides: dict) -> RunConfig:
    """A small toy-task config; ``overrides`` replace whole sections' keys, e.g. schedule={...}."""
    data: dict = {
        "seed": 0,
        "env": {"task": "toy", "num_envs": 32, "dr_profile": "paper"},
        "schedule": {"mode": "prpd", "ladder": [40, 20], "middle_target": 0.6, "final_target": 0.8,
                     "max_iterations": 60},
        "ppo": {"num_steps": 32, "num_epochs": 4, "num_mini_batches": 4, "learning_rate": 1e-3},
        "transfer": {"q_hidden": [32, 32]},
        "policy": {"arch": "mlp", "hidden": [32, 32], "init_std": 0.5},
        "log": {"checkpoint_interval": 5, "eval_interval": 0, "tensorboard": False, "progress": False},
    }
    for section, values in overrides.items():
        if isinstance(values, dict):
            data.setdefault(section, {}).update(values)
        else:
            data[section] = values
    return config_from_dict(data)


@pytest.fixture
def make_toy_config():
    return toy_config
