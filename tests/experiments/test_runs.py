"""`prpd experiment run | report` on a local Ray with real toy training: two runs at once, finished runs skipped,
an interrupted run resumed from its checkpoint, a failing run reported with its log tail while the other
completes, a folder of another config refused, and reports from finished and partial results."""

from __future__ import annotations

import fcntl
import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from prpd_core.experiments import task
from prpd_core.experiments.archive import archive_runs
from prpd_core.experiments.milestones import first_reach
from prpd_core.experiments.runs import run_experiment
from prpd_core.experiments.spec import REPO, load_spec
from tests.experiments.conftest import TOY_BASE, experiment, write_spec


@pytest.fixture(scope="module")
def toy_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """toy_two_runs (experiments/) trained once on a local Ray, progress lines every 0.2 s; returns the runs
    folder and the output."""
    runs, out = tmp_path_factory.mktemp("runs"), io.StringIO()
    outcomes = run_experiment(load_spec("toy_two_runs"), runs, every_s=0.2, stream=out)
    assert [o.state for o in outcomes] == ["done", "done"], out.getvalue()
    return runs, out.getvalue()


def test_two_runs_train_at_once_on_a_local_ray_with_progress(toy_runs: tuple[Path, str]) -> None:
    runs, output = toy_runs
    assert "experiment toy_two_runs: 2 runs: 0 done, 0 evaluate, 0 resume, 2 new, 0 conflict" in output
    assert "running 2, waiting 0" in output  # the local Ray has the 2 cores, a toy run takes one
    assert any(" Δ" in ln and " success " in ln and "running" in ln for ln in output.splitlines())
    assert "experiment toy_two_runs: 2 runs done, 0 failed" in output
    for group in ("prpd", "fixed20"):
        run = runs / "toy_two_runs" / group / "seed0"
        assert json.loads((run / "summary.json").read_text())["finished"]
        record = json.loads((run / "eval_d20_paper_32ep_seed12345.json").read_text())
        assert record["episodes"] == 32 and record["resolution"] == 20
        log = (run / "train.log").read_text()
        assert f"=== {group}/seed0: start" in log and "$ prpd eval --policy" in log and "success " in log
        assert json.loads((run / "status.json").read_text())["state"] == "done"


def test_a_finished_run_is_never_rerun(toy_runs: tuple[Path, str], capsys: pytest.CaptureFixture) -> None:
    runs, _ = toy_runs
    summary = runs / "toy_two_runs" / "prpd" / "seed0" / "summary.json"
    before = summary.stat().st_mtime_ns
    assert experiment("run", "toy_two_runs", "--runs", str(runs)) == 0
    assert "2 runs: 2 done, 0 evaluate, 0 resume, 0 new" in capsys.readouterr().out
    assert summary.stat().st_mtime_ns == before
    assert len(json.loads((summary.parent / "run_info.json").read_text())["starts"]) == 1


def test_a_folder_of_another_config_is_refused(toy_runs: tuple[Path, str], specs: Path,
                                               capsys: pytest.CaptureFixture) -> None:
    runs, _ = toy_runs
    changed = (REPO / "experiments" / "toy_two_runs.yaml").read_text().replace("eval_interval: 4",
                                                                                "eval_interval: 5")
    write_spec(specs, "toy_two_runs", changed)
    assert experiment("run", "toy_two_runs", "--specs", str(specs), "--runs", str(runs)) == 1
    out = capsys.readouterr().out
    assert "FAILED prpd/seed0: " in out and "holds a run of another config (differs in log.eval_interval)" in out


def test_report_of_finished_runs(toy_runs: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    runs, _ = toy_runs
    assert experiment("report", "toy_two_runs", "--runs", str(runs), "--out", str(tmp_path)) == 0
    text = (tmp_path / "toy_two_runs" / "README.md").read_text()
    assert "| PRPD | 1/1 | 1/1 |" in text and "| Δ20 | 1/1 | 1/1 |" in text
    assert "Nothing: every run and evaluation is there." in text
    assert "Δ20 over PRPD, ratio of the mean over seeds (1 and 1 finished runs" in text
    assert "- per seed (time, samples): seed 0 " in text
    load = next(line for line in text.splitlines() if line.startswith("The machine while each run trained"))
    assert "fixed20/seed0 load " in load and "prpd/seed0 load " in load
    assert f" on {len(os.sched_getaffinity(0))} cores, steal " in load
    assert f"`prpd experiment report toy_two_runs --runs {runs} --out {tmp_path}`" in text
    assert (tmp_path / "toy_two_runs" / "toy_two_runs.png").stat().st_size > 10_000


def test_archived_runs_restore_to_the_same_report(toy_runs: tuple[Path, str], tmp_path: Path) -> None:
    runs, _ = toy_runs
    assert experiment("archive", "toy_two_runs", "--runs", str(runs), "--out", str(tmp_path / "docs")) == 0
    kept = tmp_path / "docs" / "toy_two_runs" / "data" / "prpd-seed0"
    assert {"config.yaml", "summary.json", "policy.npz", "metrics.jsonl.gz", "train.log"} <= {p.name for p in
                                                                                               kept.iterdir()}
    assert "$ prpd eval --policy" in (kept / "train.log").read_text()  # the evaluations' commands are kept
    assert list(kept.glob("eval_*.json")) and not (kept / "checkpoint.pt").exists()
    assert (kept / "shift1.pt").is_file()  # a fork from it on another machine starts at its first shift too
    assert not (kept.with_name("fixed20-seed0") / "shift1.pt").exists()  # a fixed run has no shift
    fresh = tmp_path / "fresh"
    assert experiment("restore", "toy_two_runs", "--runs", str(fresh), "--out", str(tmp_path / "docs")) == 0
    assert (fresh / "toy_two_runs" / "prpd" / "seed0" / "shift1.pt").read_bytes() == (kept / "shift1.pt").read_bytes()
    for where, out in ((runs, "a"), (fresh, "b")):
        assert experiment("report", "toy_two_runs", "--runs", str(where), "--out", str(tmp_path / out)) == 0
    tables = [[line for line in (tmp_path / out / "toy_two_runs" / "README.md").read_text().splitlines()
               if line.startswith(("|", "- training time", "- samples"))] for out in "ab"]
    assert tables[0] == tables[1] and len(tables[0]) == 7  # 4 table rows; time, samples and pooled time ratios


def test_a_failing_run_is_reported_with_its_log_tail_and_the_other_completes(
        specs: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    write_spec(specs, "one_bad", TOY_BASE + "runs:\n  good: {}\n"
               "  bad: {overlay: {schedule: {mode: fixed, fixed_resolution: 500}}}\n"  # the toy task takes <= 200
               "report: {table: [runs, reached], figure: learning_time}\n")
    runs = tmp_path / "runs"
    assert experiment("run", "one_bad", "--specs", str(specs), "--runs", str(runs)) == 1
    out = capsys.readouterr().out
    assert "FAILED bad/seed0: toy env: resolution_mm must be in [0.5, 200], got 500.0" in out
    assert f"last lines of {runs / 'one_bad' / 'bad' / 'seed0' / 'train.log'}:" in out
    assert "  | prpd_core.errors.PrpdError: toy env: resolution_mm" in out  # the traceback's last line
    assert "failed: bad/seed0" in out and "1 runs done, 1 failed" in out
    assert json.loads((runs / "one_bad" / "good" / "seed0" / "summary.json").read_text())["finished"]
    assert experiment("report", "one_bad", "--specs", str(specs), "--runs", str(runs), "--out", str(tmp_path)) == 0
    assert "- `bad/seed0`: failed: toy env: resolution_mm" in (tmp_path / "one_bad" / "README.md").read_text()


def _wait_for(path: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} did not appear within {timeout} s"
        time.sleep(0.05)


def test_an_interrupted_run_resumes_from_its_checkpoint(specs: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture) -> None:
    write_spec(specs, "long", TOY_BASE + "overlay:\n  schedule: {final_target: 1.0, max_iterations: 24}\n"
               "  log: {checkpoint_interval: 2}\nruns:\n  only: {}\n"
               "report: {table: [runs, iterations], figure: learning_time}\n")
    runs, run = tmp_path / "runs", tmp_path / "runs" / "long" / "only" / "seed0"
    kept = ("--archive-every", "3600", "--out", str(tmp_path / "kept"))  # an archive at the driver's end only
    driver = subprocess.Popen([sys.executable, "-m", "prpd_core.cli", "experiment", "run", "long", "--specs",
                               str(specs), "--runs", str(runs), *kept], cwd=REPO, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        _wait_for(run / "checkpoint.pt", timeout=60)
    finally:
        # SIGTERM to the driver's process group, as `timeout` sends it (and Ctrl-C its SIGINT): Ray's own
        # processes stop at the same moment, and the driver still stops its tasks and archives
        os.killpg(driver.pid, signal.SIGTERM)
        output = driver.communicate(timeout=60)[0]
    assert driver.returncode == 130, output
    assert "interrupted: 1 runs stopped" in output and not (run / "summary.json").exists()
    assert "archive: 0 finished, 1 checkpoints of unfinished runs" in output
    partial = tmp_path / "kept" / "long" / "data" / "only-seed0-partial"
    assert (partial / "checkpoint.pt").read_bytes() == (run / "checkpoint.pt").read_bytes()
    assert experiment("report", "long", "--specs", str(specs), "--runs", str(runs), "--out", str(tmp_path)) == 0
    assert re.search(r"- `only/seed0`: stopped at iteration \d+ \(0\.\d\d M samples, 0\.\d\d h so far; at Δ\d+, "
                     r"training success \d\.\d\d, the mean of its last \d+ iterations there\): running, or "
                     r"interrupted", (tmp_path / "long" / "README.md").read_text())
    capsys.readouterr()

    assert experiment("run", "long", "--specs", str(specs), "--runs", str(runs), *kept) == 0
    out = capsys.readouterr().out
    assert "1 runs: 0 done, 0 evaluate, 1 resume, 0 new" in out and "archive: 1 finished, 0 checkpoints" in out
    assert (partial.with_name("only-seed0") / "summary.json").is_file() and not partial.exists()  # superseded
    starts = json.loads((run / "run_info.json").read_text())["starts"]
    assert len(starts) == 2 and starts[1]["iteration"] > 0  # the second start continued the checkpoint's run
    iterations = [json.loads(ln)["iteration"] for ln in (run / "metrics.jsonl").read_text().splitlines()]
    summary = json.loads((run / "summary.json").read_text())
    assert iterations == list(range(summary["iterations"]))
    assert "=== only/seed0: resume" in (run / "train.log").read_text()

    # it stopped at its budget short of the target: the archive keeps its checkpoint, so that a raised budget
    # resumes it on another machine instead of training it again from iteration 0
    finished = partial.with_name("only-seed0")
    assert not summary["finished"] and (finished / "checkpoint.pt").is_file()
    fresh = tmp_path / "fresh"
    assert experiment("restore", "long", "--specs", str(specs), "--runs", str(fresh), "--out",
                      str(tmp_path / "kept")) == 0
    write_spec(specs, "long", (specs / "long.yaml").read_text().replace("max_iterations: 24", "max_iterations: 28"))
    assert experiment("run", "long", "--specs", str(specs), "--runs", str(fresh)) == 0
    again = fresh / "long" / "only" / "seed0"
    assert json.loads((again / "run_info.json").read_text())["starts"][-1]["iteration"] == summary["iterations"]
    assert json.loads((again / "summary.json").read_text())["iterations"] == 28


def test_runs_of_a_from_group_are_archived_into_their_own_spec(toy_runs: tuple[Path, str], specs: Path,
                                                               tmp_path: Path) -> None:
    runs, _ = toy_runs
    write_spec(specs, "toy_two_runs", (REPO / "experiments" / "toy_two_runs.yaml").read_text())
    write_spec(specs, "borrows", TOY_BASE + "runs:\n  theirs: {from: toy_two_runs/prpd}\n  mine: {}\n"
               "report: {table: [runs], figure: learning_time}\n")
    jobs = load_spec("borrows", specs).jobs(runs)
    done = archive_runs(jobs, runs, tmp_path)
    assert [(a.run, a.action) for a in done] == [("theirs/seed0", "archived")]  # "mine" has not run
    assert (tmp_path / "toy_two_runs" / "data" / "prpd-seed0" / "summary.json").is_file()
    assert not (tmp_path / "borrows").exists()


def _report_over_toy_runs(runs: Path, specs: Path, out: Path, name: str, text: str) -> list[str]:
    """The README lines of spec ``name`` (``text``, whose groups borrow the toy runs), reported into ``out``."""
    write_spec(specs, "toy_two_runs", (REPO / "experiments" / "toy_two_runs.yaml").read_text())
    write_spec(specs, name, text)
    assert experiment("report", name, "--specs", str(specs), "--runs", str(runs), "--out", str(out)) == 0
    return (out / name / "README.md").read_text().splitlines()


def test_a_report_gives_the_drop_in_success_between_two_groups(toy_runs: tuple[Path, str], specs: Path,
                                                               tmp_path: Path) -> None:
    runs, _ = toy_runs
    lines = _report_over_toy_runs(runs, specs, tmp_path, "gap", TOY_BASE +
                                  "runs:\n  a: {from: toy_two_runs/prpd, label: A}\n"
                                  "  b: {from: toy_two_runs/fixed20, label: B}\n"
                                  "evaluations: [{resolution: finest, episodes: 32}]\n"
                                  "report: {table: [runs], figure: learning_time, drop: {from: a, to: b, "
                                  "paper: [0.9, 0.5]}}\n")
    rates = [json.loads((runs / "toy_two_runs" / g / "seed0" / "eval_d20_paper_32ep_seed12345.json").read_text())
             ["success_rate"] for g in ("prpd", "fixed20")]
    assert "## Drop in success from A to B" in lines
    assert (f"| success at finest Δ (paper DR, 32 ep.) | {100 * rates[0]:.1f} % (n=1) | {100 * rates[1]:.1f} % (n=1) | "
            f"**{100 * (rates[0] - rates[1]):+.1f}** |") in lines
    assert "| the paper (what the report mirrors) | 90.0 % | 50.0 % | +40.0 |" in lines


def test_a_report_gives_each_groups_throughput(toy_runs: tuple[Path, str], specs: Path, tmp_path: Path) -> None:
    runs, _ = toy_runs
    lines = _report_over_toy_runs(runs, specs, tmp_path, "speed", TOY_BASE +
                                  "runs:\n  a: {from: toy_two_runs/prpd, label: A}\n"
                                  "report: {table: [runs, throughput], figure: learning_time}\n")
    assert ("| run group | runs finished | simulation [s/it] | update [s/it] | updates per sample | "
            "wall per 1,000 samples [s] |") in lines
    job = load_spec("speed", specs).jobs(runs)[0]
    metrics = [json.loads(line) for line in (job.run_dir / "metrics.jsonl").read_text().splitlines()]
    per_it = job.config.env.num_envs * job.config.ppo.num_steps
    sim, update, wall = (sum(m[k] for m in metrics) / len(metrics) for k in ("time_sim_s", "time_update_s",
                                                                               "time_iteration_s"))
    steps = job.config.ppo.num_epochs * job.config.ppo.num_mini_batches / per_it
    assert f"| A | 1/1 | {sim:.2f} | {update:.2f} | {steps:.4f} | {1000 * wall / per_it:.2f} |" in lines


def test_list_shows_what_each_spec_still_needs(toy_runs: tuple[Path, str], capsys: pytest.CaptureFixture) -> None:
    runs, _ = toy_runs
    assert experiment("list", "--runs", str(runs)) == 0
    lines = {ln.split()[0]: ln for ln in capsys.readouterr().out.splitlines()}
    assert "2 runs (2 done)" in lines["toy_two_runs"] and "19 runs (19 new)" in lines["learning_time"]
    assert load_spec("toy_two_runs").description in lines["toy_two_runs"]


def test_a_run_folder_held_by_another_process_or_not_shared_is_refused(tmp_path: Path) -> None:
    job = load_spec("toy_two_runs").jobs(tmp_path)[0]
    marker = tmp_path / ".driver-test"
    assert "does not see" in task.execute(job, "s", marker).detail  # a node without the shared runs folder
    marker.touch()
    job.run_dir.mkdir(parents=True)
    with (job.run_dir / ".lock").open("a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        outcome = task.execute(job, "s", marker)
    assert outcome.state == "failed" and outcome.detail.startswith(f"busy: another process trains {job.run_dir}")
    assert not (job.run_dir / "checkpoint.pt").exists()
    marker.write_text("0" * 64)  # the driver ran other code than this process would import now
    outcome = task.execute(job, "s", marker)
    assert outcome.state == "failed" and "is not the driver's (source digest" in outcome.detail
    assert "driver 000000000000" in outcome.detail and not (job.run_dir / "checkpoint.pt").exists()


def test_archive_every_takes_a_positive_number_of_seconds(tmp_path: Path) -> None:
    from prpd_core.errors import PrpdError

    with pytest.raises(PrpdError, match=r"--archive-every: 0 s: give a positive number of seconds"):
        experiment("run", "toy_two_runs", "--runs", str(tmp_path), "--archive-every", "0")
    assert not any(tmp_path.iterdir())  # refused before anything ran


def test_a_report_gives_samples_and_time_to_each_milestone(toy_runs: tuple[Path, str], specs: Path,
                                                           tmp_path: Path) -> None:
    runs, _ = toy_runs
    lines = _report_over_toy_runs(runs, specs, tmp_path, "climb", TOY_BASE +
                                  "runs:\n  a: {from: toy_two_runs/fixed20, label: A}\n"
                                  "report: {table: [runs, milestones], figure: learning_time, "
                                  "milestones: {levels: [0.01], window: 2}}\n")
    assert ("| run group | runs finished | samples to success 0.01 at Δ20 [M] | time to success 0.01 at Δ20 [h] |"
            in lines)
    job = load_spec("climb", specs).jobs(runs)[0]
    metrics = [json.loads(line) for line in (job.run_dir / "metrics.jsonl").read_text().splitlines()]
    rows = [m for m in metrics if m.get("success") is not None]  # a fixed run: every iteration is at its Δ
    first = rows[next(i for i in range(1, len(rows)) if (rows[i - 1]["success"] + rows[i]["success"]) / 2 >= 0.01)]
    hit = first_reach(metrics, job.config, 0.01, 2)
    assert (hit.iteration, hit.samples, hit.wall_s) == (first["iteration"], first["samples"], first["wall_s"])
    assert f"| A | 1/1 | {hit.samples / 1e6:.2f} (1/1) | {hit.wall_s / 3600:.2f} (1/1) |" in lines
    assert any(line.startswith("Samples and time to success X: ") for line in lines)


def test_a_fork_group_starts_at_its_sources_first_shift_and_is_its_run_from_scratch(
        toy_runs: tuple[Path, str], specs: Path, tmp_path: Path) -> None:
    """α = 0 forked from toy_two_runs' PRPD run, and the same group where that run has not trained (from
    iteration 0): the same rows, evaluations included, but for their timings."""
    runs, _ = toy_runs
    write_spec(specs, "toy_two_runs", (REPO / "experiments" / "toy_two_runs.yaml").read_text())
    write_spec(specs, "forks", TOY_BASE + "overlay:\n  log: {checkpoint_interval: 2, eval_interval: 4}\n"
               "runs:\n  alpha0: {overlay: {transfer: {alpha: 0.0}}, fork: toy_two_runs/prpd}\n"
               "report: {table: [runs], figure: learning_time}\n")
    alone = tmp_path / "alone"
    for where in (runs, alone):
        assert experiment("run", "forks", "--specs", str(specs), "--runs", str(where), "--only", "alpha0") == 0
    forked, scratch = (where / "forks" / "alpha0" / "seed0" for where in (runs, alone))
    assert f"forks from {runs / 'toy_two_runs' / 'prpd' / 'seed0' / 'shift1.pt'}" in (forked / "train.log").read_text()
    assert "trains from iteration 0: no " in (scratch / "train.log").read_text()

    def untimed(run: Path) -> list[dict]:
        return [{k: v for k, v in json.loads(ln).items() if not k.startswith(("time_", "wall_s", "load_", "cpu_"))}
                for ln in (run / "metrics.jsonl").read_text().splitlines()]

    rows = untimed(forked)
    shift = next(r["iteration"] for r in rows if r["event"] == "shift") + 1
    assert rows == untimed(scratch) and any("eval_success_finest" in r for r in rows[shift:])
    assert rows[:shift] == untimed(runs / "toy_two_runs" / "prpd" / "seed0")[:shift]
    assert json.loads((forked / "run_info.json").read_text())["starts"][0]["fork"]["iteration"] == shift
