"""Which code and CPU each run group of a report trained on: the git commit and CPU model of each start of its
runs (``run_info.json``).

The trainer is deterministic given seed, config, code and CPU model, so two groups' runs at one seed are the same
run up to where their configs part only when they trained at the same simulator and trainer code on the same
CPU model (floating point in the update differs between models). A group borrowed from another spec
(``from:``), or trained in another session, may not have: the report says so, and why.
"""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import NamedTuple

from prpd_core.experiments import rundir
from prpd_core.experiments.spec import REPO, ExperimentSpec

TRAINING_CODE = ("prpd_core/sim", "prpd_core/rl")
"""The folders whose commits change what a run of a given seed and config does."""


class Start(NamedTuple):
    """Where one start of a run trained: its git commit and its CPU (None where the start did not record it)."""

    commit: str
    cpu: str | None

    def shown(self) -> str:
        return f"{self.commit[:12]} ({self.cpu or 'CPU not recorded'})"


def starts(run_dir: Path) -> list[Start]:
    """Each start of the run (a resumed run has several), oldest first."""
    found = []
    for s in (rundir.read_json(run_dir / rundir.RUN_INFO) or {}).get("starts") or []:
        v = s.get("versions", {})
        cpu = f"{v['cpu_model']}, {v.get('cpu_capability', '?')}" if v.get("cpu_model") else None
        found.append(Start(str(v.get("git_commit") or "unknown"), cpu))
    return found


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
    """One paragraph: where each group's runs started, and whether the groups' runs of one seed are paired."""
    by_group: dict[str, list[Start]] = {}
    for r in results:
        if r.metrics or r.summary:
            by_group.setdefault(r.job.group, []).extend(starts(r.job.run_dir))
    labels = {g.name: g.label for g in spec.groups}
    found = {name: sorted(set(s), key=s.index) for name, s in by_group.items() if s}
    if not found:
        return ""
    every = {s for group in found.values() for s in group}
    commits = sorted({s.commit for s in every})
    cpus = {s.cpu for s in every}
    apart = [commits_between(a, b, repo) for i, a in enumerate(commits) for b in commits[i + 1:]]
    parts = "; ".join(f"{labels.get(name, name)}: {', '.join(s.shown() for s in group)}" for name, group in
                      found.items())
    head = f"Commit and CPU of each start of each group's runs: {parts}."
    if all(n == 0 for n in apart) and len(cpus) == 1 and None not in cpus:
        return (f"{head} No commit between them changed {' or '.join(TRAINING_CODE)} and every start ran on one CPU "
                "model, so runs of one seed are paired across groups: the same run up to where their configs part.")
    reasons = []
    if any(n != 0 for n in apart):
        known = [n for n in apart if n is not None]
        reasons.append("they trained at different code" + (
            f" (up to {max(known)} commit{'s' * (max(known) != 1)} to {' and '.join(TRAINING_CODE)} apart)"
            if known else ""))
    if len(cpus - {None}) > 1:
        reasons.append("on different CPU models")
    if None in cpus:
        reasons.append("some starts did not record their CPU model")
    if len(found) == 1:
        return f"{head} Its runs are not all alike: {' and '.join(reasons)}."
    return (f"{head} Runs of one seed in different groups are independent draws, not the same run up to where their "
            f"configs part: {' and '.join(reasons)}.")
