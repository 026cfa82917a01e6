"""The report's paragraph on the code and CPU each group trained on, read from the runs' run_info.json against a
real git repository made in tmp_path: runs of one seed are called paired only when no commit between them changed
the simulator or the trainer and every start recorded one CPU model."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from prpd_core.experiments.report import FINISHED, RunResult
from prpd_core.experiments.spec import load_spec
from prpd_core.experiments.training_code import code_line, commits_between
from tests.experiments.conftest import TOY_BASE, write_spec


def _commit(repo: Path, path: str) -> str:
    """Commit a change to ``path`` in ``repo``; returns the commit."""
    file = repo / path
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(file.read_text() + "x\n" if file.exists() else "x\n")
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "add", path], check=True)
    subprocess.run([*git, "commit", "-q", "-m", path], check=True)
    return subprocess.run([*git, "rev-parse", "HEAD"], check=True, capture_output=True, text=True).stdout.strip()


EPYC = {"cpu_model": "AMD EPYC", "cpu_capability": "AVX512"}
XEON = {"cpu_model": "Intel Xeon", "cpu_capability": "AVX2"}


def _results(specs: Path, tmp_path: Path, commits: dict[str, list[tuple[str, dict]]]) -> tuple[object, list[RunResult]]:
    """A two-group spec at seed 0 whose runs started at the given commits on the given CPUs (one per start)."""
    write_spec(specs, "pair", TOY_BASE + "runs:\n  a: {label: A}\n  b: {label: B}\n"
               "report: {table: [runs], figure: learning_time}\n")
    spec = load_spec("pair", specs)
    results = []
    for job in spec.jobs(tmp_path / "runs"):
        job.run_dir.mkdir(parents=True)
        starts = [{"iteration": 0, "versions": {"git_commit": c, **cpu}} for c, cpu in commits[job.group]]
        (job.run_dir / "run_info.json").write_text(json.dumps({"starts": starts}))
        results.append(RunResult(job, FINISHED, summary={"wall_s": 1.0, "finished": True}))
    return spec, results


def test_runs_are_called_paired_only_when_no_commit_between_them_touched_the_training_code(
        specs: Path, tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    first = _commit(repo, "README.md")
    sim = _commit(repo, "prpd_core/sim/scene.py")
    docs = _commit(repo, "docs/notes.md")
    assert commits_between(first, docs, repo) == 1 and commits_between(sim, docs + "-dirty", repo) == 0
    assert commits_between(first, "0" * 40, repo) is None  # a commit this repository does not have

    spec, results = _results(specs, tmp_path / "same", {"a": [(sim, EPYC)], "b": [(sim, EPYC)]})
    line = code_line(spec, results, repo)
    assert f"A: {sim[:12]} (AMD EPYC, AVX512); B: {sim[:12]} (AMD EPYC, AVX512)." in line
    assert "runs of one seed are paired across groups" in line

    spec, results = _results(specs, tmp_path / "docs", {"a": [(sim, EPYC)], "b": [(sim, EPYC), (docs, EPYC)]})
    line = code_line(spec, results, repo)
    assert f"B: {sim[:12]} (AMD EPYC, AVX512), {docs[:12]} (AMD EPYC, AVX512)." in line and "are paired" in line

    spec, results = _results(specs, tmp_path / "apart", {"a": [(first, EPYC)], "b": [(docs, EPYC)]})
    line = code_line(spec, results, repo)
    assert line.endswith("independent draws, not the same run up to where their configs part: they trained at "
                         "different code (up to 1 commit to prpd_core/sim and prpd_core/rl apart).")

    spec, results = _results(specs, tmp_path / "cpus", {"a": [(sim, EPYC)], "b": [(sim, XEON)]})
    assert code_line(spec, results, repo).endswith("configs part: on different CPU models.")
    spec, results = _results(specs, tmp_path / "old", {"a": [(sim, EPYC)], "b": [(sim, {})]})
    line = code_line(spec, results, repo)
    assert f"B: {sim[:12]} (CPU not recorded)" in line and line.endswith("did not record their CPU model.")


def test_no_paragraph_before_any_run_has_trained(specs: Path, tmp_path: Path) -> None:
    spec, results = _results(specs, tmp_path, {"a": [], "b": []})
    assert code_line(spec, results) == ""
