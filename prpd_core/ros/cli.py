"""``prpd ros``: start node sets (``up``) and evaluate policies through the nodes (``eval``)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from prpd_core.errors import PrpdError
from prpd_core.ros.bag_recorder import DEFAULT_BAG_IMAGES


def register(subparsers: argparse._SubParsersAction) -> None:
    ros = subparsers.add_parser(
        "ros",
        help="ROS 2 nodes: start node sets, sim-in-the-loop and rig evaluation",
        description="ROS 2 side of PRPD (docs/ros.md).",
    )
    sub = ros.add_subparsers(dest="ros_command", metavar="ROS_COMMAND", required=True)

    up = sub.add_parser("up", help="start the node set for sim or rig and keep it running until Ctrl-C")
    up.add_argument(
        "target",
        choices=("sim", "sim-hardware", "rig"),
        help="sim: sim node + policy node; sim-hardware: the sim emulates the rig and the rig's "
        "bridge and perception nodes run on it; rig: the nodes beside the real drivers",
    )
    up.add_argument(
        "--params",
        metavar="FILE",
        help="ROS 2 parameter YAML on top of the set's own (prpd_core/data/node_sets/<target>.yaml; "
        "`prpd ros params` lists every parameter): a rig's calibration, say",
    )
    up.add_argument("--policy", metavar="FILE", help="policy file (overrides the parameter file)")
    up.add_argument(
        "--run-dir", metavar="DIR", default=None, help="where params and logs go (default runs/ros/up-<time>)"
    )
    up.add_argument("--duration", type=float, default=None, help=argparse.SUPPRESS)
    up.set_defaults(func=cmd_up)

    pa = sub.add_parser(
        "params",
        help="every node's parameters: defaults and meanings",
        description="The nodes' parameters from prpd_core/ros/parameters.py, the one place they are defined.",
    )
    form = pa.add_mutually_exclusive_group()
    form.add_argument("--yaml", action="store_true", help="a ROS 2 parameter file of every default")
    form.add_argument("--markdown", action="store_true", help="the tables of docs/ros.md (the default)")
    form.add_argument("--write-docs", metavar="FILE",
                      help="replace the generated block of FILE (docs/ros.md) with the current tables")
    pa.set_defaults(func=cmd_params)

    ev = sub.add_parser("eval", help="evaluate a policy through the nodes, one bag per trial")
    ev.add_argument(
        "--policy",
        required=True,
        metavar="FILE",
        help="policy file from the trainer (or builtin:scripted, the simulator's scripted scoop); "
        "with --rig: a comma-separated list of files",
    )
    ev.add_argument(
        "--resolution", type=float, default=50.0, metavar="MM", help="simulation resolution Δ [mm]"
    )
    ev.add_argument("--trials", type=int, default=4, help="number of trials (sim); ignored with --rig")
    ev.add_argument("--bags", required=True, metavar="DIR", help="folder for the trial bags and the summary")
    ev.add_argument(
        "--chain",
        choices=("processed", "hardware"),
        default="processed",
        help="processed: /prpd/* topics straight from the sim; hardware: the sim emulates joint "
        "states and the wrench, the rig's bridge and perception nodes run in the loop",
    )
    ev.add_argument("--dr-profile", default="nominal", choices=("nominal", "paper"))
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--mode", default="lockstep", choices=("lockstep", "realtime"))
    ev.add_argument(
        "--params", metavar="FILE", help="ROS 2 parameter YAML: under the eval's own settings; with --rig on "
        "top of the rig set (prpd_core/data/node_sets/rig.yaml), e.g. the rig's calibration"
    )
    ev.add_argument(
        "--rig",
        action="store_true",
        help="run the paper's protocol on the real rig: 5 policies x 4 rock positions per rock",
    )
    ev.add_argument("--rock", default=None,
                    help="the rock: with --rig, the name of the rock under test (into the bags; default 'rock'); "
                    "otherwise, and with --rehearse, the simulated rock: random (default), box:LxWxH [mm], "
                    "mesh:PATH, paper:no1..no9")
    ev.add_argument("--ground", default=None,
                    help="the ground: with --rig, the name of the ground under test (into the bags; default "
                    "'ground'); otherwise, and with --rehearse, the simulated ground: silica_sand (default), "
                    "kinetic_sand, plastic_pellets")
    ev.add_argument(
        "--rehearse",
        action="store_true",
        help="with --rig: run the protocol here, the hardware-mode sim node (real time, at --resolution) "
        "standing in for the UR, camera and FT drivers; bags and table exactly as on the rig",
    )
    ev.add_argument(
        "--yes",
        action="store_true",
        help="with --rig: answer every operator prompt with Enter (accept what the topics say)",
    )
    ev.add_argument(
        "--bag-images",
        default=DEFAULT_BAG_IMAGES,
        metavar="PROFILE",
        help=f"camera frames kept in the bags: all, every:N or none (default {DEFAULT_BAG_IMAGES})",
    )
    ev.set_defaults(func=cmd_eval)


def cmd_up(args: argparse.Namespace) -> int:
    from prpd_core.ros import launcher

    overrides = {"policy": {"policy": _policy_arg(args.policy)}} if args.policy else {}
    if not overrides:
        merged = launcher.set_params(args.target, args.params)
        if not merged.get("prpd_policy", {}).get("ros__parameters", {}).get("policy"):
            raise PrpdError(f"no policy for the '{args.target}' set: give --policy FILE")
    run_dir = Path(args.run_dir or f"runs/ros/up-{time.strftime('%Y%m%d-%H%M%S')}")
    return launcher.up(args.target, args.params, run_dir, overrides, duration=args.duration)


def cmd_params(args: argparse.Namespace) -> int:
    from prpd_core.ros import parameters

    if args.write_docs:
        path = Path(args.write_docs)
        path.write_text(parameters.with_tables(path.read_text()))
        print(f"wrote the parameter tables into {path}")
    else:
        print(parameters.defaults_yaml() if args.yaml else parameters.markdown_tables())
    return 0


def _say(line: str) -> None:
    """A progress line, flushed: it shows as the trial goes also when stdout is a file or a pipe."""
    print(line, flush=True)


def cmd_eval(args: argparse.Namespace) -> int:
    if args.rehearse and not args.rig:
        raise PrpdError("--rehearse rehearses the rig protocol: give --rig too")
    if args.rig:
        from prpd_core.ros.rig_protocol import RigSettings, rehearsal_overrides, run_rig_protocol

        files = tuple(p.strip() for p in args.policy.split(",") if p.strip())
        kind = {"node_kind": "sim-hardware", "reset_scene": True,
                "overrides": rehearsal_overrides(args.resolution, args.dr_profile, args.seed, args.rock or "random",
                                             args.ground or "silica_sand")
                } if args.rehearse else {}
        answer = _answer_enter if args.yes else input
        run_rig_protocol(RigSettings(files, args.bags, rock=args.rock or "rock", ground=args.ground or "ground",
                                     params=args.params,
                                     bag_images=args.bag_images, **kind), prompt=answer, log=_say)
        return 0
    from prpd_core.ros.trial_runner import EvalSettings, run_eval

    summary = run_eval(
        EvalSettings(
            _policy_arg(args.policy),
            args.resolution,
            args.trials,
            args.bags,
            chain=args.chain,
            dr_profile=args.dr_profile,
            seed=args.seed,
            params=args.params,
            mode=args.mode,
            bag_images=args.bag_images,
            rock=args.rock or "random",
            ground=args.ground or "silica_sand",
        ),
        log=_say,
    )
    print(f"summary: {Path(args.bags) / 'summary.json'}, {Path(args.bags) / 'summary.csv'}")
    return 0 if summary["completed"] == summary["trials"] else 1


def _answer_enter(message: str) -> str:
    """--yes: the operator presses Enter at every prompt (the prompt still goes to the log)."""
    print(f"{message}[--yes: Enter]", flush=True)
    return ""


def _policy_arg(policy: str) -> str:
    if policy.startswith("builtin:"):
        return policy
    path = Path(policy)
    if not path.is_file():
        raise PrpdError(f"policy file '{policy}' does not exist")
    return str(path.resolve())


def main(argv: list[str] | None = None) -> int:
    """``python -m prpd_core.ros.cli up|eval ...``: the ``prpd ros`` group on its own."""
    import sys

    from prpd_core.cli import main as prpd_main

    return prpd_main(["ros", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    raise SystemExit(main())
