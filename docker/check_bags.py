#!/usr/bin/env python3
"""Read back the bags of a `prpd ros eval --bags DIR` with rosbags alone (nothing of prpd_core).

For each DIR/trial_*/ bag: its topics, message count, every message deserialized with rosbags' Jazzy type
store, and the prpd.* metadata (outcome, partial). Prints one line per bag and a JSON summary on the last
line; exits 1 when a bag is missing, unreadable, partial or a message does not deserialize.
    python docker/check_bags.py DIR [--trials N]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore


def check(bag: Path, typestore) -> dict:
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        n = bad = 0
        for conn, _t, raw in reader.messages():
            n += 1
            try:
                typestore.deserialize_cdr(raw, conn.msgtype)
            except Exception:  # a type rosbags does not know, or a broken record
                bad += 1
    custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"].get("custom_data")
    custom = custom or {}
    return {
        "bag": bag.name,
        "topics": len(counts),
        "messages": n,
        "undecodable": bad,
        "outcome": custom.get("prpd.outcome"),
        "partial": custom.get("prpd.partial"),
        "storage": [p.name for p in bag.glob("*.mcap")],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description="read back prpd ros eval bags with rosbags")
    ap.add_argument("bags", type=Path, help="the --bags folder of prpd ros eval")
    ap.add_argument("--trials", type=int, default=None, help="expected number of trial bags")
    args = ap.parse_args()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    dirs = sorted(p for p in args.bags.glob("trial_*") if p.is_dir())
    results, errors = [], []
    if args.trials is not None and len(dirs) != args.trials:
        errors.append(f"{len(dirs)} trial bags, expected {args.trials}")
    for d in dirs:
        try:
            r = check(d, typestore)
        except Exception as e:
            errors.append(f"{d.name}: unreadable: {e}")
            continue
        results.append(r)
        print(f"{r['bag']}: {r['topics']} topics, {r['messages']} messages ({r['undecodable']} undecodable), "
              f"outcome {r['outcome']}, partial {r['partial']}, {', '.join(r['storage'])}")
        if r["undecodable"] or r["partial"] != "false" or r["messages"] == 0:
            errors.append(f"{d.name}: {r['undecodable']} undecodable, partial {r['partial']}, {r['messages']} messages")
    summary_file = args.bags / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.is_file() else None
    if summary is None:
        errors.append("no summary.json")
    out = {"bags": len(results), "messages": sum(r["messages"] for r in results), "errors": errors,
           "successes": summary and summary.get("successes"), "completed": summary and summary.get("completed")}
    print(json.dumps(out))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
