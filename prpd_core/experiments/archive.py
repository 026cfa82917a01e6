"""``prpd experiment archive | restore NAME``: a spec's run results kept in the repository, and put back.

``runs/`` is not versioned and the machine may not be kept, so each finished run's small files are copied to
``docs/experiments/NAME/data/GROUP-seedN/`` to be committed: its resolved config, ``run_info.json``,
``summary.json``, ``policy.npz`` (the evaluations are tied to it by hash), ``train.log`` (what it printed, each
evaluation's command included), the evaluations' JSON and the metrics, gzipped, and, for a run that stopped at
its budget short of its target, its checkpoint too (a spec that raises the budget resumes it from there instead
of training it again from iteration 0; about 1.3 MB for PPO, no replay buffer). A run's first-shift checkpoint
(``shift1.pt``, as large) goes with it, finished or not, so that a ``fork:`` group on another machine starts
there too. An interrupted run (``--partial``) goes to ``GROUP-seedN-partial/`` with its checkpoint and log, so
that another machine can resume it. ``restore`` unpacks these into an empty (or older) run folder, after which
``report`` rebuilds the report and ``run`` resumes a partial run. Runs of a ``from:`` group belong to the other spec.
``PeriodicArchive`` does the same for the driver (``run --archive-every``) while its runs go on.
"""

from __future__ import annotations

import gzip
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from prpd_core.experiments import rundir
from prpd_core.experiments.spec import ExperimentSpec, RunJob
from prpd_core.rl.fork import shift_checkpoint
from prpd_core.rl.runner import CHECKPOINT, POLICY

KEPT = ("config.yaml", rundir.RUN_INFO, rundir.SUMMARY, POLICY, rundir.LOG)
PARTIAL_SUFFIX = "-partial"


@dataclass(frozen=True)
class Archived:
    """One run's outcome: its name, what was done ('archived', 'partial', 'restored', 'skipped') and why."""

    run: str
    action: str
    detail: str = ""


def own_jobs(spec: ExperimentSpec, runs_root: Path) -> list[RunJob]:
    """The spec's runs that live in its own folder (not a ``from:`` group's)."""
    return [j for j in spec.jobs(runs_root) if owner(j, runs_root) == spec.name]


def owner(job: RunJob, runs_root: Path) -> str:
    """The spec whose folder holds the run (another spec's for a ``from:`` group)."""
    return job.run_dir.relative_to(runs_root).parts[0]


def data_dir(job: RunJob, data_root: Path, partial: bool = False) -> Path:
    """``data_root/GROUP-seedN[-partial]`` of the run's own folder (a ``from:`` group's: the other spec's group)."""
    return data_root / f"{job.run_dir.parent.name}-{job.run_dir.name}{PARTIAL_SUFFIX if partial else ''}"


def _iterations(records_path: Path) -> int:
    """Iterations a metrics file (plain or gzipped) holds."""
    if not records_path.is_file():
        return 0
    opener = gzip.open if records_path.suffix == ".gz" else open
    with opener(records_path, "rt") as f:
        return sum(1 for line in f if line.strip())


def archive(spec: ExperimentSpec, runs_root: Path, data_root: Path, partial: bool = False) -> list[Archived]:
    """Copy every finished run (and with ``partial`` every interrupted one) of ``spec`` under ``data_root``."""
    return [a for job in own_jobs(spec, runs_root) if (a := _archive_run(job, data_root, partial)) is not None]


def archive_runs(jobs: list[RunJob], runs_root: Path, reports_root: Path, partial: bool = False) -> list[Archived]:
    """``archive`` of the given runs, each into ``reports_root/OWNER/data/`` where OWNER is the spec whose folder
    holds it (a ``from:`` group's runs go to the other spec's archive)."""
    out = []
    for job in jobs:
        if (done := _archive_run(job, reports_root / owner(job, runs_root) / "data", partial)) is not None:
            out.append(done)
    return out


def _reached_target(run_dir: Path) -> bool:
    """Whether a finished run's ``summary.json`` says its final target was reached (not its budget)."""
    return bool((rundir.read_json(run_dir / rundir.SUMMARY) or {}).get("finished", False))


def _archive_run(job: RunJob, data_root: Path, partial: bool) -> Archived | None:
    state = rundir.assess(job).state
    if state in (rundir.DONE, rundir.EVALUATE):
        dest, files = data_dir(job, data_root), [*KEPT, *(p.name for p in job.run_dir.glob("eval_*.json"))]
        if not _reached_target(job.run_dir):
            files.append(CHECKPOINT)
        shutil.rmtree(data_dir(job, data_root, partial=True), ignore_errors=True)  # superseded
        action = "archived"
    elif state == rundir.RESUME and partial:
        dest, files, action = data_dir(job, data_root, partial=True), ["config.yaml", rundir.RUN_INFO,
                                                                       CHECKPOINT, rundir.LOG], "partial"
    else:
        return None
    files.append(shift_checkpoint(job.run_dir, 1).name)  # where the run has one: a fork starts there
    dest.mkdir(parents=True, exist_ok=True)
    for name in files:
        if (job.run_dir / name).is_file():
            shutil.copy2(job.run_dir / name, dest / name)
    if (job.run_dir / rundir.METRICS).is_file():
        with ((job.run_dir / rundir.METRICS).open("rb") as src, (dest / f"{rundir.METRICS}.gz").open("wb") as raw,
              gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as gz):  # the same bytes, same run
            shutil.copyfileobj(src, gz)
    return Archived(job.name, action, str(dest))


class PeriodicArchive:
    """``archive_runs(..., partial=True)`` of a driver's runs every ``every_s`` seconds (``save(force=True)`` at
    its end), so that a checkout holds each finished run and the latest checkpoint of each running one if the
    machine goes. A failed copy is reported and the runs go on."""

    def __init__(self, jobs: list[RunJob], runs_root: Path, reports_root: Path, every_s: float) -> None:
        self.jobs, self.runs_root, self.reports_root, self.every_s = jobs, runs_root, reports_root, every_s
        self.last = time.monotonic()

    def save(self, force: bool = False) -> str | None:
        """Archive now if ``every_s`` has passed (or ``force``); returns the line to print, None if not due."""
        if not force and time.monotonic() - self.last < self.every_s:
            return None
        self.last = time.monotonic()
        try:
            done = archive_runs(self.jobs, self.runs_root, self.reports_root, partial=True)
        except OSError as exc:
            return f"archive: failed ({exc}); the runs go on"
        kinds = {k: sum(a.action == k for a in done) for k in ("archived", "partial")}
        return (f"archive: {kinds['archived']} finished, {kinds['partial']} checkpoints of unfinished runs into "
                f"{self.reports_root}/*/data/ (commit them to keep them)")


def restore(spec: ExperimentSpec, runs_root: Path, data_root: Path) -> list[Archived]:
    """Unpack the archived runs of ``spec`` into their run folders where those hold less (fewer iterations)."""
    out = []
    for job in own_jobs(spec, runs_root):
        for src in (data_dir(job, data_root), data_dir(job, data_root, partial=True)):
            if src.is_dir():
                break
        else:
            continue
        if rundir.assess(job).state == rundir.CONFLICT:
            out.append(Archived(job.name, "skipped", f"{job.run_dir} holds a run of another config: left as it is"))
            continue
        have, kept = _iterations(job.run_dir / rundir.METRICS), _iterations(src / f"{rundir.METRICS}.gz")
        if have >= kept:
            out.append(Archived(job.name, "skipped", f"{job.run_dir} already holds {have} iterations (archive {kept})"))
            continue
        shutil.rmtree(job.run_dir, ignore_errors=True)
        job.run_dir.mkdir(parents=True)
        for path in src.iterdir():
            if path.name == f"{rundir.METRICS}.gz":
                with gzip.open(path, "rb") as gz, (job.run_dir / rundir.METRICS).open("wb") as dst:
                    shutil.copyfileobj(gz, dst)
            elif path.is_file():
                shutil.copy2(path, job.run_dir / path.name)
        out.append(Archived(job.name, "restored", f"{kept} iterations from {src}"))
    return out
