"""Samples per second with W worker processes against one, at the same total envs, measured in one run.

    .venv/bin/python bench/worker_scaling.py --resolutions 70,30,20 --envs 128 --repeats 3 --json FILE

Timings on a shared 2-vCPU machine move by ±30 % from one run to the next, so each (Δ, workers) case is
measured ``--repeats`` times, the cases interleaved (1, W, 1, W, ...), and the medians compared. The same
scripted-scoop steps as ``prpd sim bench`` (paper DR, seed 0, so every repeat simulates the same scenes).
With ``--ceiling`` it also runs two independent one-worker processes of envs / 2 side by side, pinned to
a core each: the most any sharding can gain on this machine's cores.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from prpd_core.machine import machine_cores
from prpd_core.provenance import versions
from prpd_core.sim.bench import bench_pair


def _ceiling(resolution: float, envs: int, steps: int) -> float:
    """ms per sample of two pinned one-worker processes of envs / 2 each, run at the same time."""
    code = ("import json, sys; from prpd_core.sim.bench import bench_pair; "
            f"print(json.dumps(bench_pair({resolution}, {envs // 2}, {steps}, 'newton', 'cpu', 1e9).as_dict()))")
    procs = [subprocess.Popen(["taskset", "-c", str(core), sys.executable, "-c", code], stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True) for core in sorted(os.sched_getaffinity(0))[:2]]
    rows = [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
    return max(r["ms_per_step"] for r in rows) / envs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--resolutions", default="70,30,20", help="comma-separated Δ in mm (default 70,30,20)")
    parser.add_argument("--envs", type=int, default=128, help="total environments (default 128)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes to compare with one (default 2)")
    parser.add_argument("--steps", type=int, default=20, help="timed agent steps per case (default 20)")
    parser.add_argument("--repeats", type=int, default=3, help="measurements per case (default 3)")
    parser.add_argument("--ceiling", action="store_true", help="also time two independent pinned processes")
    parser.add_argument("--json", type=Path, help="write the results here")
    args = parser.parse_args()
    results = []
    for res in [float(v) for v in args.resolutions.split(",")]:
        times: dict[int, list[float]] = {1: [], args.workers: []}
        for rep in range(args.repeats):
            for w in times:
                row = bench_pair(res, args.envs, args.steps, "newton", "cpu", 1e9, w)
                times[w].append(row.ms_per_sample)
                print(f"Δ{res:g} {args.envs} envs, {w} worker(s), repeat {rep + 1}: {row.ms_per_sample:.3f} ms/sample",
                      flush=True)
        one, many = float(np.median(times[1])), float(np.median(times[args.workers]))
        record = {"resolution_mm": res, "envs": args.envs, "workers": args.workers,
                  "ms_per_sample_1_worker": times[1], f"ms_per_sample_{args.workers}_workers": times[args.workers],
                  "median_speedup": one / many}
        line = f"Δ{res:g}: median {one:.3f} -> {many:.3f} ms/sample, {one / many:.2f}x with {args.workers} workers"
        if args.ceiling:
            record["ceiling_speedup"] = one / _ceiling(res, args.envs, args.steps)
            line += f" (two independent processes: {record['ceiling_speedup']:.2f}x)"
        print(line, flush=True)
        results.append(record)
    if args.json:
        args.json.write_text(json.dumps({"cores": machine_cores(), "steps": args.steps, "repeats": args.repeats,
                                         "results": results, "versions": versions()}, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
