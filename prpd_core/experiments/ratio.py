"""A report's headline ratio: one run group's mean training time and samples to the final target over another's.

Time to target is the run's ``summary.json`` figure when it reached its final target. A run that stopped at its
budget first gives only a lower bound on its time to target: a ratio whose numerator group has such runs is a
lower bound (``≥``), one whose denominator group has them an upper bound (``≤``), and with both it is not
bounded either way. The spread is a 95 % percentile bootstrap interval over seeds (each group resampled on its
own), so it widens honestly with few seeds; the per-seed ratios of seeds both groups finished are listed too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POOLED = "pooled_s"
"""The summaries' key for the time to target at pooled per-iteration costs (``pooled_time``), where known."""
POOLED_NAME = "training time at pooled iteration costs"
POOLED_NOTE = (" (an estimate that takes the host's speed of the day out of the wall times: each iteration timed "
               "at the median simulation cost at its Δ over both groups' runs plus its own group's median rest of "
               "an iteration)")
QUANTITIES = (("training time", "wall_s"), ("samples", "samples"), (POOLED_NAME, POOLED))
RESAMPLES = 10_000


@dataclass(frozen=True)
class Ratio:
    """mean(A) / mean(B) of one quantity, its bootstrap interval and which way it is bounded."""

    quantity: str
    value: float
    low: float
    high: float
    bound: str
    """'' (both groups reached their targets), '≥', '≤' or '?' (censored runs on both sides)."""


def ratio_of_means(a: list[float], b: list[float], seed: int = 0) -> tuple[float, float, float]:
    """(mean(a) / mean(b), 2.5 and 97.5 percentiles of that ratio over bootstrap resamples of each list)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    boot_x, boot_y = bootstrap_means(x, y, seed)
    low, high = np.percentile(boot_x / boot_y, [2.5, 97.5])
    return float(x.mean() / y.mean()), float(low), float(high)


def bootstrap_means(x: np.ndarray, y: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``RESAMPLES`` means of bootstrap resamples of ``x`` and, drawn after them, of ``y`` (each on its own)."""
    rng = np.random.default_rng(seed)
    return rng.choice(x, (RESAMPLES, len(x))).mean(axis=1), rng.choice(y, (RESAMPLES, len(y))).mean(axis=1)


def _bound(censored_of: bool, censored_to: bool) -> str:
    return {(False, False): "", (True, False): "≥", (False, True): "≤", (True, True): "?"}[(censored_of, censored_to)]


def ratios(of: dict[int, dict], to: dict[int, dict]) -> list[Ratio]:
    """The ratios of two groups' finished runs (seed -> summary); empty unless both have one."""
    if not of or not to:
        return []
    bound = _bound(any(not s.get("finished") for s in of.values()), any(not s.get("finished") for s in to.values()))
    out = []
    for name, key in QUANTITIES:
        if not all(key in s for s in (*of.values(), *to.values())):
            continue
        value, low, high = ratio_of_means([s[key] for s in of.values()], [s[key] for s in to.values()])
        out.append(Ratio(name, value, low, high, bound))
    return out


def paired(of: dict[int, dict], to: dict[int, dict]) -> list[tuple[int, float, float, str]]:
    """(seed, time ratio, samples ratio, bound) for every seed both groups finished."""
    return [(seed, of[seed]["wall_s"] / to[seed]["wall_s"], of[seed]["samples"] / to[seed]["samples"],
             _bound(not of[seed].get("finished"), not to[seed].get("finished")))
            for seed in sorted(set(of) & set(to))]


def markdown(label_of: str, label_to: str, of: dict[int, dict], to: dict[int, dict]) -> list[str]:
    """The lines of the report's ratio section."""
    lines = [f"{label_of} over {label_to}, ratio of the mean over seeds ({len(of)} and {len(to)} finished runs; "
             "95 % bootstrap interval over seeds):", ""]
    found = ratios(of, to)
    if not found:
        return [*lines, "- not yet: each group needs a finished run."]
    for r in found:
        note = {"": "", "≥": f" (a lower bound: some {label_of} runs stopped at their budget)",
                "≤": f" (an upper bound: some {label_to} runs stopped at their budget)",
                "?": " (not bounded: runs of both groups stopped at their budget)"}[r.bound]
        interval = (f"[{r.low:.2f}, {r.high:.2f}]" if min(len(of), len(to)) > 1
                    else "(no interval: a group has one seed)")
        lines.append(f"- {r.quantity} to the final target: **{r.bound}{r.value:.2f}x** {interval}{note}"
                     + (POOLED_NOTE if r.quantity == POOLED_NAME else ""))
    pairs = paired(of, to)
    if pairs:
        lines.append("- per seed (time, samples): " + "; ".join(
            f"seed {seed} {b}{t:.2f}x, {b}{s:.2f}x" for seed, t, s, b in pairs))
    return lines
