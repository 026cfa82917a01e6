"""The runner on the toy task: PRPD learns and shifts, resume after a kill, LSTM / Mix / fixed variants."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from prpd_core.errors import PrpdError
from prpd_core.rl.checkpoint import load_checkpoint
from prpd_core.rl.metrics import read_metrics
from prpd_core.rl.policy_file import PolicyFileError, load_policy
from prpd_core.rl.runner import Runner
from prpd_core.toy import LAYOUT as TOY_LAYOUT
from tests.rl.conftest import toy_config

REPO = Path(__file__).resolve().parents[2]


def test_prpd_on_toy_learns_and_shifts(tmp_path) -> None:
    """Integration: PRPD on the heat rod, seed 0; success rises, >= 1 shift, a loadable policy file."""
    cfg = toy_config(log={"eval_interval": 5, "eval_episodes": 32})
    result = Runner(cfg, tmp_path).train()
    assert result.finished and result.stop_reason == "finished"
    rows = read_metrics(tmp_path / "metrics.jsonl")
    shifts = [r for r in rows if r["event"] == "shift"]
    assert len(shifts) == 1 and shifts[0]["resolution"] == 40.0
    assert rows[-1]["resolution"] == 20.0 and rows[-1]["success"] >= 0.8
    assert rows[0]["success"] < 0.3  # it had to learn
    after = [r for r in rows if r["stage"] == 1 and r["resolution"] == 20.0]
    assert all(0.0 <= r["alpha"] <= 1.0 for r in after)
    assert all(r["alpha"] == 0.0 for r in rows[: len(rows) - len(after)])  # no pi_prev at the first rung
    for key in ("samples", "time_sim_s", "time_update_s", "kl_mixture", "q", "surrogate", "value", "wall_s"):
        assert key in rows[-1]
    assert any("eval_success_finest" in r for r in rows)
    policy = load_policy(result.policy_path, expected_layout=TOY_LAYOUT)
    assert policy.metadata["schedule"]["stage"] == 1 and policy.metadata["seed"] == 0
    assert set(policy.metadata["final_success_per_resolution"]) == {"40.0", "20.0"}
    assert policy.metadata["code_version"]
    with pytest.raises(PolicyFileError, match="layout"):  # the ROS node's default: excavation layout
        load_policy(result.policy_path)
    info = json.loads((tmp_path / "run_info.json").read_text())
    assert {"python", "torch", "git_commit", "cpu_model", "cpu_capability"} <= set(info["starts"][0]["versions"])
    assert (tmp_path / "config.yaml").exists()


class KilledError(Exception):  # stands in for SIGKILL inside the process
    pass


def test_resume_restores_scheduler_state(tmp_path) -> None:
    """An interruption after iteration 7 (checkpoint every 3) resumes at 6 with the saved scheduler."""
    cfg = toy_config(schedule={"middle_target": 0.3, "max_iterations": 12}, log={"checkpoint_interval": 3})
    runner = Runner(cfg, tmp_path)
    original = runner._iterate

    def dying(storage):
        if runner.iteration == 7:
            raise KilledError
        return original(storage)

    runner._iterate = dying
    with pytest.raises(KilledError):
        runner.train()
    _, meta = load_checkpoint(tmp_path / "checkpoint.pt")
    saved = meta["scheduler"]
    before = read_metrics(tmp_path / "metrics.jsonl")
    assert len(before) == 7
    # checkpoints every 3 iterations and at every shift: the latest one is the one on disk
    shifts = [r["iteration"] + 1 for r in before if r["event"] == "shift"]
    assert meta["iteration"] == max([6, *shifts])
    assert saved["stage"] == len(shifts)
    resumed = Runner(cfg, tmp_path, resume=True)
    assert resumed.iteration == meta["iteration"]
    assert resumed.scheduler.state_dict() == saved
    assert resumed.learner.prev is not None or saved["stage"] == 0
    rows = read_metrics(tmp_path / "metrics.jsonl")
    assert [r["iteration"] for r in rows] == list(range(meta["iteration"]))
    result = resumed.train()
    rows = read_metrics(tmp_path / "metrics.jsonl")
    assert [r["iteration"] for r in rows] == list(range(result.iterations))
    assert result.iterations > meta["iteration"]


def _long_toy_config(tmp_path: Path) -> Path:
    """A tiny toy run that would go on for 400 iterations, checkpointing every 2: for killing mid-run."""
    path = tmp_path / "toy.yaml"
    path.write_text(
        "env: {task: toy, num_envs: 16}\n"
        "schedule: {ladder: [40, 20], middle_target: 0.99, final_target: 0.99, max_iterations: 400}\n"
        "ppo: {num_steps: 32, num_epochs: 1, num_mini_batches: 2}\n"
        "policy: {hidden: [16]}\ntransfer: {q_hidden: [16]}\n"
        "log: {checkpoint_interval: 2, tensorboard: false, progress: false}\n")
    return path


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_leaves_the_last_checkpoints_policy_file(tmp_path, sig) -> None:
    """SIGINT (Ctrl-C) or SIGTERM of `prpd train`: exit 130, policy.npz from the last checkpoint, resumable."""
    cfg_path = _long_toy_config(tmp_path)
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    argv = [sys.executable, "-m", "prpd_core.cli", "train", "--config", str(cfg_path), "--out", str(out)]
    proc = subprocess.Popen(argv, env=env, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not (out / "checkpoint.pt").exists():
        time.sleep(0.1)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "continue with --resume" in err, err
    _, meta = load_checkpoint(out / "checkpoint.pt")
    policy = load_policy(out / "policy.npz", expected_layout=TOY_LAYOUT)
    assert policy.metadata["iterations"] == meta["iteration"]


def test_resume_after_sigkill(tmp_path) -> None:
    """A real SIGKILL of `prpd train` mid-run; `--resume` continues from the checkpoint."""
    cfg_path = _long_toy_config(tmp_path)
    out = tmp_path / "run"
    script = ("import sys; from prpd_core.rl import cli; import argparse; p = argparse.ArgumentParser(); "
              "s = p.add_subparsers(); cli.register(s); a = p.parse_args(sys.argv[1:]); a.func(a)")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    argv = [sys.executable, "-c", script, "train", "--config", str(cfg_path), "--out", str(out)]
    proc = subprocess.Popen(argv, env=env, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline and not (out / "metrics.jsonl").exists():
        time.sleep(0.2)
    while time.time() < deadline:
        if (out / "metrics.jsonl").exists() and len(read_metrics(out / "metrics.jsonl")) >= 5:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _, meta = load_checkpoint(out / "checkpoint.pt")
    done = len(read_metrics(out / "metrics.jsonl"))
    assert done - meta["iteration"] <= 2  # lost at most checkpoint_interval iterations
    from prpd_core.rl.config import load_config

    resumed = Runner(load_config(cfg_path), out, resume=True)
    assert resumed.scheduler.state_dict() == meta["scheduler"] and resumed.iteration == meta["iteration"]


def test_resume_refuses_corrupt_checkpoint_and_other_config(tmp_path) -> None:
    cfg = toy_config(schedule={"max_iterations": 2})
    Runner(cfg, tmp_path).train()
    with pytest.raises(PrpdError, match=r"config differs .* in ppo\.learning_rate;"):
        Runner(toy_config(schedule={"max_iterations": 2}, ppo={"learning_rate": 1e-2}), tmp_path, resume=True)
    raw = (tmp_path / "checkpoint.pt").read_bytes()
    (tmp_path / "checkpoint.pt").write_bytes(raw[: len(raw) // 3])
    with pytest.raises(PrpdError, match="corrupt"):
        Runner(cfg, tmp_path, resume=True)
    with pytest.raises(PrpdError, match="no checkpoint"):
        Runner(cfg, tmp_path / "empty", resume=True)


def test_resume_may_extend_the_budget(tmp_path) -> None:
    """A stopped run continues with a larger max_iterations; the change is recorded in run_info.json."""
    Runner(toy_config(schedule={"max_iterations": 3}), tmp_path).train()
    policy = (tmp_path / "policy.npz").read_bytes()
    runner = Runner(toy_config(schedule={"max_iterations": 5}), tmp_path, resume=True)
    assert not (tmp_path / "summary.json").exists()  # not finished while it trains on (a driver reads it so)
    assert (tmp_path / "policy.npz").read_bytes() == policy  # the run's own policy so far stays
    result = runner.train()
    assert result.iterations == 5
    assert json.loads((tmp_path / "summary.json").read_text())["iterations"] == 5
    assert [r["iteration"] for r in read_metrics(tmp_path / "metrics.jsonl")] == list(range(5))
    starts = json.loads((tmp_path / "run_info.json").read_text())["starts"]
    assert "budget_change" not in starts[0]
    assert starts[1]["budget_change"] == {"max_iterations": [3, 5]}
    assert starts[1]["previous_summary"]["iterations"] == 3


@pytest.mark.parametrize("budget, reason", [({"max_iterations": 3}, "max_iterations"),
                                            ({"max_wall_s": 1e-6}, "max_wall_s")])
def test_a_run_resumed_at_its_budget_ends_without_another_iteration(tmp_path, budget, reason) -> None:
    """A run stopped between its budget's checkpoint and its summary resumes, trains nothing more and ends."""
    cfg = toy_config(schedule=budget)
    first = Runner(cfg, tmp_path).train()
    (tmp_path / "summary.json").unlink()
    result = Runner(cfg, tmp_path, resume=True).train()
    assert (result.iterations, result.samples, result.stop_reason) == (first.iterations, first.samples, reason)
    assert [r["iteration"] for r in read_metrics(tmp_path / "metrics.jsonl")] == list(range(first.iterations))
    assert json.loads((tmp_path / "summary.json").read_text())["stop_reason"] == reason


def test_a_fresh_start_in_an_old_runs_folder_keeps_none_of_its_results(tmp_path) -> None:
    """An archived run (summary and policy, no checkpoint) whose budget was raised trains again from 0: its
    summary and policy go at the start, and this start's record says what they were."""
    Runner(toy_config(schedule={"max_iterations": 2}), tmp_path).train()
    (tmp_path / "checkpoint.pt").unlink()
    Runner(toy_config(schedule={"max_iterations": 3}), tmp_path)
    assert not (tmp_path / "summary.json").exists() and not (tmp_path / "policy.npz").exists()
    start = json.loads((tmp_path / "run_info.json").read_text())["starts"][-1]
    assert start["iteration"] == 0 and start["previous_summary"]["iterations"] == 2
    assert len(start["previous_policy_sha256"]) == 64


def test_lstm_variant_runs_and_round_trips(tmp_path) -> None:
    cfg = toy_config(policy={"arch": "lstm", "lstm_size": 16, "hidden": [16]},
                     schedule={"middle_target": 0.0, "max_iterations": 3})
    result = Runner(cfg, tmp_path).train()
    rows = read_metrics(tmp_path / "metrics.jsonl")
    assert rows[0]["event"] == "shift" and rows[1]["alpha"] >= 0.0  # PRPD terms active with the LSTM
    assert result.iterations == 3
    pol = load_policy(result.policy_path, expected_layout=TOY_LAYOUT)
    assert pol.recurrent and pol.act([0.1, 0.5, 0.2, 0.0]).shape == (1,)


def test_lstm_sequence_matches_step_by_step() -> None:
    from prpd_core.rl.networks import ActorCritic

    torch.manual_seed(0)
    ac = ActorCritic(3, 1, "lstm", (8,), lstm_size=5)
    obs = torch.randn(6, 2, 3)
    dones = torch.zeros(6, 2, dtype=torch.bool)
    dones[2, 0] = dones[4, 1] = True
    seq, _ = ac.features_seq(obs, ac.initial_hidden(2), dones)
    h = ac.initial_hidden(2)
    for t in range(6):
        step, h = ac.features(obs[t], h)
        assert torch.allclose(step, seq[t], atol=1e-6)
        keep = (~dones[t]).float().view(1, -1, 1)
        h = (h[0] * keep, h[1] * keep)


def test_mix_fixed_and_constant_alpha_variants(tmp_path) -> None:
    mix = Runner(toy_config(schedule={"mode": "mix", "max_iterations": 2}), tmp_path / "mix").train()
    rows = read_metrics(tmp_path / "mix" / "metrics.jsonl")
    assert {"success_res_40", "success_res_20"} <= set(rows[0]) and mix.iterations == 2
    fixed = Runner(toy_config(schedule={"mode": "fixed", "max_iterations": 2}), tmp_path / "fixed").train()
    assert read_metrics(tmp_path / "fixed" / "metrics.jsonl")[0]["resolution"] == 20.0
    assert fixed.schedule["ladder"] == [20.0]
    const = toy_config(schedule={"middle_target": 0.0, "max_iterations": 3}, transfer={"alpha": 0.25})
    Runner(const, tmp_path / "const").train()
    rows = read_metrics(tmp_path / "const" / "metrics.jsonl")
    assert rows[0]["alpha"] == 0.0 and rows[1]["alpha"] == pytest.approx(0.25) and rows[1]["kl_mixture"] > 0


def test_export_writes_the_checkpoints_policy_without_touching_the_run(tmp_path) -> None:
    from prpd_core.rl.runner import export_checkpoint

    result = Runner(toy_config(schedule={"middle_target": 0.0, "max_iterations": 3}), tmp_path).train()
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    exported = load_policy(export_checkpoint(tmp_path, tmp_path / "exported" / "p.npz"), expected_layout=TOY_LAYOUT)
    written = load_policy(result.policy_path, expected_layout=TOY_LAYOUT)
    obs = torch.rand(5, 4).numpy()
    assert (exported.act_batch(obs) == written.act_batch(obs)).all()
    assert exported.metadata["iterations"] == 3 and exported.metadata["schedule"]["stage"] == 1
    assert before == {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    with pytest.raises(PrpdError, match="no checkpoint"):
        export_checkpoint(tmp_path / "empty", tmp_path / "q.npz")


def test_periodic_evaluation_runs_where_log_eval_resolution_says(tmp_path):
    from prpd_core import api

    base = {"env": {"task": "toy", "num_envs": 8},
            "schedule": {"mode": "fixed", "fixed_resolution": 40, "ladder": [40, 20], "max_iterations": 2},
            "ppo": {"num_steps": 32, "num_epochs": 1, "num_mini_batches": 2}, "policy": {"hidden": [16]},
            "transfer": {"q_hidden": [16]},
            "log": {"eval_interval": 1, "eval_episodes": 8, "tensorboard": False, "progress": False}}
    own = api.train(base, tmp_path / "own")
    assert [m["eval_resolution"] for m in own.metrics] == [40.0, 40.0]  # default: the rung it trains on
    finest = api.train(api.config(base, log={"eval_resolution": 20}), tmp_path / "finest")
    assert [m["eval_resolution"] for m in finest.metrics] == [20.0, 20.0]
    assert {m["resolution"] for m in finest.metrics} == {40.0}


def test_final_test_evaluation_confirms_the_training_success_before_the_run_ends(tmp_path):
    from prpd_core import api

    cfg = {"env": {"task": "toy", "num_envs": 16},
           "schedule": {"ladder": [40, 20], "middle_target": 0.0, "final_target": 0.0, "max_iterations": 3,
                        "final_test": "evaluation", "final_test_episodes": 16},
           "ppo": {"num_steps": 32, "num_epochs": 1, "num_mini_batches": 2}, "policy": {"hidden": [16]},
           "transfer": {"q_hidden": [16]}, "log": {"tensorboard": False, "progress": False}}
    run = api.train(cfg, tmp_path / "run")
    assert [m["event"] for m in run.metrics] == ["shift", "done"]
    assert "final_test_success" not in run.metrics[0] and 0.0 <= run.metrics[1]["final_test_success"] <= 1.0
    assert run.metrics[1]["time_final_test_s"] > 0


def test_auto_interval_probes_finer_rungs_at_a_shift(tmp_path):
    from prpd_core import api

    cfg = {"env": {"task": "toy", "num_envs": 16},
           "schedule": {"ladder": [40, 30, 25, 20], "middle_target": 0.0, "final_target": 1.0, "max_iterations": 2,
                        "auto_interval": True, "probe_episodes": 16},
           "ppo": {"num_steps": 32, "num_epochs": 1, "num_mini_batches": 2}, "policy": {"hidden": [16]},
           "transfer": {"q_hidden": [16]}, "log": {"tensorboard": False, "progress": False}}
    run = api.train(cfg, tmp_path / "run")
    assert [m["resolution"] for m in run.metrics] == [40.0, 20.0]  # every probe passes a middle target of 0
    assert [p[0] for p in run.metrics[0]["probes"]] == [30.0, 25.0]
