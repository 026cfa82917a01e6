"""Which code each run group of a report trained at: the git commits its runs started at (``run_info.json``).

The trainer is deterministic given seed, config and code, so two groups' runs at one seed are the same run up
to where their configs part only when they trained at the same simulator and trainer code. A group borrowed
from an older spec (``from:``) may not have: the report says so, with how many commits to that code lie between.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from prpd_core.experiments import rundir
from prpd_core.experiments.spec import REPO, ExperimentSpec

TRAINING_CODE = ("prpd_core/sim", "prpd_core/rl")
"""The folders whose commits change what a run of a given seed and config does."""


def start_commits(run_dir: Path) -> list[str]:
    """The git commit of each start of the run (a resumed run has several), oldest first; "unknown" where the
    start recorded none."""
    starts = (rundir.read_json(run_dir / rundir.RUN_INFO) or {}).get("starts") or []
    return [str(s.get("versions", {}).get("git_commit") or "unknown") for s in starts]


def commits_between(first: str, second: str, repo: Path = REPO) -> int | None:
    """Commits to ``TRAINING_CODE`` on either side of ``first`` and ``second`` (``git rev-list A...B``); None when
    git cannot tell (no git, a commit it does not have, a shallow clone)."""
    try:
        out = subprocess.run(["git", "rev-list", "--count", f"{first.removesuffix('-dirty')}..."
                              f"{second.removesuffix('-dirty')}", "--", *TRAINING_CODE], cwd=repo,
                             capture_output=True, text=True, timeout=10, check=True).stdout
        return int(out.strip())
    except (OSError, subprocess.SubprocessError, ValueError):
        return None


def code_line(spec: ExperimentSpec, results: list, repo: Path = REPO) -> str:
    """One paragraph: the commits each group's runs started at, and whether the groups' runs are paired."""
    by_group: dict[str, list[str]] = {}
    for r in results:
        if r.metrics or r.summary:
            by_group.setdefault(r.job.group, []).extend(start_commits(r.job.run_dir))
    labels = {g.name: g.label for g in spec.groups}
    commits = {name: sorted(set(found), key=found.index) for name, found in by_group.items() if found}
    if not commits:
        return ""
    every = sorted({c for found in commits.values() for c in found})
    if len(every) == 1:
        return f"Every run trained at commit {every[0][:12]}."
    parts = "; ".join(f"{labels.get(name, name)}: {', '.join(c[:12] for c in found)}" for name, found in
                      commits.items())
    pairs = [(a, b, commits_between(a, b, repo)) for i, a in enumerate(every) for b in every[i + 1:]]
    apart = [n for _, _, n in pairs]
    if all(n == 0 for n in apart):
        return (f"Commits each group's runs started at: {parts}. None of them changed {' or '.join(TRAINING_CODE)}, "
                "so the runs of a seed are paired across groups (the trainer is deterministic given seed, config "
                "and code).")
    known = [n for n in apart if n is not None]
    gap = (f" (up to {max(known)} commit{'s' * (max(known) != 1)} to {' and '.join(TRAINING_CODE)} apart)"
           if known else "")
    return (f"Commits each group's runs started at: {parts}. The runs trained at different code{gap}: runs of one "
            "seed in different groups are independent draws, not the same run up to where their configs part.")
