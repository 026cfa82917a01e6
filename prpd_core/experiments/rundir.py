"""What a run folder holds and what it still needs: the trainer's files plus ``train.log``, ``status.json`` and
one ``eval_*.json`` per evaluation (``prpd eval --json``).

``assess(job)`` says what a run needs: nothing (``done``), only its evaluations (``evaluate``), to continue from
its checkpoint (``resume``), to start (``new``), or nothing can be done because the folder holds a run of
another config (``conflict``). A run is finished when its ``summary.json`` exists and its saved config is the
job's (or differs only in the budget of a run that reached its target).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from prpd_core.atomic_file import write_atomic
from prpd_core.errors import PrpdError
from prpd_core.experiments.spec import Evaluation, RunJob
from prpd_core.rl.config import config_from_dict
from prpd_core.rl.runner import CHECKPOINT, POLICY, differing_keys, without_budget

LOG = "train.log"
STATUS = "status.json"
SUMMARY = "summary.json"
RUN_INFO = "run_info.json"
METRICS = "metrics.jsonl"
DONE, EVALUATE, RESUME, NEW, CONFLICT = "done", "evaluate", "resume", "new", "conflict"
STATES = (DONE, EVALUATE, RESUME, NEW, CONFLICT)


@dataclass
class Assessment:
    state: str
    detail: str = ""


def eval_path(job: RunJob, ev: Evaluation) -> Path:
    res = ev.resolution_for(job.config)
    return job.run_dir / f"eval_d{res:g}_{ev.dr}_{ev.episodes}ep_seed{ev.seed}{ev.suffix}.json"


def read_json(path: Path) -> dict | None:
    """The JSON object in ``path``; None when the file is absent or unreadable (being written, damaged)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_eval(job: RunJob, ev: Evaluation) -> dict | None:
    """The evaluation's record, if it was made with the run's current policy file."""
    record = read_json(eval_path(job, ev))
    policy = job.run_dir / POLICY
    if record is None or not policy.is_file():
        return None
    return record if record.get("policy_sha256") == hashlib.sha256(policy.read_bytes()).hexdigest() else None


def missing_evaluations(job: RunJob) -> list[Evaluation]:
    return [ev for ev in job.evaluations if read_eval(job, ev) is None]


def _saved_config(run_dir: Path) -> dict | None:
    path = run_dir / "config.yaml"
    if not path.is_file():
        return None
    try:
        return config_from_dict(yaml.safe_load(path.read_text())).to_dict()
    except (PrpdError, yaml.YAMLError, OSError):
        return None


def assess(job: RunJob) -> Assessment:
    """What ``job`` still needs (module docstring)."""
    wanted, saved = job.config.to_dict(), _saved_config(job.run_dir)
    if saved is not None:
        differing = differing_keys(without_budget(saved), without_budget(wanted))
        if differing:
            return Assessment(CONFLICT, f"{job.run_dir} holds a run of another config (differs in "
                                        f"{', '.join(differing)}); move it away or change the spec")
    summary = read_json(job.run_dir / SUMMARY)
    if summary is not None and saved is not None and (saved == wanted or summary.get("finished")):
        missing = missing_evaluations(job)
        if not missing:
            return Assessment(DONE, summary.get("stop_reason", ""))
        return Assessment(EVALUATE, f"{len(missing)} evaluation{'s' * (len(missing) > 1)} to run")
    if (job.run_dir / CHECKPOINT).is_file():
        last = last_record(job.run_dir)
        at = f" (metrics up to iteration {last['iteration']})" if last else ""
        return Assessment(RESUME, f"continues from its checkpoint{at}")
    return Assessment(NEW)


def run_starts(run_dir: Path) -> list[dict]:
    """The records of ``run_info.json`` for each start of the run (a resumed run has several), oldest first; empty
    where there is none or it is unreadable."""
    return (read_json(run_dir / RUN_INFO) or {}).get("starts") or []


def last_record(run_dir: Path) -> dict | None:
    """The last whole line of ``metrics.jsonl`` (read from the end: the file grows by one line an iteration)."""
    try:
        with (run_dir / METRICS).open("rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 16384))
            lines = f.read().splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        try:
            return json.loads(line)
        except ValueError:
            continue
    return None


def read_metrics(run_dir: Path) -> list[dict]:
    """Every whole record of ``metrics.jsonl`` (a line being written is skipped)."""
    try:
        lines = (run_dir / METRICS).read_text().splitlines()
    except OSError:
        return []
    records = []
    for line in lines:
        try:
            records.append(json.loads(line))
        except ValueError:
            continue
    return records


def write_status(run_dir: Path, state: str, session: str, **extra: object) -> None:
    """``status.json``: the state of the run's last task (running, done, failed) and the session that ran it."""
    record = {"state": state, "session": session, "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              **extra}
    write_atomic(run_dir / STATUS, json.dumps(record, indent=2).encode())


def log_tail(run_dir: Path, lines: int = 20) -> list[str]:
    try:
        return (run_dir / LOG).read_text(errors="replace").splitlines()[-lines:]
    except OSError:
        return []
