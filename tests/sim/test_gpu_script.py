"""bench/gpu.sh, the lent-GPU benchmark, runs end to end on the CPU and writes its JSON under $OUT."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_gpu_script_runs_on_the_cpu_and_writes_json(tmp_path: Path) -> None:
    env = {**os.environ, "OUT": str(tmp_path), "PYTHON": sys.executable}
    done = subprocess.run(["bash", str(REPO / "bench" / "gpu.sh"), "--device", "cpu", "--resolutions", "70,50",
                           "--envs", "2", "--steps", "2"], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    result = json.loads((tmp_path / "gpu_bench.json").read_text())
    assert result["device"] == "cpu" and [r["resolution_mm"] for r in result["rows"]] == [70, 50]
    assert all(r["ms_per_sample"] > 0 and r["num_envs"] == 2 for r in result["rows"])
    assert "warp 1.19.0" in (tmp_path / "gpu_env.txt").read_text()
    bad = subprocess.run(["bash", str(REPO / "bench" / "gpu.sh"), "--bogus"], env=env, capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "unknown argument --bogus" in bad.stderr
