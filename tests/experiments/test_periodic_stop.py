"""``final_test: any_evaluation`` read off an ``evaluation`` run: the cut is the run the option makes."""

from __future__ import annotations

from prpd_core.experiments.periodic_stop import applies, as_any_evaluation, stop_index
from prpd_core.rl.config import config_from_dict
from prpd_core.rl.metrics import read_metrics
from prpd_core.rl.runner import Runner
from tests.rl.conftest import toy_config

SAME = ("iteration", "resolution", "samples", "success", "eval_success_finest", "final_test_success")


def _rows() -> list[dict]:
    """A PRPD run on 40 -> 20 with evaluations every second iteration; target 0.9."""
    return [
        {"iteration": 0, "resolution": 40.0, "samples": 10, "wall_s": 1.0},
        {"iteration": 1, "resolution": 40.0, "samples": 20, "wall_s": 2.0, "eval_success_finest": 0.95,
         "eval_resolution": 20.0},  # at the finest Δ, but trained on a coarse rung: not a stop
        {"iteration": 2, "resolution": 20.0, "samples": 30, "wall_s": 3.0, "event": "shift"},
        {"iteration": 3, "resolution": 20.0, "samples": 40, "wall_s": 4.0, "eval_success_finest": 0.85,
         "eval_resolution": 20.0},
        {"iteration": 4, "resolution": 20.0, "samples": 50, "wall_s": 5.0},
        {"iteration": 5, "resolution": 20.0, "samples": 60, "wall_s": 6.5, "eval_success_finest": 0.9,
         "eval_resolution": 20.0},
        {"iteration": 6, "resolution": 20.0, "samples": 70, "wall_s": 7.0},
    ]


def _cfg():
    return config_from_dict({"schedule": {"ladder": [40, 20], "final_target": 0.9, "final_test": "evaluation",
                                          "final_test_episodes": 32}, "log": {"eval_interval": 2, "eval_episodes": 32}})


def test_the_cut_is_the_first_evaluation_at_the_target_on_the_last_rung() -> None:
    cfg, rows = _cfg(), _rows()
    assert applies(cfg) and stop_index(rows, cfg) == 5
    summary, cut = as_any_evaluation({"wall_s": 7.5, "samples": 70, "iterations": 7, "finished": True}, rows, cfg)
    assert cut == rows[:6]
    assert summary == {"wall_s": 6.5, "samples": 60, "iterations": 6, "finished": True, "ended_by_evaluation": True}


def test_a_run_stopped_at_its_budget_reached_the_target_under_the_rule() -> None:
    cfg, rows = _cfg(), _rows()[:6]  # its budget ended at the record of the evaluation
    summary, cut = as_any_evaluation({"wall_s": 6.5, "samples": 60, "finished": False}, rows, cfg)
    assert summary["finished"] and summary["samples"] == 60 and cut == rows


def test_runs_without_such_an_evaluation_or_of_another_rule_stay_as_they_are() -> None:
    cfg, rows = _cfg(), [r for r in _rows() if r["iteration"] != 5]
    summary = {"wall_s": 7.5, "samples": 70, "finished": False}
    assert as_any_evaluation(summary, rows, cfg) == (summary, rows)
    assert not applies(config_from_dict({"log": {"eval_interval": 2}}))  # the paper's rule: no confirmations
    assert not applies(config_from_dict({"schedule": {"final_test": "evaluation"}}))  # no periodic evaluation
    assert not applies(config_from_dict({"schedule": {"final_test": "evaluation", "final_test_episodes": 100},
                                         "log": {"eval_interval": 2, "eval_episodes": 32}}))


def test_an_evaluation_run_cut_is_the_any_evaluation_run_of_the_same_seed(tmp_path) -> None:
    """Both rules on the toy task, seed 0: the option's run is the other's cut, record for record."""
    def run(rule: str) -> tuple[list[dict], object]:
        cfg = toy_config(schedule={"final_target": 0.9, "final_test": rule, "final_test_episodes": 32,
                                   "max_iterations": 40}, log={"eval_interval": 2, "eval_episodes": 32})
        result = Runner(cfg, tmp_path / rule).train()
        return read_metrics(tmp_path / rule / "metrics.jsonl"), (cfg, result)

    full, (cfg, _) = run("evaluation")
    cut = stop_index(full, cfg)
    assert cut is not None and cut < len(full) - 1, "the toy run must see its deterministic policy pass first"
    summary, expected = as_any_evaluation({"finished": True}, full, cfg)
    made, (_, result) = run("any_evaluation")
    assert [{k: r.get(k) for k in SAME} for r in made] == [{k: r.get(k) for k in SAME} for r in expected]
    assert made[-1]["event"] == "done" and made[-1]["ended_by_evaluation"]
    assert result.finished and result.samples == summary["samples"] == made[-1]["samples"]


def test_the_report_adds_the_ratio_under_the_rule_when_every_run_can_be_read_so(tmp_path) -> None:
    from prpd_core.experiments import report
    from prpd_core.experiments.spec import load_spec
    from tests.experiments.conftest import TOY_BASE, write_spec

    write_spec(tmp_path, "cut", TOY_BASE + "overlay: {schedule: {final_test: evaluation, final_target: 0.9, "
               "final_test_episodes: 32}, log: {eval_interval: 2, eval_episodes: 32}}\n"
               "runs:\n  prpd: {label: PRPD}\n  fixed20: {label: fixed, overlay: {schedule: {mode: fixed}}}\n"
               "report: {table: [runs], figure: learning_time, ratio: [fixed20, prpd]}\n")
    spec = load_spec("cut", tmp_path)
    fixed = [{**r, "resolution": 20.0} for r in _rows()]  # its one rung: the evaluation at iteration 1 ends it
    results = [report.RunResult(job, report.FINISHED, metrics=rows,
                                summary={"wall_s": 7.0, "samples": 70, "iterations": 7, "finished": True})
               for job, rows in zip(spec.jobs(tmp_path), (_rows(), fixed), strict=True)]
    lines = report.ratio_lines(spec, results)
    assert "- training time to the final target: **1.00x** (no interval: a group has one seed)" in lines
    cut = lines.index("### Had a periodic evaluation at the target also ended the run")
    assert "Cut: fixed20/seed0, prpd/seed0." in lines[cut + 2]
    assert f"- training time to the final target: **{2.0 / 6.5:.2f}x** (no interval: a group has one seed)" in lines
    assert "- samples to the final target: **0.33x** (no interval: a group has one seed)" in lines
    paper_rule = [report.RunResult(r.job, r.state, metrics=r.metrics, summary=r.summary) for r in results]
    for r in paper_rule:
        r.job.config.schedule.final_test = "iteration"
    assert not any(line.startswith("### Had a periodic") for line in report.ratio_lines(spec, paper_rule))
