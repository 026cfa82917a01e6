"""Time and samples to target under ``schedule.final_test: any_evaluation``, read off runs of ``evaluation``.

``any_evaluation`` adds one way to stop to ``evaluation``: a periodic evaluation on the last rung at or above the
final target ends the run. It changes nothing before that evaluation, so a run made under ``evaluation`` is, up to
its first such evaluation, the run ``any_evaluation`` would have made with the same seed and config, and there
it would have stopped. Cutting the run's metrics at that record gives its time (the record's ``wall_s``, the
evaluation included) and samples to target under the other rule, exactly and without training again.
"""

from __future__ import annotations

from prpd_core.rl.config import RunConfig, periodic_final_test_problem

RULES = ("evaluation", "any_evaluation")
"""The final tests whose runs can be cut: both confirm training successes with the same evaluation."""


def applies(cfg: RunConfig) -> bool:
    """Whether a run of ``cfg`` can be read as an ``any_evaluation`` run."""
    return cfg.schedule.final_test in RULES and not periodic_final_test_problem(cfg)


def stop_index(rows: list[dict], cfg: RunConfig) -> int | None:
    """Index of the record at which ``any_evaluation`` ends this run: its first periodic evaluation at the finest
    Δ, on the last rung (training at the finest Δ), at or above the final target; None if there is none."""
    finest, target = cfg.schedule.resolutions()[-1], cfg.schedule.final_target
    for i, r in enumerate(rows):
        success = r.get("eval_success_finest")
        if (success is not None and success >= target and r.get("resolution") == finest
                and r.get("eval_resolution", finest) == finest):
            return i
    return None


def as_any_evaluation(summary: dict, rows: list[dict], cfg: RunConfig) -> tuple[dict, list[dict]]:
    """(summary, metrics rows) of the run as ``any_evaluation`` would have made it: cut at ``stop_index`` when that
    comes before the run's own end (``wall_s``, ``samples``, ``iterations`` and ``finished`` from the cut), as it is
    otherwise."""
    cut = stop_index(rows, cfg)
    if cut is None or (cut == len(rows) - 1 and summary.get("finished")):
        return summary, rows
    last = rows[cut]
    return ({**summary, "wall_s": last["wall_s"], "samples": last["samples"], "iterations": last["iteration"] + 1,
             "finished": True, "ended_by_evaluation": True}, rows[: cut + 1])
