"""One run where Ray placed it: train (fresh, or resumed from its checkpoint), then its missing evaluations.

The trainer runs in the task's own process through its Python API (``Runner(cfg, out, resume=...)``), not as
a ``prpd train`` subprocess: the config travels as the ``RunConfig`` the spec built (no YAML round trip, no
CLI flags to keep in step), a trainer error arrives as its exception, and the process Ray accounts for is the
one that trains. Evaluations run ``prpd eval``'s own evaluation (``evaluate_policy_file``), with the equivalent
command logged. Everything the run prints (trainer, simulator processes, evaluations, a traceback) goes to
``train.log`` in its folder.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shlex
import socket
import sys
import traceback
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from prpd_core import source_identity
from prpd_core.errors import PrpdError
from prpd_core.experiments import rundir
from prpd_core.experiments.spec import Evaluation, RunJob
from prpd_core.rl.fork import shift_checkpoint


@dataclass
class Outcome:
    """How a run's task ended: ``done`` or ``failed`` (one line, and the log's last lines)."""

    name: str
    state: str
    detail: str
    log_tail: list[str] = field(default_factory=list)


class _BusyError(Exception):
    """The run folder is locked by another process."""


@contextlib.contextmanager
def _exclusive(run_dir: Path) -> Iterator[None]:
    """Hold ``run_dir/.lock`` (flock) for the task's life: one process trains a run folder at a time."""
    with (run_dir / ".lock").open("a") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise _BusyError from None
        yield


@contextlib.contextmanager
def _output_to(log: Path) -> Iterator[None]:
    """Send file descriptors 1 and 2 to ``log`` (appending): child processes' and native output land there too."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with log.open("a") as f:
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)


def _evaluate(job: RunJob, ev: Evaluation) -> None:
    from prpd_core.rl.evaluate_policy import EvalRequest, evaluate_policy_file

    final = rundir.eval_path(job, ev)
    partial = final.with_suffix(".partial")
    request = EvalRequest(job.run_dir / rundir.POLICY, ev.resolution_for(job.config), ev.episodes, ev.dr,
                          backend=ev.backend, seed=ev.seed, workers=job.cores, options=ev.options)
    extra = [a for key, value in ev.overrides.items() for a in (f"--{key}", value)]
    argv = ["eval", "--policy", str(request.policy), "--resolution", f"{request.resolution:g}", "--episodes",
            str(ev.episodes), "--dr", ev.dr, "--seed", str(ev.seed), "--workers", str(job.cores), *extra,
            "--json", str(final)]
    print(f"$ prpd {shlex.join(argv)}", flush=True)
    partial.write_text(json.dumps(evaluate_policy_file(request), indent=2))
    partial.replace(final)


def _fork_point(job: RunJob) -> Path | None:
    """The first-shift checkpoint of the run ``job`` forks from (``fork`` in its spec), or None, and why, to
    train from iteration 0: the same run on the same code and CPU, at the cost of the shared iterations."""
    if job.fork_dir is None:
        return None
    path = shift_checkpoint(job.fork_dir, 1)
    if path.is_file():
        print(f"=== {job.name}: forks from {path}", flush=True)
        return path
    print(f"=== {job.name}: trains from iteration 0: no {path} to fork from (its run has not shifted yet, or "
          "predates shift checkpoints)", flush=True)
    return None


def _train_and_evaluate(job: RunJob) -> str:
    from prpd_core.rl.runner import Runner

    found = rundir.assess(job)
    if found.state == rundir.CONFLICT:
        raise PrpdError(found.detail)
    detail = "already trained"
    if found.state in (rundir.NEW, rundir.RESUME):
        print(f"=== {job.name}: {'resume' if found.state == rundir.RESUME else 'start'} on "
              f"{socket.gethostname()} (pid {os.getpid()})", flush=True)
        fork = _fork_point(job) if found.state == rundir.NEW else None
        result = Runner(job.config, job.run_dir, resume=found.state == rundir.RESUME, progress=True,
                        fork=fork).train()
        detail = (f"{result.stop_reason}: {result.iterations} iterations, {result.samples:,} samples, "
                  f"{result.wall_s:,.0f} s of training")
        print(f"=== {job.name}: {detail}", flush=True)
    for ev in rundir.missing_evaluations(job):
        _evaluate(job, ev)
    return detail


def execute(job: RunJob, session: str, marker: Path) -> Outcome:
    """The body of a run's Ray task. ``marker`` is a file the driver made for this session in the runs root:
    a node that cannot see it does not share the driver's filesystem."""
    if not marker.exists():
        return Outcome(job.name, "failed", f"{socket.gethostname()} does not see {marker.parent}: every node needs "
                                           "the runs folder on a shared filesystem, at the same path")
    driver, loaded, disk = marker.read_text().strip(), source_identity.IMPORTED, source_identity.on_disk()
    if driver and not driver == loaded == disk:
        return Outcome(job.name, "failed", f"the prpd_core code on {socket.gethostname()} is not the driver's "
                                           f"(source digest {disk[:12]} on disk, {loaded[:12]} loaded here, driver "
                                           f"{driver[:12]}): it changed since `run` started, or this node has "
                                           "another checkout. Run long studies from a worktree of a fixed commit "
                                           "(docs/experiments/README.md)")
    job.run_dir.mkdir(parents=True, exist_ok=True)
    try:
        with _exclusive(job.run_dir):
            return _execute_locked(job, session)
    except _BusyError:
        held = rundir.read_json(job.run_dir / rundir.STATUS) or {}
        return Outcome(job.name, "failed", f"busy: another process trains {job.run_dir} "
                                           f"(host {held.get('host', '?')}, pid {held.get('pid', '?')})")


def _execute_locked(job: RunJob, session: str) -> Outcome:
    rundir.write_status(job.run_dir, "running", session, host=socket.gethostname(), pid=os.getpid())
    error = None
    with _output_to(job.run_dir / rundir.LOG):
        try:
            detail = _train_and_evaluate(job)
        except Exception as exc:  # any failure of one run is reported, and the others go on
            traceback.print_exc()
            error = _first_line(exc)
    if error is not None:
        rundir.write_status(job.run_dir, "failed", session, error=error)
        return Outcome(job.name, "failed", error, rundir.log_tail(job.run_dir))
    rundir.write_status(job.run_dir, "done", session, detail=detail)
    return Outcome(job.name, "done", detail)


def _first_line(exc: BaseException) -> str:
    text = (str(exc).strip().splitlines() or [""])[0]
    return text if isinstance(exc, PrpdError) and text else f"{type(exc).__name__}: {text}".removesuffix(": ")
