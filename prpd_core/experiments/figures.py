"""The report's figure, one kind per study of the paper (``report.figure`` in a spec):

- ``learning_time`` (paper fig. learning_time): success against training time and against samples, mean ± std
  over seeds, with each run's final evaluation at the finest Δ as a marker; below, PRPD's training success
  and α over iterations (each run thin, their mean bold while every run trains) with its shifts dashed.
- ``cross_resolution`` (paper table compare_achieve_corr_delta10): each group's success per evaluation, as bars.
- ``drop`` (paper table real-rock, issue 19's DR gap): the evaluations side by side, each group's success as a
  bar with its seeds as dots, and the paper's pair (``report.drop.paper``) hatched at the end.
- ``rung_samples`` (paper fig. alpha / interval / middle_threshold): boxes of the samples at which each rung's
  target was reached, per group, each run a diamond, and the mean training time to there dashed (over the runs
  that reached it: ``n=K`` beside a point that fewer than all the group's started runs reached); a run on a
  rung whose target it has not reached (still training, or stopped at its budget) is a hollow triangle at its
  samples so far, a lower bound outside the box.
- ``sweep`` (paper fig. divide-partition, loss scale): samples and time to the final target against each
  swept config key, mean ± std and each run a diamond; a panel holds the groups that keep the other swept keys
  at the first group's values.

Runs still going or interrupted are drawn as far as their metrics go.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from prpd_core.experiments.report import RunResult
    from prpd_core.experiments.spec import ExperimentSpec, RunGroup


def _by_group(spec: ExperimentSpec, results: list[RunResult]) -> list[tuple[RunGroup, list[RunResult]]]:
    return [(g, [r for r in results if r.job.group == g.name]) for g in spec.groups]


def _mean_std(values: list[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0


def _bar(mean: float | list[float], std: float | list[float], low: float = 0.0,
         high: float = np.inf) -> np.ndarray:
    """A ± std error bar as matplotlib's (2, N) lower and upper lengths, clipped to [low, high]: times,
    samples and success rates cannot leave their range, so neither may their bars."""
    m, s = np.atleast_1d(np.asarray(mean, dtype=float)), np.atleast_1d(np.asarray(std, dtype=float))
    return np.stack([np.minimum(s, m - low), np.minimum(s, high - m)])


def _success_curve(result: RunResult) -> tuple[np.ndarray, np.ndarray, np.ndarray, str] | None:
    """(hours, samples in M, success, what) of the run's in-run evaluations, or of its training success
    (``what`` says which) when its config evaluates nothing during training."""
    rows = [r for r in result.metrics if r.get("eval_success_finest") is not None]
    key, what = "eval_success_finest", ""
    if not result.job.config.log.eval_interval:
        rows, key, what = [r for r in result.metrics if r.get("success") is not None], "success", "training success"
    if not rows:
        return None
    return (np.array([r["wall_s"] / 3600 for r in rows]), np.array([r["samples"] / 1e6 for r in rows]),
            np.array([r[key] for r in rows]), what)


def _band(curves: list[tuple[np.ndarray, np.ndarray, bool]], points: int = 200) -> tuple[np.ndarray, ...]:
    """Mean and std of step curves on one grid; a finished run holds its last value, a partial one stops."""
    grid = np.linspace(0.0, max(float(x[-1]) for x, _, _ in curves), points)
    stack = np.full((len(curves), points), np.nan)
    for i, (x, y, finished) in enumerate(curves):
        idx = np.searchsorted(x, grid, side="right") - 1
        keep = (idx >= 0) & (finished | (grid <= x[-1]))
        stack[i, keep] = y[idx[keep]]
    count = np.sum(~np.isnan(stack), axis=0)
    ok = count > 0
    mean = np.where(ok, np.nansum(stack, axis=0) / np.maximum(count, 1), np.nan)
    var = np.where(ok, np.nansum((stack - mean) ** 2, axis=0) / np.maximum(count, 1), np.nan)
    return grid, mean, np.sqrt(var)


def learning_time(spec: ExperimentSpec, results: list[RunResult], ax_of: Callable[[str], Any]) -> None:
    colours = iter(_colours())
    finest = float(next(iter(spec.groups[0].configs.values())).schedule.ladder[-1])
    for group, runs in _by_group(spec, results):
        colour = next(colours)
        cfg = next(iter(group.configs.values()))
        own = cfg.log.eval_resolution or cfg.schedule.resolutions()[-1]
        curves = [(c, r.finished) for r in runs if (c := _success_curve(r)) is not None]
        what = curves[0][0][3] if curves else ""
        what = what or ("" if own == finest else f"in-run evaluation at Δ{own:g}")
        label = group.label + (f" ({what})" if what else "")
        for i, panel in enumerate(("time", "samples")):
            if curves:
                grid, mean, std = _band([(c[i], c[2], done) for c, done in curves])
                ax_of(panel).plot(grid, mean, color=colour, label=f"{label}, {len(curves)} runs")
                ax_of(panel).fill_between(grid, mean - std, mean + std, color=colour, alpha=0.15, lw=0)
            ev = next((e for e in spec.evaluations if e.resolution_for(cfg) == finest), None)
            ends = [(r.summary["wall_s"] / 3600, r.summary["samples"] / 1e6, r.evals[ev]["success_rate"])
                    for r in runs if r.finished and r.summary and ev in r.evals]
            if ends:
                (x, xs), (y, ys) = _mean_std([e[i] for e in ends]), _mean_std([e[2] for e in ends])
                ax_of(panel).errorbar(x, y, xerr=_bar(x, xs), yerr=_bar(y, ys, high=1.0), fmt="D", color=colour,
                                      ms=6, capsize=3)
        if cfg.schedule.mode == "prpd" and any(r.metrics for r in runs):
            _alpha_panel(ax_of("alpha"), [r for r in runs if r.metrics], colour, group.label)
    ax_of("time").set_xlabel("training time [h]")
    ax_of("samples").set_xlabel("samples [M]")
    for panel in ("time", "samples"):
        ax_of(panel).set_ylabel(f"success at Δ{finest:g} (in-run evaluation)\n◆ final evaluation, mean ± std")
        ax_of(panel).set_ylim(-0.02, 1.02)
    _legend(ax_of("time"), fontsize=7, loc="lower right")
    ax_of("alpha").set_xlabel("iteration")
    ax_of("alpha").set_ylabel("PRPD: training success (solid), α (dotted)")
    ax_of("alpha").set_ylim(-0.02, 1.02)


def _alpha_panel(ax: Any, runs: list[RunResult], colour: str, label: str) -> None:
    """Training success and α per iteration: each run thin, and their mean ± std bold over the iterations
    every run has a value at (a mean over the runs still training would jump as runs finish); α from the
    first shift on (Δ1 has no previous policy); each run's shifts dashed."""
    length = max(len(r.metrics) for r in runs)
    success, alpha = np.full((len(runs), length), np.nan), np.full((len(runs), length), np.nan)
    for i, r in enumerate(runs):
        for j, rec in enumerate(r.metrics):
            success[i, j] = np.nan if rec.get("success") is None else rec["success"]
            alpha[i, j] = rec.get("alpha", np.nan) if rec["stage"] > 0 else np.nan
            if rec["event"] == "shift":
                ax.axvline(rec["iteration"], color=colour, ls="--", lw=0.8, alpha=0.5)
    it = np.arange(length)
    for values, style, what in ((success, "-", "training success"), (alpha, ":", "α")):
        if np.isnan(values).all():
            continue
        for row in values:
            ax.plot(it, row, style, color=colour, lw=0.5, alpha=0.35)
        every = ~np.isnan(values).any(axis=0)
        if not every.any():
            continue
        mean = np.where(every, values.mean(axis=0), np.nan)
        std = np.where(every, values.std(axis=0), np.nan)
        ax.plot(it, mean, style, color=colour, lw=1.5,
                label=f"{label}: {what}, mean of {len(runs)} runs while all train (thin: each run)")
        ax.fill_between(it, mean - std, mean + std, color=colour, alpha=0.12, lw=0)
    _legend(ax, fontsize=7, loc="lower right")


def cross_resolution(spec: ExperimentSpec, results: list[RunResult], ax_of: Callable[[str], Any]) -> None:
    ax = ax_of("main")
    groups = _by_group(spec, results)
    width = 0.8 / max(len(spec.evaluations), 1)
    for i, ev in enumerate(spec.evaluations):
        xs, means, stds = [], [], []
        for k, (_, runs) in enumerate(groups):
            values = [r.evals[ev]["success_rate"] for r in runs if ev in r.evals]
            if values:
                m, s = _mean_std(values)
                xs.append(k + (i - (len(spec.evaluations) - 1) / 2) * width)
                means.append(m)
                stds.append(s)
                ax.annotate(f"{m:.2f}\nn={len(values)}", (xs[-1], min(m + s, 1.0)), ha="center", va="bottom",
                            fontsize=7, xytext=(0, 3), textcoords="offset points")
        ax.bar(xs, means, width * 0.95, yerr=_bar(means, stds, high=1.0), capsize=3, label=ev.label)
    ax.set_xticks(range(len(groups)), [g.label for g, _ in groups])
    ax.set_xlabel("trained at")
    ax.set_ylabel("success rate, mean ± std over seeds")
    ax.set_ylim(0, 1.15)
    _legend(ax, fontsize=8, loc="upper left")


def _short_label(ev: Any) -> str:
    """What sets an evaluation apart, on lines: its DR and its other engine, ground or rock."""
    return "\n".join([f"{ev.dr} DR", *ev.overrides.values()])


def drop(spec: ExperimentSpec, results: list[RunResult], ax_of: Callable[[str], Any]) -> None:
    ax = ax_of("main")
    groups = _by_group(spec, results)
    width = 0.8 / max(len(groups), 1)
    paper = spec.drop.paper if spec.drop is not None else None
    for k, ((group, runs), colour) in enumerate(zip(groups, _colours(), strict=False)):
        offset = (k - (len(groups) - 1) / 2) * width
        xs, means = [], []
        for i, ev in enumerate(spec.evaluations):
            values = [r.evals[ev]["success_rate"] for r in runs if ev in r.evals]
            if values:
                xs.append(i + offset)
                means.append(float(np.mean(values)))
                ax.scatter([i + offset] * len(values), values, s=12, color="black", zorder=3)
                ax.annotate(f"{means[-1]:.2f}", (xs[-1], means[-1]), ha="center", va="bottom", fontsize=7,
                            xytext=(0, 2), textcoords="offset points")
        ax.bar(xs, means, width * 0.95, color=colour, label=group.label)
        if paper is not None and group.name in (spec.drop.start, spec.drop.end):
            rate = paper[0] if group.name == spec.drop.start else paper[1]
            x = len(spec.evaluations) + offset
            ax.bar([x], [rate], width * 0.95, color=colour, hatch="//", edgecolor="white")
            ax.annotate(f"{rate:.2f}", (x, rate), ha="center", va="bottom", fontsize=7, xytext=(0, 2),
                        textcoords="offset points")
    ticks = [_short_label(ev) for ev in spec.evaluations] + (["the paper\n(hatched)"] if paper is not None else [])
    ax.set_xticks(range(len(ticks)), ticks, fontsize=8)
    ax.set_ylabel("success rate (bar: mean over seeds, dots: seeds)")
    ax.set_ylim(0, 1.1)
    _legend(ax, fontsize=8, loc="lower left")


def _reach_points(result: RunResult) -> dict[float, tuple[float, float]]:
    """Rung -> (samples in M, hours) when the run reached that rung's target (its shift or its end)."""
    return {r["resolution"]: (r["samples"] / 1e6, r["wall_s"] / 3600) for r in result.metrics
            if r["event"] in ("shift", "done")}


def _open_rung(result: RunResult) -> tuple[float, float] | None:
    """(rung, samples in M) where the run stands, or stopped, without having reached that rung's target."""
    last = result.metrics[-1] if result.metrics else None
    if last is None or last["event"] in ("shift", "done"):
        return None
    return last["resolution"], last["samples"] / 1e6


def rung_samples(spec: ExperimentSpec, results: list[RunResult], ax_of: Callable[[str], Any]) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ax = ax_of("main")
    twin = ax.twinx()
    groups = _by_group(spec, results)
    rungs = sorted({r for g, _ in groups for c in g.configs.values() for r in c.schedule.resolutions()}, reverse=True)
    width = 0.8 / len(groups)
    handles = []
    for k, ((group, runs), colour) in enumerate(zip(groups, _colours(), strict=False)):
        reach = [_reach_points(r) for r in runs]
        offset = (k - (len(groups) - 1) / 2) * width  # the group's place beside each rung's tick
        started = sum(bool(r.metrics) for r in runs)
        pos, boxes, hours = [], [], []
        for i, rung in enumerate(rungs):
            points = [p[rung] for p in reach if rung in p]
            if points:
                pos.append(i + offset)
                boxes.append([p[0] for p in points])
                hours.append(float(np.mean([p[1] for p in points])))
        for rung, samples in filter(None, map(_open_rung, runs)):  # a lower bound, so not in the box
            ax.plot([rungs.index(rung) + offset], [samples], "^", color=colour, mfc="white", mec=colour, mew=1.5,
                    ms=7, zorder=3)
        if boxes:
            ax.boxplot(boxes, positions=pos, widths=width * 0.85, patch_artist=True, manage_ticks=False,
                       boxprops={"facecolor": colour, "alpha": 0.5}, medianprops={"color": "black"})
            twin.plot(pos, hours, "--o", color=colour, ms=3)
            for x, h, samples in zip(pos, hours, boxes, strict=True):
                # each run's own point, so one run per group shows; n where the mean is over fewer than started
                ax.plot([x] * len(samples), samples, "D", color=colour, mec="black", mew=0.5, ms=5, zorder=3)
                if len(samples) < started:
                    twin.annotate(f"n={len(samples)}", (x, h), xytext=(4, -10), textcoords="offset points",
                                  fontsize=7, color=colour)
        label = f"{group.label}, {sum(map(bool, reach))} of {len(runs)} runs"  # the runs past a rung so far
        handles.append(Patch(facecolor=colour, alpha=0.5, label=label))
    ax.set_xticks(range(len(rungs)), [f"Δ{r:g}" for r in rungs])
    ax.set_xlim(-0.6, len(rungs) - 0.4)
    ax.set_xlabel("rung")
    ax.set_ylabel("samples when the rung's target was reached [M]")
    twin.set_ylabel("training time to there [h] (dashed):\nmean of the runs that reached it")
    if any(line.get_marker() == "^" for line in ax.lines):
        handles.append(Line2D([], [], marker="^", ls="", color="grey", mfc="white", mew=1.5,
                              label="a run short of the rung's target (training, or stopped): samples so far"))
    # below the axes: inside, it covers the runs' points at whichever rung they reach highest
    ax.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)


def _config_value(group: RunGroup, key: str) -> Any:
    node: Any = next(iter(group.configs.values())).to_dict()
    for part in key.split("."):
        node = node[part]
    return node


def sweep(spec: ExperimentSpec, results: list[RunResult], ax_of: Callable[[str], Any]) -> None:
    groups = _by_group(spec, results)
    baseline = groups[0][0]
    for key in spec.sweep:
        ax = ax_of(key)
        twin = ax.twinx()
        others = [k for k in spec.sweep if k != key]
        members = [(g, runs) for g, runs in groups
                   if all(_config_value(g, k) == _config_value(baseline, k) for k in others)]
        members.sort(key=lambda m: str(_config_value(m[0], key)))
        if all(isinstance(_config_value(g, key), int | float) for g, _ in members):
            members.sort(key=lambda m: _config_value(m[0], key))
        for x, (_, runs) in enumerate(members):
            done = [r.summary for r in runs if r.finished and r.summary]
            if not done:
                continue
            (m, s), (h, hs) = _mean_std([d["samples"] / 1e6 for d in done]), _mean_std([d["wall_s"] / 3600
                                                                                        for d in done])
            reached = all(d.get("finished") for d in done)
            # samples left of the tick and time right of it: time grows with samples, so at one x they overlap
            ax.errorbar(x - 0.08, m, yerr=_bar(m, s), fmt="o", color="tab:blue",
                        mfc="tab:blue" if reached else "white", capsize=3)
            twin.errorbar(x + 0.08, h, yerr=_bar(h, hs), fmt="s", color="tab:red",
                          mfc="tab:red" if reached else "white", capsize=3)
            ax.annotate(f"n={len(done)}", (x + 0.08, m), xytext=(8, 0), textcoords="offset points", fontsize=7)
            for d in done:  # each run, so two seeds far apart read as two runs, not as a wide bar
                face = {} if d.get("finished") else {"mfc": "white"}
                ax.plot([x - 0.08], [d["samples"] / 1e6], "D", color="tab:blue", mec="black", mew=0.5, ms=4, **face)
                twin.plot([x + 0.08], [d["wall_s"] / 3600], "D", color="tab:red", mec="black", mew=0.5, ms=4, **face)
        ax.set_xticks(range(len(members)), [f"{_config_value(g, key)}" for g, _ in members])
        ax.set_xlim(-0.5, len(members) - 0.5)
        ax.set_xlabel(key)
        ax.set_ylabel("samples to the final target [M] (blue ●)")
        twin.set_ylabel("training time [h] (red ■)")
    ax_of(spec.sweep[0]).set_title("mean ± std, each run a diamond; open marker: a run (or some runs) stopped at its "
                                   "budget (a lower bound)", fontsize=8)


def _legend(ax: Any, **kwargs: Any) -> None:
    """A legend where something is labelled (nothing is drawn before the first runs)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def _colours() -> list[str]:
    return [f"C{i}" for i in range(10)] * 3


LAYOUTS: dict[str, tuple[Callable[..., None], Callable[[ExperimentSpec], list[list[str]]]]] = {
    "learning_time": (learning_time, lambda s: [["time", "samples"], ["alpha", "alpha"]]),
    "cross_resolution": (cross_resolution, lambda s: [["main"]]),
    "drop": (drop, lambda s: [["main", "main"]]),  # one panel, twice as wide: an evaluation per bar pair
    "rung_samples": (rung_samples, lambda s: [["main"]]),
    "sweep": (sweep, lambda s: [list(s.sweep)]),
}
"""Figure kind -> (drawing function, its panels' names as rows for ``plt.subplot_mosaic``)."""


def draw(spec: ExperimentSpec, results: list[RunResult], path: Path) -> None:
    """Draw the spec's figure from ``results`` into the PNG ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    function, layout = LAYOUTS[spec.figure]
    rows = layout(spec)
    fig, axes = plt.subplot_mosaic(rows, figsize=(7.0 * len(rows[0]), 4.8 * len(rows)))
    function(spec, results, axes.__getitem__)
    for ax in axes.values():
        ax.grid(alpha=0.3)
    finished = sum(r.finished for r in results)
    title = textwrap.fill(f"{spec.name}: {spec.description}", width=85 * len(rows[0]))
    fig.suptitle(f"{title}\n{finished} of {len(results)} runs finished", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
