"""Samples and training time to intermediate success levels at the finest Δ (``report.milestones``).

Time to the final target says nothing about runs that stop at their budget first, and on the 2-core machine
every off-policy run of ``time_vs_samples`` may. A milestone is a training success level below the target: a
run reaches it at the first iteration at which the mean training success over its last ``window`` iterations
on the finest rung (at least ``window`` of them) is at or above the level. The window keeps one lucky batch
from counting: a 0.3 policy shows 0.4 or more in an iteration of 64 episodes about once in 22. For Mix,
whose training success is that of its finest-rung envs, every iteration counts. Time is the record's
``wall_s``, the run's training time to the end of that iteration. A run that enters the finest rung above
the level (PRPD) is counted at its ``window``-th iteration there, up to ``window - 1`` iterations late; one
that passed its final test at a target at or above the level reached the level by its end at the latest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prpd_core.rl.config import RunConfig

DEFAULT_WINDOW = 10
"""Iterations each milestone's mean training success is taken over, unless the spec says otherwise."""


@dataclass(frozen=True)
class MilestoneSpec:
    """``report.milestones``: the training success levels, and the iterations each mean is taken over."""

    levels: tuple[float, ...]
    window: int = DEFAULT_WINDOW


@dataclass(frozen=True)
class Reached:
    """Where a run first reached a level: samples and training seconds at the end of that iteration."""

    iteration: int
    samples: int
    wall_s: float


def finest_rows(rows: list[dict], cfg: RunConfig) -> list[dict]:
    """The run's iterations at its finest Δ that have a training success, in order."""
    finest = cfg.schedule.resolutions()[-1]
    mix = cfg.schedule.mode == "mix"
    return [r for r in rows if r.get("success") is not None and (mix or r.get("resolution") == finest)]


def first_reach(rows: list[dict], cfg: RunConfig, level: float, window: int) -> Reached | None:
    """The first iteration at the finest Δ whose trailing ``window``-iteration mean training success is at least
    ``level``; None if the run has not reached it (yet)."""
    at_finest = finest_rows(rows, cfg)
    if len(at_finest) < window:
        return None
    means = np.convolve([r["success"] for r in at_finest], np.ones(window) / window, mode="valid")
    hits = np.flatnonzero(means >= level - 1e-12)
    if not hits.size:
        return None
    row = at_finest[int(hits[0]) + window - 1]
    return Reached(int(row["iteration"]), int(row["samples"]), float(row["wall_s"]))
