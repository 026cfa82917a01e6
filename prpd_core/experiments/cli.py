"""``prpd experiment list | run | report | archive | restore NAME``: the experiment specs in experiments/*.yaml."""

from __future__ import annotations

import argparse
import shlex
from collections import Counter
from pathlib import Path

from prpd_core.errors import PrpdError
from prpd_core.experiments.spec import REPORT_DIR, RUNS_DIR, SPEC_DIR, load_spec, spec_names


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``experiment`` and its sub-commands."""
    exp = subparsers.add_parser(
        "experiment", help="the paper's studies as specs (experiments/*.yaml): list, run on Ray, report",
        description="An experiment spec (experiments/NAME.yaml) names run groups (a base config from configs/ with "
        "an overlay, at several seeds), the evaluations of each run's policy, and its report's table and figure. "
        "docs/experiments/README.md has the format and the runs of each shipped spec.")
    sub = exp.add_subparsers(dest="experiment_command", metavar="SUBCOMMAND", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--specs", type=Path, default=SPEC_DIR, help="folder of spec files (default: experiments/)")
    common.add_argument("--runs", type=Path, default=RUNS_DIR,
                        help="folder of run folders, RUNS/SPEC/GROUP/seedN (default: runs/experiments/)")

    ls = sub.add_parser("list", parents=[common], help="the specs, their runs and how many are done",
                        description="One line per spec: its description and its runs by state (done, to evaluate, "
                        "to resume from a checkpoint, new, conflicting with the folder's run).")
    ls.set_defaults(func=cmd_list)

    run = sub.add_parser("run", parents=[common], help="train and evaluate what a spec still needs, as Ray tasks",
                         description="Runs the spec's runs that are not done as Ray tasks: finished runs are skipped, "
                         "interrupted ones resume from their checkpoints, a failed run is reported with its log's "
                         "last lines while the others go on. Locally (default) as many at once as the cores allow, "
                         "each run counting its simulator processes (env.workers) as cores; with --address on a "
                         "cluster started with `ray start` whose nodes share the runs folder. Exit status 1 if a "
                         "run failed.")
    run.add_argument("name", help="spec name (experiments/NAME.yaml)")
    run.add_argument("--address", metavar="HOST:PORT", default=None,
                     help="the head of a Ray cluster (`ray start --head --port PORT`); default: a local Ray instance")
    run.add_argument("--only", default=None, metavar="RUNS",
                     help="comma-separated groups or runs (GROUP or GROUP/seedN) to run now, in that order; the "
                     "others wait for a later call (default: every run, seed-major)")
    run.add_argument("--every", type=float, default=30.0, metavar="SECONDS",
                     help="seconds between progress lines when stdout is not a terminal (default 30)")
    run.add_argument("--archive-every", type=float, default=None, metavar="SECONDS",
                     help="also copy the finished runs and the latest checkpoints of the others into the reports "
                     "folder (as `archive --partial`; a `from:` group's runs into its own spec's) every SECONDS "
                     "and when the driver ends, so that a checkout keeps them if the machine goes (default: off)")
    run.add_argument("--out", type=Path, default=REPORT_DIR,
                     help="reports folder of --archive-every (default: docs/experiments/)")
    run.set_defaults(func=cmd_run)

    reported = argparse.ArgumentParser(add_help=False)  # a spec and its reports folder
    reported.add_argument("name", help="spec name (experiments/NAME.yaml)")
    reported.add_argument("--out", type=Path, default=REPORT_DIR, help="reports folder (default: docs/experiments/)")

    rep = sub.add_parser("report", parents=[common, reported],
                         help="table, figure and commands of a spec's results so far",
                         description="Writes OUT/NAME/README.md (table: mean ± std over seeds, the figure, what is "
                         "missing, the commands) and OUT/NAME/NAME.png from whatever runs exist, finished or not.")
    rep.set_defaults(func=cmd_report)

    arc = sub.add_parser("archive", parents=[common, reported],
                         help="copy finished runs' results into docs/ to be committed",
                         description="Copies each finished run's config, summary, policy, evaluations and gzipped "
                         "metrics (tens to hundreds of kB) to OUT/NAME/data/GROUP-seedN/; with --partial also each "
                         "interrupted run's checkpoint to GROUP-seedN-partial/. `restore` puts them back.")
    arc.add_argument("--partial", action="store_true", help="also interrupted runs, with their checkpoints")
    arc.set_defaults(func=cmd_archive)

    res = sub.add_parser("restore", parents=[common, reported], help="unpack archived runs into the runs folder",
                         description="Unpacks OUT/NAME/data/ into RUNS/NAME/GROUP/seedN/ wherever the run folder "
                         "holds fewer iterations (or none): then `report` rebuilds the report on a fresh machine "
                         "and `run` resumes the partial runs from their checkpoints.")
    res.set_defaults(func=cmd_restore)

    tab = sub.add_parser("rock-table", help="the paper's real-rock table in simulation: 9 rocks x 3 grounds",
                         description="Per method, the nine paper rocks on the three grounds, each cell the "
                         "policies x the rig protocol's 4 rock positions, in the batched environment (each rock "
                         "1 kg, as the paper's simulator had them). Writes OUT/README.md (the paper's layout), "
                         "table.png and results.json; a rerun with the same settings resumes.")
    tab.add_argument("--method", action="append", required=True, metavar="NAME=P1,P2,...",
                     help="a row: its name and policy files (the paper: 5); repeat for more rows")
    tab.add_argument("--resolution", type=float, default=30.0, help="Δ in mm (default 30)")
    tab.add_argument("--dr", choices=("nominal", "paper"), default="nominal",
                     help="DR profile (default nominal: the rig's scene, sensor noise off)")
    tab.add_argument("--backend", choices=("newton", "pybullet"), default="newton", help="physics engine")
    tab.add_argument("--seed", type=int, default=12345, help="scene seed of every cell (default 12345)")
    tab.add_argument("--rocks", default=None, help="comma-separated rock specs (default the paper's nine)")
    tab.add_argument("--grounds", default=None, help="comma-separated grounds (default all three)")
    tab.add_argument("--out", type=Path, default=REPORT_DIR / "real_rock_table", help="report folder")
    tab.set_defaults(func=cmd_rock_table)


def _options(args: argparse.Namespace, *names: str) -> list[str]:
    """The command-line options of ``names`` that differ from their defaults, as they would be typed."""
    defaults = {"specs": SPEC_DIR, "runs": RUNS_DIR, "out": REPORT_DIR, "address": None, "every": 30.0}
    out: list[str] = []
    for name in names:
        value = getattr(args, name)
        if value != defaults[name]:
            out += [f"--{name}", str(value)]
    return out


def cmd_list(args: argparse.Namespace) -> int:
    from prpd_core.experiments.rundir import STATES, assess

    names = spec_names(args.specs)
    if not names:
        print(f"no specs in {args.specs}")
    for name in names:
        spec = load_spec(name, args.specs)
        jobs = spec.jobs(args.runs)
        counts = Counter(assess(j).state for j in jobs)
        states = ", ".join(f"{counts[s]} {s}" for s in STATES if counts[s])
        print(f"{name:18s} {len(jobs):3d} runs ({states}): {spec.description}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from prpd_core.experiments.runs import run_experiment

    spec = load_spec(args.name, args.specs)
    only = [n.strip() for n in args.only.split(",") if n.strip()] if args.only else None
    if args.archive_every is not None and args.archive_every <= 0:
        raise PrpdError(f"--archive-every: {args.archive_every:g} s: give a positive number of seconds")
    outcomes = run_experiment(spec, args.runs, args.address, args.every, only=only, archive_every=args.archive_every,
                              reports_root=args.out)
    return int(any(o.state != "done" for o in outcomes))


def cmd_report(args: argparse.Namespace) -> int:
    from prpd_core.experiments.report import write_report

    spec = load_spec(args.name, args.specs)
    command = shlex.join(["prpd", "experiment", "report", args.name, *_options(args, "specs", "runs", "out")])
    run_command = shlex.join(["prpd", "experiment", "run", args.name, *_options(args, "specs", "runs")])
    path = write_report(spec, args.runs, args.out / args.name, command, run_command)
    print(f"report {path}")
    return 0


def cmd_archive(args: argparse.Namespace) -> int:
    from prpd_core.experiments.archive import archive

    spec = load_spec(args.name, args.specs)
    done = archive(spec, args.runs, args.out / args.name / "data", partial=args.partial)
    for item in done:
        print(f"{item.run}: {item.action} in {item.detail}")
    if not done:
        print(f"{args.name}: no finished runs{' or checkpoints' if args.partial else ''} in {args.runs}")
    return 0


def cmd_restore(args: argparse.Namespace) -> int:
    from prpd_core.experiments.archive import restore

    spec = load_spec(args.name, args.specs)
    done = restore(spec, args.runs, args.out / args.name / "data")
    for item in done:
        print(f"{item.run}: {item.action}: {item.detail}")
    if not done:
        print(f"{args.name}: nothing archived in {args.out / args.name / 'data'}")
    return 0


def cmd_rock_table(args: argparse.Namespace) -> int:
    from prpd_core.errors import PrpdError
    from prpd_core.experiments.real_rock_table import TableSettings, run_table, write_report

    methods = {}
    for entry in args.method:
        name, sep, files = entry.partition("=")
        if not sep or not name.strip():
            raise PrpdError(f"--method takes NAME=P1,P2,..., got {entry!r}")
        methods[name.strip()] = tuple(f.strip() for f in files.split(",") if f.strip())
    extra = {k: tuple(v.split(",")) for k, v in (("rocks", args.rocks), ("grounds", args.grounds)) if v}
    st = TableSettings(methods, args.resolution, args.dr, args.backend, args.seed, **extra)
    result = run_table(st, args.out)
    command = shlex.join(["prpd", "experiment", "rock-table", *(f"--method={m}" for m in args.method),
                          "--resolution", f"{args.resolution:g}", "--dr", args.dr, "--backend", args.backend,
                          "--seed", str(args.seed), *(["--rocks", args.rocks] if args.rocks else []),
                          *(["--grounds", args.grounds] if args.grounds else []), "--out", str(args.out)])
    print(f"report {write_report(st, result, args.out, command)}")
    return 0
