"""Benchmark (not a test): wall time and samples for PRPD vs fixed-resolution PPO to reach the final target.

Both runs use the same machine, seed, networks and PPO settings; PRPD walks the config's ladder, the
fixed run trains at the ladder's finest resolution only. "Reached" means the success rate over one
iteration's training episodes at the finest resolution met ``schedule.final_target`` (the scheduler's
own criterion). A fixed run that exhausts its budget is reported as not reaching the target, with the
ratio as a lower bound. The paper reports 600 / 90 min = 6.7x on its GPU excavation setup.

    .venv/bin/python bench/prpd_vs_fixed.py --task toy
    .venv/bin/python bench/prpd_vs_fixed.py --task excavation --fixed-budget-s 14400
    .venv/bin/python bench/prpd_vs_fixed.py --from-runs runs/cpu runs/fixed30   # two runs made beforehand

``--from-runs`` compares two finished (or stopped) ``prpd train`` runs from their ``metrics.jsonl``, e.g. the
two arms run side by side, one per core. Time there is the sum of the iterations' own durations
(simulation, update and evaluation); an iteration without an evaluation that took over 5x the median of
its rung is taken as paused (SIGSTOP, e.g. to free a core for another benchmark) and charged that median.
The wall clock including pauses, and the seconds removed, are reported next to it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from prpd_core.provenance import versions  # noqa: E402
from prpd_core.rl.config import RunConfig, load_config  # noqa: E402
from prpd_core.rl.runner import Runner  # noqa: E402

DEFAULT_CONFIGS = {"toy": REPO / "configs" / "toy_smoke.yaml",
                   "excavation": REPO / "configs" / "prpd_cpu.yaml"}
TOY_LADDER = [40.0, 20.0, 10.0]
THRESHOLDS = (0.25, 0.5, 0.75, 0.9, 0.95)
"""Training-success levels at the finest Δ whose first crossing ``--from-runs`` times for each arm."""


def _variant(cfg: RunConfig, mode: str, max_wall_s: float) -> RunConfig:
    schedule = dataclasses.replace(cfg.schedule, mode=mode, fixed_resolution=None, max_wall_s=max_wall_s,
                                   max_iterations=max(cfg.schedule.max_iterations, 100_000) if max_wall_s else
                                   cfg.schedule.max_iterations)
    log = dataclasses.replace(cfg.log, eval_interval=0, tensorboard=False, progress=False)
    out = dataclasses.replace(cfg, schedule=schedule, log=log)
    out.validate()
    return out


def _run(cfg: RunConfig, out_dir: Path) -> dict:
    t0 = time.perf_counter()
    result = Runner(cfg, out_dir).train()
    wall = time.perf_counter() - t0
    return {"mode": cfg.schedule.mode, "reached_target": result.finished, "stop_reason": result.stop_reason,
            "wall_s": round(wall, 2), "train_wall_s": round(result.wall_s, 2), "samples": result.samples,
            "iterations": result.iterations,
            "stages": [{"resolution": h["resolution"], "iterations": h["iterations"], "samples": h["samples"],
                        "last_success": h["last_success"]} for h in result.schedule["history"]]}


def iteration_times(rows: list[dict]) -> tuple[list[float], float]:
    """Per-iteration compute seconds with pauses removed (see above), and the seconds removed."""
    import statistics

    medians = {res: statistics.median(r["time_iteration_s"] for r in rows if r["resolution"] == res)
               for res in {r["resolution"] for r in rows}}
    times, removed = [], 0.0
    for r in rows:
        t, m = r["time_iteration_s"], medians[r["resolution"]]
        if r.get("eval_success_finest") is None and t > 5 * m:
            removed += t - m
            t = m
        times.append(t)
    return times, removed


def _arm_from_metrics(run_dir: Path) -> dict:
    """Target reached?, compute time, wall time and samples of one run, from its metrics.jsonl."""
    from prpd_core.rl.metrics import read_metrics

    rows = read_metrics(run_dir / "metrics.jsonl")
    if not rows:
        raise SystemExit(f"{run_dir}: no metrics.jsonl records")
    done = next((i for i, r in enumerate(rows) if r["event"] == "done"), None)
    upto = rows[: (done if done is not None else len(rows) - 1) + 1]
    times, paused = iteration_times(upto)
    finest = min(r["resolution"] for r in rows)
    clock, first_reach, first_eval = 0.0, {}, {}
    for dt, r in zip(times, upto, strict=True):
        clock += dt
        for thr in THRESHOLDS:
            if r["resolution"] == finest and (r["success"] or 0.0) >= thr and thr not in first_reach:
                first_reach[thr] = {"compute_s": round(clock, 1), "samples": r["samples"]}
            if (r.get("eval_success_finest") or 0.0) >= thr and thr not in first_eval:
                first_eval[thr] = {"compute_s": round(clock, 1), "samples": r["samples"]}
    return {"first_reach_at_finest": {f"{thr:g}": first_reach.get(thr) for thr in THRESHOLDS},
            "first_eval_reach_at_finest": {f"{thr:g}": first_eval.get(thr) for thr in THRESHOLDS},
            "run": str(run_dir), "mode": json.loads((run_dir / "run_info.json").read_text())["mode"],
            "reached_target": done is not None, "iterations": len(upto),
            "compute_s": round(sum(times), 1), "paused_s_removed": round(paused, 1),
            "wall_s": round(upto[-1]["wall_s"], 1), "samples": upto[-1]["samples"],
            "finest_success_last": upto[-1]["success"],
            "stages": sorted({r["resolution"] for r in upto}, reverse=True)}


def plot_runs(prpd_dir: Path, fixed_dir: Path, path: Path) -> None:
    """Success against compute time: PRPD's training success per rung and its finest-Δ evaluations, and the
    fixed run's training success (which is at the finest Δ)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from prpd_core.rl.metrics import read_metrics

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for run_dir, label, colour in ((prpd_dir, "PRPD", "tab:blue"), (fixed_dir, "fixed", "tab:red")):
        rows = read_metrics(run_dir / "metrics.jsonl")
        t, clock = [], 0.0
        for dt in iteration_times(rows)[0]:
            clock += dt
            t.append(clock / 60)
        rungs = sorted({r["resolution"] for r in rows}, reverse=True)
        for res in rungs:
            idx = [i for i, r in enumerate(rows) if r["resolution"] == res]
            ax.plot([t[i] for i in idx], [rows[i]["success"] for i in idx], ".", ms=3, color=colour,
                    alpha=0.35 + 0.65 * (res == rungs[-1]),
                    label=f"{label} training success, Δ{res:g}")
        ev = [(t[i], r["eval_success_finest"]) for i, r in enumerate(rows) if r.get("eval_success_finest") is not None]
        if ev:
            ax.plot(*zip(*ev, strict=True), "o-", color=colour, label=f"{label} evaluation at the finest Δ (100 ep.)")
    ax.set_xlabel("compute time [min] (simulation + update + evaluation)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"plot: {path}")


def compare_runs(prpd_dir: Path, fixed_dir: Path) -> dict:
    """The report of two existing runs; the ratio is a lower bound when the fixed run missed the target."""
    prpd, fixed = _arm_from_metrics(prpd_dir), _arm_from_metrics(fixed_dir)
    report = {"prpd": prpd, "fixed": fixed, "versions": versions()}
    for arm in (prpd, fixed):
        print(f"{arm['mode']:5s}: reached={arm['reached_target']} compute {arm['compute_s']:.0f} s "
              f"(wall {arm['wall_s']:.0f} s, pauses removed {arm['paused_s_removed']:.0f} s), "
              f"{arm['samples']:,} samples, {arm['iterations']} iterations, "
              f"Δ {arm['stages']}, last training success {arm['finest_success_last']}")
    for thr in THRESHOLDS:
        a, b = prpd["first_reach_at_finest"][f"{thr:g}"], fixed["first_reach_at_finest"][f"{thr:g}"]
        if a:
            fixed_part = (f"fixed {b['compute_s']:.0f} s / {b['samples']:,}" if b else
                          f"fixed not within {fixed['compute_s']:.0f} s / {fixed['samples']:,}")
            print(f"training success >= {thr:g} at the finest Δ first reached: PRPD {a['compute_s']:.0f} s / "
                  f"{a['samples']:,} samples, {fixed_part}")
        e = prpd["first_eval_reach_at_finest"][f"{thr:g}"]
        if e:
            print(f"  PRPD's evaluation at the finest Δ (100 deterministic episodes) >= {thr:g} first: "
                  f"{e['compute_s']:.0f} s / {e['samples']:,} samples")
    if prpd["reached_target"]:
        report["time_ratio_fixed_over_prpd"] = round(fixed["compute_s"] / prpd["compute_s"], 2)
        report["sample_ratio_fixed_over_prpd"] = round(fixed["samples"] / max(prpd["samples"], 1), 2)
        report["ratio_is_lower_bound"] = not fixed["reached_target"]
        bound = "" if fixed["reached_target"] else " (lower bound: fixed has not reached the target)"
        print(f"time ratio fixed / PRPD = {report['time_ratio_fixed_over_prpd']:.2f}x{bound}; sample ratio = "
              f"{report['sample_ratio_fixed_over_prpd']:.2f}x (paper: 600 / 90 min = 6.7x)")
    else:
        print("PRPD has not reached the final target: no ratio")
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=("toy", "excavation"), default="toy")
    parser.add_argument("--config", default=None, help="run config (default: toy_smoke / prpd_cpu)")
    parser.add_argument("--ladder", default=None, help="comma-separated ladder (toy default: 40,20,10)")
    parser.add_argument("--final-target", type=float, default=None,
                        help="default: toy 0.95, else the config's")
    parser.add_argument("--middle-target", type=float, default=None,
                        help="default: toy 0.95, else the config's")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--prpd-budget-s", type=float, default=0.0,
                        help="wall budget of the PRPD run (0: the config's)")
    parser.add_argument("--fixed-budget-s", type=float, default=0.0,
                        help="wall budget of the fixed run (default: --fixed-budget-factor x PRPD's time)")
    parser.add_argument("--fixed-budget-factor", type=float, default=10.0)
    parser.add_argument("--out", default=None, help="default: runs/bench_prpd_vs_fixed_<task>")
    parser.add_argument("--from-runs", nargs=2, metavar=("PRPD_RUN", "FIXED_RUN"), default=None,
                        help="compare two existing run directories instead of training (see above)")
    args = parser.parse_args(argv)
    if args.from_runs:
        report = compare_runs(Path(args.from_runs[0]), Path(args.from_runs[1]))
        out = Path(args.out or REPO / "runs" / "bench_prpd_vs_fixed_from_runs")
        out.mkdir(parents=True, exist_ok=True)
        (out / "report.json").write_text(json.dumps(report, indent=2))
        print(f"report: {out / 'report.json'}")
        plot_runs(Path(args.from_runs[0]), Path(args.from_runs[1]), out / "success_vs_time.png")
        return 0

    cfg = load_config(args.config or DEFAULT_CONFIGS[args.task])
    ladder = [float(x) for x in args.ladder.split(",")] if args.ladder else (
        TOY_LADDER if args.task == "toy" and not args.config else cfg.schedule.ladder)
    toy_defaults = args.task == "toy" and not args.config  # the paper's targets: 0.95 at every rung
    final = args.final_target if args.final_target is not None else (0.95 if toy_defaults else None)
    middle = args.middle_target if args.middle_target is not None else (0.95 if toy_defaults else None)
    schedule = dataclasses.replace(
        cfg.schedule, ladder=ladder, final_target=final if final is not None else cfg.schedule.final_target,
        middle_target=middle if middle is not None else cfg.schedule.middle_target)
    cfg = dataclasses.replace(cfg, seed=args.seed, schedule=schedule)
    out = Path(args.out or REPO / "runs" / f"bench_prpd_vs_fixed_{args.task}")
    print(f"task {args.task}, ladder {ladder}, middle target {cfg.schedule.middle_target}, "
          f"final target {cfg.schedule.final_target}, seed {args.seed}, "
          f"{cfg.env.num_envs} envs x {cfg.ppo.num_steps} steps per iteration")

    prpd = _run(_variant(cfg, "prpd", args.prpd_budget_s or cfg.schedule.max_wall_s), out / "prpd")
    print(f"PRPD : reached={prpd['reached_target']} {prpd['wall_s']:.1f} s, {prpd['samples']:,} samples, "
          f"{prpd['iterations']} iterations; stages " +
          ", ".join(f"Δ{s['resolution']:g}: {s['iterations']} it" for s in prpd["stages"]))
    budget = args.fixed_budget_s or args.fixed_budget_factor * prpd["wall_s"]
    fixed = _run(_variant(cfg, "fixed", budget), out / "fixed")
    print(f"fixed: reached={fixed['reached_target']} {fixed['wall_s']:.1f} s, {fixed['samples']:,} samples, "
          f"{fixed['iterations']} iterations at Δ{ladder[-1]:g} (budget {budget:.0f} s)")

    report = {"task": args.task, "ladder": ladder, "final_target": cfg.schedule.final_target,
              "seed": args.seed,
              "prpd": prpd, "fixed": fixed, "fixed_budget_s": budget, "versions": versions()}
    if prpd["reached_target"]:
        ratio = fixed["wall_s"] / prpd["wall_s"]
        report["time_ratio_fixed_over_prpd"] = round(ratio, 2)
        report["sample_ratio_fixed_over_prpd"] = round(fixed["samples"] / max(prpd["samples"], 1), 2)
        bound = "" if fixed["reached_target"] else " (lower bound: fixed missed the target in its budget)"
        print(f"time ratio fixed / PRPD = {ratio:.2f}x{bound}; "
              f"sample ratio = {report['sample_ratio_fixed_over_prpd']:.2f}x (paper: 600 / 90 min = 6.7x)")
    else:
        print("PRPD did not reach the final target within its budget: no ratio")
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.json").write_text(json.dumps(report, indent=2))
    print(f"report: {out / 'report.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
