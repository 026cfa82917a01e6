"""Forking a variant from its baseline's first shift: the fork is the variant's run from scratch, row for row,
evaluations included; a config that parts before the shift, or a checkpoint not written at one, is refused;
each deterministic evaluation draws from its own seed, through ``reseed`` or a new env."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from prpd_core.errors import PrpdError
from prpd_core.rl.config import RunConfig
from prpd_core.rl.envs import VecEnv, make_env_factory
from prpd_core.rl.fork import shift_checkpoint, shift_checkpoints
from prpd_core.rl.metrics import read_metrics
from prpd_core.rl.runner import CHECKPOINT, Runner, evaluation_seed
from tests.rl.conftest import toy_config

TIMINGS = ("wall_s", "load_1m", "cpu_steal")


def _config(ladder: tuple[float, ...] = (40, 20), **transfer: float) -> RunConfig:
    """PRPD on the toy with a periodic evaluation every 5 iterations; its first shift comes at iteration 13."""
    return toy_config(schedule={"ladder": list(ladder), "final_target": 0.95, "max_iterations": 40},
                      transfer={"q_hidden": [32, 32], **transfer}, log={"eval_interval": 5, "eval_episodes": 16})


def _untimed(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMINGS and not k.startswith("time_")} for r in rows]


def test_a_variant_forked_at_its_baselines_first_shift_is_its_run_from_scratch(tmp_path: Path) -> None:
    Runner(_config(), tmp_path / "baseline").train()
    base_rows = read_metrics(tmp_path / "baseline" / "metrics.jsonl")
    shift = shift_checkpoint(tmp_path / "baseline", 1)
    assert len(shift_checkpoints(tmp_path / "baseline")) == len([r for r in base_rows if r["event"] == "shift"]) >= 1
    first = next(r["iteration"] for r in base_rows if r["event"] == "shift") + 1
    for name, variant in (("alpha0", {"alpha": 0.0}), ("c3", {"c3": 2.0}), ("ladder", {"ladder": (40, 30, 20)})):
        scratch = Runner(_config(**variant), tmp_path / f"{name}_scratch").train()
        forked = Runner(_config(**variant), tmp_path / f"{name}_fork", fork=shift).train()
        rows = read_metrics(tmp_path / f"{name}_fork" / "metrics.jsonl")
        assert _untimed(rows) == _untimed(read_metrics(tmp_path / f"{name}_scratch" / "metrics.jsonl"))
        assert (forked.iterations, forked.samples, forked.finished) == (scratch.iterations, scratch.samples,
                                                                        scratch.finished)
        assert _untimed(rows[first:]) != _untimed(base_rows[first:])  # the variant does part from the baseline
        assert any("eval_success_finest" in r for r in rows[first:])  # and its evaluations agree after the fork
        assert rows[:first] == base_rows[:first]  # the shared iterations, their timings too
        assert forked.wall_s > rows[first - 1]["wall_s"]  # whose time counts in the fork's
        start = json.loads((tmp_path / f"{name}_fork" / "run_info.json").read_text())["starts"][0]
        assert start["fork"]["iteration"] == first and start["fork"]["stage"] == 1
        assert start["fork"]["differing"] == [("schedule." if name == "ladder" else "transfer.") + next(iter(variant))]
    assert [r["resolution"] for r in rows[first:first + 1]] == [30.0]  # the ladder fork's second rung is its own


def test_a_fork_is_refused_where_the_config_parts_before_the_shift_or_the_checkpoint_is_no_shifts(
        tmp_path: Path) -> None:
    Runner(_config(), tmp_path / "baseline").train()
    with pytest.raises(PrpdError, match=r"transfer\.c4; a fork may change only"):
        Runner(_config(c4=4.0), tmp_path / "c4", fork=shift_checkpoint(tmp_path / "baseline", 1))
    for ladder in ((30, 20), (40, 30)):  # another first rung, or another last (the periodic evaluations' Δ)
        with pytest.raises(PrpdError, match=r"schedule\.ladder; a fork may change only"):
            Runner(_config(ladder), tmp_path / "ladder", fork=shift_checkpoint(tmp_path / "baseline", 1))
    with pytest.raises(PrpdError, match="not written at a run's first shift"):
        Runner(_config(alpha=0.0), tmp_path / "last", fork=tmp_path / "baseline" / CHECKPOINT)
    Runner(toy_config(schedule={"max_iterations": 2}), tmp_path / "baseline").train()  # a fresh run in the folder
    assert shift_checkpoints(tmp_path / "baseline") == []  # keeps none of the old run's shift checkpoints


def test_each_evaluation_draws_from_its_own_seed_reseeding_its_env_or_building_one(tmp_path: Path) -> None:
    """The toy's env has ``reseed``: one evaluation env, reseeded per evaluation. A plug-in task's env without it
    (tests/rl/plugin_tasks.py's padded heat rod) is built anew for each evaluation, from that evaluation's seed."""
    want = [evaluation_seed(0, k, "evaluation") for k in (3, 6)]
    for task, options, builds in (("toy", {}, [want[0]]), ("tests.rl.plugin_tasks:make_env", {"extra_obs": 1}, want)):
        cfg = toy_config(env={"task": task, "options": options}, schedule={"max_iterations": 6},
                         log={"eval_interval": 3, "eval_episodes": 16})
        make = make_env_factory(cfg.env)
        seeds: list[int] = []

        def counting(resolution: float, num_envs: int, seed: int, make=make, seeds=seeds) -> VecEnv:
            if num_envs == 16:  # the evaluation envs (training has 32)
                seeds.append(seed)
            return make(resolution, num_envs, seed)

        Runner(cfg, tmp_path / task, make_env=counting).train()
        assert seeds == builds, task
