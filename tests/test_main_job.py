"""``prpd main`` (what ``make run`` runs): training, then trials through the ROS nodes with bags."""

import json
import os
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest
import yaml

from prpd_core.main_job import load_job_config
from prpd_core.rl.policy_file import load_policy

PRPD = [sys.executable, "-m", "prpd_core.cli"]


def test_embedded_default_is_a_valid_prpd_config_with_a_shift():
    cfg = load_job_config(None)
    cfg.validate()
    assert cfg.schedule.mode == "prpd" and len(cfg.schedule.ladder) >= 2
    assert cfg.env.task == "excavation" and cfg.env.dr_profile == "paper"
    assert 0 < cfg.schedule.max_wall_s <= 15 * 60  # the job must finish in about 20 minutes


def test_missing_policy_is_one_line_error(tmp_path):
    proc = subprocess.run([*PRPD, "main", "--policy", str(tmp_path / "nope.npz"), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "nope.npz" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_main_job_trains_then_records_one_bag_per_trial(tmp_path):
    cfg = yaml.safe_load(resources.files("prpd_core.data").joinpath("main_job.yaml").read_text())
    cfg["env"]["num_envs"] = 8
    cfg["schedule"].update(ladder=[70, 60], middle_target=0.0, max_wall_s=40, max_iterations=3)
    cfg["log"]["progress"] = False
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "main"
    proc = subprocess.run([*PRPD, "main", "--config", str(config), "--out", str(out), "--trials", "2"],
                          capture_output=True, text=True, timeout=1200, env=os.environ.copy())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    job = json.loads((out / "main_summary.json").read_text())
    assert job["training"]["iterations"] >= 1 and (out / "train" / "policy.npz").is_file()
    bags = json.loads((Path(job["evaluation"]) / "summary.json").read_text())["bags"]
    assert len(bags) == 2 and all(os.path.isdir(b) for b in bags)
    assert "success" in proc.stdout and bags[0] in proc.stdout
    # The sim node simulated the fork the policy was trained on, and `prpd eval` can swap it.
    trained = load_policy(out / "train" / "policy.npz").metadata["config"]["env"]["params"]["bucket"]
    summary = json.loads((Path(job["evaluation"]) / "summary.json").read_text())
    assert summary["bucket"] == trained
    record = tmp_path / "narrow.json"
    proc = subprocess.run([*PRPD, "eval", "--policy", str(out / "train" / "policy.npz"), "--resolution", "70",
                           "--episodes", "2", "--bucket", "width=0.12", "--bucket", "tine_count=5",
                           "--json", str(record)], capture_output=True, text=True, timeout=600, env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "fork 120 mm / 5 tines" in proc.stdout
    assert json.loads(record.read_text())["bucket"] == {**trained, "width": 0.12, "tine_count": 5}
