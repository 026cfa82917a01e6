"""A report's drop section (``report.drop``): how much less one run group's policies succeed than another's, per
evaluation, beside the paper's figure for the same comparison.

For each of the spec's evaluations the drop is mean(success of FROM's runs) - mean(success of TO's runs), over the
finished runs that have that evaluation, in percentage points, with a 95 % percentile bootstrap interval over
seeds (each group resampled on its own, as ``ratio`` does). The paper's pair (``paper: [FROM, TO]``, success
rates) gives its drop on the last row. Issue 19's DR gap is the use: with DR against without it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prpd_core.experiments.ratio import bootstrap_means


@dataclass(frozen=True)
class DropSpec:
    """``report.drop``: the group whose success the drop starts from, the group it drops to, the paper's pair."""

    start: str
    end: str
    paper: tuple[float, float] | None = None


def difference_of_means(a: list[float], b: list[float], seed: int = 0) -> tuple[float, float, float]:
    """(mean(a) - mean(b), 2.5 and 97.5 percentiles of that difference over bootstrap resamples of each list)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    boot_x, boot_y = bootstrap_means(x, y, seed)
    low, high = np.percentile(boot_x - boot_y, [2.5, 97.5])
    return float(x.mean() - y.mean()), float(low), float(high)


def _cell(values: list[float]) -> str:
    if not values:
        return "–"
    return f"{100 * np.mean(values):.1f} % (n={len(values)})"


def markdown(label_start: str, label_end: str, rows: list[tuple[str, list[float], list[float]]],
             paper: tuple[float, float] | None) -> list[str]:
    """The section's lines from (evaluation label, FROM's success rates, TO's success rates) per evaluation."""
    lines = [f"## Drop in success from {label_start} to {label_end}", "",
             "Per evaluation: the mean success of each group's finished runs, and the drop (first minus second) in "
             "percentage points with a 95 % bootstrap interval over seeds.", "",
             f"| evaluation | {label_start} | {label_end} | drop [points] |", "|---|---|---|---|"]
    for label, start, end in rows:
        if not start or not end:
            drop = "not yet: each group needs a run with this evaluation"
        else:
            value, low, high = difference_of_means(start, end)
            interval = f" [{100 * low:.1f}, {100 * high:.1f}]" if min(len(start), len(end)) > 1 else ""
            drop = f"**{100 * value:+.1f}**{interval}"
        lines.append(f"| {label} | {_cell(start)} | {_cell(end)} | {drop} |")
    if paper is not None:
        lines.append(f"| the paper (what the report mirrors) | {100 * paper[0]:.1f} % | {100 * paper[1]:.1f} % | "
                     f"{100 * (paper[0] - paper[1]):+.1f} |")
    return [*lines, ""]
