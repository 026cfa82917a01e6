"""Config system: the shipped YAMLs load; unknown keys and bad values are clear one-line errors."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from prpd_core.errors import PrpdError
from prpd_core.rl.config import config_from_dict, load_config

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize("name", sorted(p.name for p in CONFIGS.glob("*.yaml")))
def test_shipped_configs_load(name: str) -> None:
    cfg = load_config(CONFIGS / name)
    assert cfg.schedule.resolutions() == sorted(cfg.schedule.resolutions(), reverse=True)


def test_lstm_cpu_config_differs_from_the_mlp_one_only_in_the_network() -> None:
    mlp, lstm = load_config(CONFIGS / "prpd_cpu.yaml").to_dict(), load_config(CONFIGS / "prpd_cpu_lstm.yaml").to_dict()
    assert lstm["policy"]["arch"] == "lstm" and mlp["policy"]["arch"] == "mlp"
    assert {k: v for k, v in lstm.items() if k != "policy"} == {k: v for k, v in mlp.items() if k != "policy"}


def test_paper_parameters() -> None:
    cfg = load_config(CONFIGS / "prpd_paper.yaml")
    assert cfg.schedule.ladder == [70, 60, 50, 40, 30, 20, 10]
    assert (cfg.env.num_envs, cfg.ppo.num_steps) == (128, 128)
    assert (cfg.ppo.num_mini_batches, cfg.ppo.num_epochs) == (64, 8)
    assert (cfg.transfer.alpha0, cfg.transfer.c3, cfg.transfer.c4) == (2.0, 0.5, 1.0)
    assert cfg.schedule.final_target == 0.95 and cfg.ppo.gamma == 0.99


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"env": {"tsak": "toy"}}, "unknown key 'env.tsak'"),
        ({"learning_rate": 1}, "unknown key 'learning_rate'"),
        ({"env": {"task": "pendulum"}}, "env.task: unknown task 'pendulum'"),
        ({"schedule": {"ladder": [10, 70]}}, "strictly decreasing"),
        ({"schedule": {"middle_target": 1.5}}, "middle_target must be in"),
        ({"ppo": {"num_epochs": "eight"}}, "ppo.num_epochs must be int"),
        ({"ppo": {"num_epochs": 0}}, "ppo.num_epochs must be > 0"),
        ({"transfer": {"alpha": "greedy"}}, "transfer.alpha"),
        ({"transfer": {"alpha": 2.0}}, "transfer.alpha must be in"),
        ({"policy": {"arch": "gru"}}, "policy.arch"),
        ({"ppo": True}, "must be a mapping"),
        ({"offpolicy": {"target_entropy_per_action": float("nan")}}, "target_entropy_per_action must be finite"),
        ({"policy": {"arch": "lstm"}, "env": {"num_envs": 4}, "ppo": {"num_mini_batches": 8}}, "lstm"),
        ({"schedule": {"final_test": "periodic"}}, "schedule.final_test must be one of"),
        ({"schedule": {"final_test": "any_evaluation"}}, "needs a periodic evaluation (log.eval_interval > 0)"),
        ({"schedule": {"final_test": "any_evaluation", "ladder": [70, 30]},
          "log": {"eval_interval": 10, "eval_resolution": 70}}, "at the finest Δ30 (log.eval_resolution), not Δ70"),
        ({"schedule": {"final_test": "any_evaluation", "final_test_episodes": 100},
          "log": {"eval_interval": 10, "eval_episodes": 50}}, "log.eval_episodes >= schedule.final_test_episodes"),
    ],
)
def test_bad_configs_are_clear_errors(data: dict, message: str) -> None:
    with pytest.raises(PrpdError, match=re.escape(message)) as info:
        config_from_dict(data)
    assert "\n" not in str(info.value)


def test_constant_alpha_and_fixed_mode() -> None:
    cfg = config_from_dict({"transfer": {"alpha": 1}, "schedule": {"mode": "fixed", "ladder": [70, 30]}})
    assert cfg.transfer.alpha == 1.0 and cfg.schedule.resolutions() == [30.0]
    cfg = config_from_dict({"schedule": {"mode": "fixed", "fixed_resolution": 50}})
    assert cfg.schedule.resolutions() == [50.0]


def test_yaml_errors(tmp_path) -> None:
    (tmp_path / "bad.yaml").write_text("env: [unclosed\n")
    with pytest.raises(PrpdError, match="not valid YAML"):
        load_config(tmp_path / "bad.yaml")
    with pytest.raises(PrpdError, match="cannot read"):
        load_config(tmp_path / "missing.yaml")


def test_excavation_runs_record_the_fork_they_train_on() -> None:
    """The resolved config names the whole fork, the given fields over the defaults; a bad one is refused."""
    cfg = config_from_dict({"env": {"task": "excavation", "options": {"bucket": {"width": 0.12, "tine_count": 5}}}})
    fork = cfg.to_dict()["env"]["options"]["bucket"]
    assert (fork["width"], fork["tine_count"], fork["tine_length"]) == (0.12, 5, 0.12)
    assert "bucket" in config_from_dict({"env": {"task": "excavation"}}).to_dict()["env"]["options"]
    assert "bucket" not in config_from_dict({"env": {"task": "toy"}}).to_dict()["env"]["options"]
    with pytest.raises(PrpdError, match=r"env\.options: bucket\.width") as info:
        config_from_dict({"env": {"task": "excavation", "options": {"bucket": {"width": -1}}}})
    assert "\n" not in str(info.value)


def test_env_options_are_typed_by_the_task_and_checked_at_load() -> None:
    toy = config_from_dict({"env": {"task": "toy", "options": {"episode_steps": 8, "target_range": [0.3, 0.7]}}})
    assert toy.env.options.episode_steps == 8 and toy.env.options.target_range == (0.3, 0.7)
    with pytest.raises(PrpdError, match=r"unknown key 'env\.options\.held_bonus'"):
        config_from_dict({"env": {"task": "toy", "options": {"held_bonus": 0.1}}})
    with pytest.raises(PrpdError, match=r"env\.options\.held_bonus must be float"):
        config_from_dict({"env": {"task": "excavation", "options": {"held_bonus": "lots"}}})
    with pytest.raises(PrpdError, match=r"env\.options: held_bonus must be a number in \[0, 1\]"):
        config_from_dict({"env": {"task": "excavation", "options": {"held_bonus": 2.0}}})
    legacy = config_from_dict({"env": {"task": "excavation", "params": {"held_bonus": 0.2}}})  # the former name
    assert legacy.env.options.held_bonus == 0.2
    with pytest.raises(PrpdError, match="unknown task 'digging'"):
        config_from_dict({"env": {"task": "digging"}})
    with pytest.raises(PrpdError, match="cannot import no_such_pkg"):
        config_from_dict({"env": {"task": "no_such_pkg.tasks:TASK"}})


def test_a_config_overlays_its_base(tmp_path) -> None:
    (tmp_path / "base.yaml").write_text("seed: 3\nenv: {task: toy, num_envs: 8}\nschedule: {ladder: [40, 20]}\n")
    (tmp_path / "mid.yaml").write_text("base: base.yaml\nenv: {num_envs: 16}\n")
    (tmp_path / "top.yaml").write_text("base: mid.yaml\nschedule: {ladder: [30]}\n")
    cfg = load_config(tmp_path / "top.yaml")
    assert (cfg.seed, cfg.env.task, cfg.env.num_envs, cfg.schedule.ladder) == (3, "toy", 16, [30.0])
    (tmp_path / "loop.yaml").write_text("base: loop2.yaml\n")
    (tmp_path / "loop2.yaml").write_text("base: loop.yaml\n")
    with pytest.raises(PrpdError, match="leads back to itself"):
        load_config(tmp_path / "loop.yaml")
    (tmp_path / "nobase.yaml").write_text("base: missing.yaml\n")
    with pytest.raises(PrpdError, match=r"cannot read config .*missing\.yaml"):
        load_config(tmp_path / "nobase.yaml")


def test_the_cpu_variants_are_overlays_of_the_cpu_run() -> None:
    cpu = load_config(CONFIGS / "prpd_cpu.yaml").to_dict()
    finetune = load_config(CONFIGS / "prpd_cpu_finetune.yaml").to_dict()
    assert finetune["ppo"] == cpu["ppo"] and finetune["env"] == cpu["env"]
    assert finetune["schedule"]["mode"] == "fixed" and finetune["warm_start"]["std"] == 0.3
    history = load_config(CONFIGS / "prpd_cpu_history.yaml").to_dict()
    assert history["policy"]["obs_history"] == 4 and history["warm_start"]["std"] == 0.3
