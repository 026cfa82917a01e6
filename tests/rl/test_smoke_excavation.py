"""`configs/smoke.yaml` on the excavation simulator: under five minutes, learning, one shift, a loadable policy file.

Slow (about four minutes on the 2-core CPU machine); skipped when the simulator cannot be imported.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from prpd_core import contract
from prpd_core.rl.config import load_config
from prpd_core.rl.metrics import read_metrics
from prpd_core.rl.policy_file import load_policy
from prpd_core.rl.runner import Runner

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "smoke.yaml"


@pytest.mark.slow
def test_smoke_config_trains_and_shifts(tmp_path) -> None:
    pytest.importorskip("prpd_core.sim.env")
    result = Runner(load_config(CONFIG), tmp_path, progress=False).train()
    rows = read_metrics(tmp_path / "metrics.jsonl")
    assert any(r["event"] == "shift" for r in rows)
    assert rows[-1]["resolution"] == 60.0 and result.schedule["stage"] == 1
    after = [r for r in rows if r["resolution"] == 60.0]
    assert all(0.0 <= r["alpha"] <= 1.0 for r in after)
    assert all(r["success"] is not None for r in rows)  # one full episode per env per iteration
    # Learning: the reward (rock rise) and the successful episodes both grow from the first third to the last.
    third = len(rows) // 3
    first, last = rows[:third], rows[-third:]
    reward_first = sum(r["reward_per_step"] for r in first) / third
    reward_last = sum(r["reward_per_step"] for r in last) / third
    assert reward_last > reward_first + 0.003, (reward_first, reward_last)
    assert sum(r["success"] for r in last) > sum(r["success"] for r in first)
    policy = load_policy(result.policy_path)  # the contract layout: what the ROS policy node loads
    action = policy.act([0.0] * contract.NUM_OBS)
    assert action.shape == (contract.NUM_ACTIONS,) and abs(action).max() <= 1.0
