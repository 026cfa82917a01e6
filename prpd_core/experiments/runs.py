"""An experiment's runs as Ray tasks, on this machine (a local Ray instance) or on a cluster (``ray start``).

Each run asks Ray for as many CPUs as it occupies (``RunJob.cores``: its simulator worker processes, one for the
toy task), so Ray starts as many at once as the machine's (or each node's) cores allow. Runs that are already
done are not submitted; the others train or resume in their task (``task.execute``). A run that fails is
reported with its log's last lines and the others go on; Ctrl-C or SIGTERM stops every task, and the next ``run``
resumes the interrupted ones from their checkpoints. With ``archive_every`` the driver also copies its finished
runs and the checkpoints of the others into the reports folder every so many seconds and at its end
(``archive.PeriodicArchive``). Ray is started with usage stats and the dashboard off.
"""

from __future__ import annotations

import os
import socket
import sys
import time
import uuid
from collections import Counter
from pathlib import Path
from typing import TextIO

from prpd_core import source_identity
from prpd_core.errors import PrpdError
from prpd_core.experiments import rundir
from prpd_core.experiments.archive import PeriodicArchive
from prpd_core.experiments.progress import Board
from prpd_core.experiments.spec import REPORT_DIR, ExperimentSpec, RunJob
from prpd_core.experiments.task import Outcome, execute
from prpd_core.interrupts import sigterm_as_interrupt
from prpd_core.machine import machine_cores

OBJECT_STORE_BYTES = 128 * 2**20
"""Ray's shared-memory store for a local instance: tasks pass only small records."""
HEAD_TIMEOUT_S = 5.0


def _check_reachable(address: str) -> None:
    """Fail at once on a head that does not answer (Ray itself retries for minutes)."""
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise PrpdError(f"--address must be HOST:PORT, got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=HEAD_TIMEOUT_S).close()
    except OSError as exc:
        raise PrpdError(f"no Ray head answers at {address} ({exc.strerror or exc}); start one with "
                        f"`ray start --head --port {port}` (docs/experiments/README.md)") from None


def _connect(address: str | None) -> None:
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    import ray

    try:
        if address is None:
            ray.init(address="local", num_cpus=machine_cores(), include_dashboard=False, log_to_driver=False,
                     object_store_memory=OBJECT_STORE_BYTES, logging_level="WARNING")
        else:
            ray.init(address=address, log_to_driver=False, logging_level="WARNING")
    except (ConnectionError, RuntimeError, ValueError) as exc:
        where = address or "this machine"
        raise PrpdError(f"cannot start Ray on {where}: {str(exc).strip().splitlines()[0]}") from None


def _largest_node_cpus() -> int:
    import ray

    return max(int(n["Resources"].get("CPU", 0)) for n in ray.nodes() if n["Alive"])


def _crashed(job: RunJob, exc: Exception) -> Outcome:
    """A task whose process died (killed, out of memory, a native crash) reports what its log says."""
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    return Outcome(job.name, "failed", f"its process died: {first}", rundir.log_tail(job.run_dir))


def _print_outcome(outcome: Outcome, job: RunJob, stream: TextIO) -> None:
    if outcome.state == "done":
        print(f"{outcome.name}: {outcome.detail}", file=stream, flush=True)
        return
    print(f"FAILED {outcome.name}: {outcome.detail}", file=stream)
    if outcome.log_tail:
        print(f"  last lines of {job.run_dir / rundir.LOG}:", file=stream)
        for line in outcome.log_tail:
            print(f"  | {line}", file=stream)
    stream.flush()


def select_jobs(jobs: list[RunJob], only: list[str] | None) -> list[RunJob]:
    """The jobs named in ``only`` (groups or ``GROUP/seedN``), in its order; all of them for None."""
    if only is None:
        return jobs
    out: list[RunJob] = []
    for name in only:
        chosen = [j for j in jobs if name in (j.group, j.name)]
        if not chosen:
            known = ", ".join(dict.fromkeys(j.group for j in jobs))
            raise PrpdError(f"--only: no run or group {name!r} in this spec (groups: {known}; or GROUP/seedN)")
        out += [j for j in chosen if j not in out]
    return out


def run_experiment(spec: ExperimentSpec, runs_root: Path, address: str | None = None, every_s: float = 30.0,
                   stream: TextIO | None = None, only: list[str] | None = None, archive_every: float | None = None,
                   reports_root: Path = REPORT_DIR) -> list[Outcome]:
    """Run what ``spec`` still needs (of the runs ``only`` names, if given); returns the outcome of every run
    that was attempted. With ``archive_every`` (seconds) the runs are archived into ``reports_root`` as they go."""
    stream = stream or sys.stdout
    if address is not None:
        _check_reachable(address)
    assessed = [(job, rundir.assess(job)) for job in select_jobs(spec.jobs(runs_root), only)]
    counts = Counter(a.state for _, a in assessed)
    print(f"experiment {spec.name}: {len(assessed)} runs: " + ", ".join(f"{counts[s]} {s}" for s in rundir.STATES),
          file=stream, flush=True)
    outcomes = []
    for job, found in assessed:
        if found.state == rundir.CONFLICT:
            outcomes.append(Outcome(job.name, "failed", found.detail))
            _print_outcome(outcomes[-1], job, stream)
    todo = [job for job, found in assessed if found.state in (rundir.EVALUATE, rundir.RESUME, rundir.NEW)]
    if todo:
        saver = None if archive_every is None else PeriodicArchive(todo, runs_root, reports_root, archive_every)
        outcomes += _run_on_ray(spec, todo, runs_root, address, every_s, stream, saver)
    failed = [o.name for o in outcomes if o.state != "done"]
    if failed:
        print(f"failed: {', '.join(failed)} (each log is train.log in its run folder)", file=stream, flush=True)
    return outcomes


def _save(saver: PeriodicArchive | None, stream: TextIO, force: bool = False) -> None:
    if saver is not None and (line := saver.save(force)) is not None:
        print(line, file=stream, flush=True)


def _run_on_ray(spec: ExperimentSpec, todo: list[RunJob], runs_root: Path, address: str | None, every_s: float,
                stream: TextIO, saver: PeriodicArchive | None) -> list[Outcome]:
    _connect(address)
    import ray

    session = uuid.uuid4().hex
    runs_root.mkdir(parents=True, exist_ok=True)
    marker = runs_root / f".driver-{session}"
    marker.write_text(source_identity.IMPORTED)  # the code the driver runs: every task checks it runs the same
    outcomes: list[Outcome] = []
    refs: dict[object, RunJob] = {}
    t0 = time.monotonic()
    try:
        with sigterm_as_interrupt():  # after ray.init, whose own handler exits without the lines below
            largest = _largest_node_cpus()
            remote = ray.remote(execute)
            for job in todo:
                if job.cores > largest:
                    outcomes.append(Outcome(job.name, "failed", f"needs {job.cores} cores (env.workers); the "
                                                                f"largest node has {largest}"))
                    continue
                ref = remote.options(num_cpus=job.cores, max_retries=0, name=job.name).remote(job, session, marker)
                refs[ref] = job
            with Board(f"experiment {spec.name}", todo, session, every_s, stream) as board:
                for outcome in outcomes:
                    board.finished(outcome.name, failed=True)
                while refs:
                    ready, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
                    for ref in ready:
                        job = refs.pop(ref)
                        try:
                            outcome = ray.get(ref)
                        except ray.exceptions.RayError as exc:
                            outcome = _crashed(job, exc)
                        outcomes.append(outcome)
                        board.finished(job.name, failed=outcome.state != "done")
                        _print_outcome(outcome, job, stream)
                    board.update()
                    _save(saver, stream)
    except KeyboardInterrupt:
        for ref in refs:
            ray.cancel(ref, force=True)
        print(f"interrupted: {len(refs)} runs stopped; `prpd experiment run {spec.name}` resumes them from their "
              "checkpoints", file=stream, flush=True)
        raise
    finally:
        # before ray.shutdown, which may not return once a SIGTERM to the whole process group (`timeout`, a job
        # scheduler, Ctrl-C) has stopped Ray's own processes too; the archive needs no Ray
        _save(saver, stream, force=True)
        marker.unlink(missing_ok=True)
        ray.shutdown()
    failed = sum(o.state != "done" for o in outcomes)
    print(f"experiment {spec.name}: {len(outcomes) - failed} runs done, {failed} failed in "
          f"{(time.monotonic() - t0) / 60:.1f} min", file=stream, flush=True)
    return outcomes
