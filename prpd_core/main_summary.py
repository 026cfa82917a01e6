"""The main job's summary: the success table (policy x chain, Wilson 95 %) and a PNG with the short run's
learning curve and the outcome of every trial."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from prpd_core.rl.evaluate import wilson_interval


@dataclass(frozen=True)
class Evaluation:
    """One policy through one chain: its trials' outcomes (True, False, or None for an unfinished trial)."""

    policy: str
    chain: str
    resolution_mm: float
    outcomes: list[bool | None]
    bags: list[str]

    @property
    def successes(self) -> int:
        return sum(o is True for o in self.outcomes)

    @property
    def completed(self) -> int:
        return sum(o is not None for o in self.outcomes)


def success_table(evals: list[Evaluation]) -> str:
    """A plain-text table: policy, chain, Δ, successes / completed trials, rate and its Wilson 95 % interval."""
    rows = [("policy", "chain", "Δ mm", "success", "rate", "95 % interval")]
    for e in evals:
        if e.completed:
            lo, hi = wilson_interval(e.successes, e.completed)
            rate, interval = f"{e.successes / e.completed:.2f}", f"[{lo:.2f}, {hi:.2f}]"
        else:
            rate, interval = "-", "-"
        rows.append((e.policy, e.chain, f"{e.resolution_mm:g}", f"{e.successes}/{e.completed}", rate, interval))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def plot_summary(metrics: list[dict], evals: list[Evaluation], path: Path) -> Path:
    """Two panels: training success against wall time (Δ shifts marked) and one dot per trial."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_curve, ax_trials) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
    if metrics:
        wall, t = [], 0.0
        for m in metrics:
            t += float(m.get("time_iteration_s", 0.0))
            wall.append(t / 60)
        ax_curve.plot(wall, [m.get("success", 0.0) for m in metrics], color="tab:blue", label="training success")
        for w, prev, m in zip(wall[1:], metrics, metrics[1:], strict=False):
            if m["resolution"] != prev["resolution"]:
                ax_curve.axvline(w, color="grey", ls="--", lw=0.8)
                ax_curve.text(w, 1.02, f"Δ{m['resolution']:g}", ha="center", fontsize=8)
        ax_curve.text(0, 1.02, f"Δ{metrics[0]['resolution']:g}", fontsize=8)
        ax_curve.set_ylim(0, 1.08)
        ax_curve.set_xlabel("wall time [min]")
        ax_curve.set_ylabel("success (training episodes)")
        ax_curve.set_title("the short PRPD run")
    else:
        ax_curve.text(0.5, 0.5, "no training in this job (--policy)", ha="center", va="center")
        ax_curve.set_axis_off()
    for row, e in enumerate(evals):
        for k, o in enumerate(e.outcomes):
            colour = {True: "tab:green", False: "tab:red", None: "lightgrey"}[o]
            ax_trials.scatter(k + 1, row, s=160, color=colour, edgecolors="black", linewidths=0.5)
    ax_trials.set_yticks(range(len(evals)), [f"{e.policy}\n{e.chain}, Δ{e.resolution_mm:g}" for e in evals],
                         fontsize=8)
    ax_trials.set_xticks(range(1, max((len(e.outcomes) for e in evals), default=0) + 1))
    ax_trials.set_xlabel("trial (green: success, red: failure, grey: unfinished)")
    ax_trials.set_ylim(-0.6, len(evals) - 0.4)
    ax_trials.invert_yaxis()
    ax_trials.set_title("trials through the ROS nodes, one bag each")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
