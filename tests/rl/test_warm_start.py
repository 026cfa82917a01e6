"""Warm start (``warm_start`` config section): a fine-tuning stage from another run's checkpoint."""

from __future__ import annotations

import json

import pytest
import torch

from prpd_core.errors import PrpdError
from prpd_core.rl.checkpoint import load_checkpoint, save_checkpoint
from prpd_core.rl.runner import Runner
from tests.rl.conftest import toy_config


def test_warm_start_copies_the_networks_sets_the_std_and_records_the_source(tmp_path) -> None:
    source = tmp_path / "source"
    Runner(toy_config(schedule={"max_iterations": 3}), source).train()
    saved, _ = load_checkpoint(source / "checkpoint.pt")
    cfg = toy_config(schedule={"mode": "fixed", "fixed_resolution": 20.0, "max_iterations": 1},
                     warm_start={"checkpoint": str(source / "checkpoint.pt"), "std": 0.25})
    runner = Runner(cfg, tmp_path / "tuned")
    for name, value in runner.ac.state_dict().items():
        if name == "log_std":
            assert torch.allclose(value.exp(), torch.full_like(value, 0.25))
        else:  # weights and the observation normaliser
            assert torch.equal(value, saved["actor_critic"][name]), name
    for name, value in runner.q_net.state_dict().items():
        assert torch.equal(value, saved["q_net"][name]), name
    assert runner.iteration == 0 and runner.samples == 0
    start = json.loads((tmp_path / "tuned" / "run_info.json").read_text())["starts"][0]
    record = start["warm_start"]
    assert record["source_iteration"] == 3 and record["source_samples"] > 0 and len(record["sha256"]) == 64
    assert record["loaded_std"] == pytest.approx(saved["actor_critic"]["log_std"].exp().tolist())
    assert runner.train().iterations == 1


def test_warm_start_refuses_other_networks_and_a_corrupt_file(tmp_path) -> None:
    source = tmp_path / "source"
    Runner(toy_config(schedule={"max_iterations": 1}), source).train()
    other = toy_config(policy={"hidden": [8]}, warm_start={"checkpoint": str(source / "checkpoint.pt")})
    with pytest.raises(PrpdError, match=r"other networks or task \(policy\.hidden\)"):
        Runner(other, tmp_path / "a")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(PrpdError, match="corrupt"):
        Runner(toy_config(warm_start={"checkpoint": str(tmp_path / "bad.pt")}), tmp_path / "b")
    with pytest.raises(PrpdError, match=r"warm_start\.std needs warm_start\.checkpoint"):
        toy_config(warm_start={"std": 0.3})


def test_a_checkpoint_written_before_the_warm_start_section_still_resumes(tmp_path) -> None:
    cfg = toy_config(schedule={"max_iterations": 2})
    Runner(cfg, tmp_path).train()
    path = tmp_path / "checkpoint.pt"
    payload, meta = load_checkpoint(path)
    del meta["config"]["warm_start"]  # as every run's checkpoint before 2026-12-14
    save_checkpoint(path, payload, meta)
    result = Runner(toy_config(schedule={"max_iterations": 3}), tmp_path, resume=True).train()
    assert result.iterations == 3
