"""`prpd train` / `prpd eval` through their argparse registration (the Wilson interval included)."""

from __future__ import annotations

import argparse
import json

import pytest

from prpd_core import cli as prpd_cli
from prpd_core.errors import PrpdError
from prpd_core.rl import cli
from prpd_core.rl.evaluate import wilson_interval


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="prpd")
    cli.register(parser.add_subparsers(required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_registered_in_prpd_command() -> None:
    assert "prpd_core.rl.cli" in prpd_cli.COMMAND_MODULES


def test_wilson_interval_known_values() -> None:
    lo, hi = wilson_interval(90, 100)
    assert lo == pytest.approx(0.8256, abs=1e-3) and hi == pytest.approx(0.9448, abs=1e-3)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)


def test_train_then_eval(tmp_path, capsys) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "env: {task: toy, num_envs: 16}\n"
        "schedule: {ladder: [40, 20], middle_target: 0.0, final_target: 1.0, max_iterations: 3}\n"
        "ppo: {num_steps: 32, num_epochs: 1, num_mini_batches: 2}\n"
        "policy: {hidden: [16]}\ntransfer: {q_hidden: [16]}\n"
        "log: {checkpoint_interval: 1, tensorboard: true, progress: true}\n")
    out = tmp_path / "run"
    assert _run(["train", "--config", str(cfg), "--out", str(out), "--seed", "3"]) == 0
    assert "max_iterations: 3 iterations" in capsys.readouterr().out
    assert (out / "tb").is_dir()
    with pytest.raises(PrpdError, match="--resume"):
        _run(["train", "--config", str(cfg), "--out", str(out)])
    forked = tmp_path / "forked"  # the shift came at iteration 0 (middle target 0): the fork trains iterations 1-2
    assert _run(["train", "--config", str(cfg), "--out", str(forked), "--seed", "3", "--fork",
                 str(out / "shift1.pt")]) == 0
    assert (forked / "metrics.jsonl").read_text().count("\n") == 3
    assert json.loads((forked / "run_info.json").read_text())["starts"][0]["fork"]["iteration"] == 1
    with pytest.raises(PrpdError, match="--fork: no checkpoint"):
        _run(["train", "--config", str(cfg), "--out", str(tmp_path / "f2"), "--fork", str(out / "shift9.pt")])
    with pytest.raises(PrpdError, match="give one of them"):
        _run(["train", "--config", str(cfg), "--out", str(forked), "--resume", "--fork", str(out / "shift1.pt")])
    with pytest.raises(PrpdError, match=r"seed"):  # another seed is another run: not a fork
        _run(["train", "--config", str(cfg), "--out", str(tmp_path / "f3"), "--fork", str(out / "shift1.pt")])
    capsys.readouterr()
    assert _run(["eval", "--policy", str(out / "policy.npz"), "--resolution", "20", "--episodes", "20",
                 "--dr", "nominal", "--json", str(tmp_path / "e.json")]) == 0
    line = capsys.readouterr().out
    assert line.startswith("success ") and "95% CI [" in line and "/20)" in line
    with pytest.raises(PrpdError, match="episodes"):
        _run(["eval", "--policy", str(out / "policy.npz"), "--resolution", "20", "--episodes", "0"])
    with pytest.raises(PrpdError, match="task 'toy' has no option 'bucket'"):
        _run(["eval", "--policy", str(out / "policy.npz"), "--resolution", "20", "--bucket", "width=0.12"])
    (tmp_path / "junk.npz").write_bytes(b"\x00" * 64)
    with pytest.raises(PrpdError, match=r"corrupt|not a PRPD"):
        _run(["eval", "--policy", str(tmp_path / "junk.npz"), "--resolution", "20"])
    with pytest.raises(PrpdError, match="unknown key"):
        (tmp_path / "bad.yaml").write_text("schedule: {ladders: [1]}\n")
        _run(["train", "--config", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "x")])
