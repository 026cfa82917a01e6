"""``prpd ros eval`` end to end as a user runs it: node processes over DDS, one bag per trial read back
by an independent reader, the summary, partial trials on Ctrl-C, and ``prpd ros up``."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict

import pytest
import yaml
from rosbags.rosbag2 import Reader

from prpd_core.ros.topics import CONTRACT_TOPICS, RIG_TOPICS
from prpd_core.sim.scene import BucketGeometry

CLI = [sys.executable, "-m", "prpd_core.ros.cli"]
META_KEYS = ("policy_sha256", "resolution_mm", "dr_profile", "seed", "trial_index", "start_position", "outcome")


def read_independently(bag):
    """rosbags' Reader + the bag's metadata.yaml, nothing of ours."""
    with Reader(bag) as reader:
        topics = {c.topic for c in reader.connections}
        n = sum(1 for _ in reader.messages())
    custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    return topics, n, custom


def run_cli(args, timeout=240):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, env=os.environ.copy())


@pytest.mark.parametrize("chain", ["processed", pytest.param("hardware", marks=pytest.mark.slow)])
def test_eval_writes_one_bag_per_trial(tmp_path, chain):
    """``prpd ros eval --trials 4`` on the real simulator: 4 bags that rosbags reads, topics and metadata."""
    bags = tmp_path / "bags"
    trials = 4
    r = run_cli(["eval", "--policy", "builtin:scripted", "--resolution", "70", "--trials",
                 str(trials), "--bags", str(bags), "--chain", chain], timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "success" in r.stdout and str(bags / "trial_000") in r.stdout
    dirs = sorted(bags.glob("trial_*"))
    assert len(dirs) == trials
    for i, d in enumerate(dirs):
        topics, n, custom = read_independently(d)
        expected = set(CONTRACT_TOPICS) - {"/prpd/estop"}  # nobody pressed the e-stop
        if chain == "hardware":
            expected |= set(RIG_TOPICS)
        assert expected <= topics, expected - topics
        assert n > 5 * 128
        for k in META_KEYS:
            assert "prpd." + k in custom, k
        assert custom["prpd.partial"] == "false"
        assert custom["prpd.trial_index"] == str(i)
        assert custom["prpd.outcome"] in ("success", "failure")
        assert custom["prpd.chain"] == chain
        assert custom["prpd.resolution_mm"] == "70.0" and custom["prpd.dr_profile"] == "nominal"
    summary = json.loads((bags / "summary.json").read_text())
    assert summary["trials"] == trials and summary["completed"] == trials
    assert summary["bucket"] == asdict(BucketGeometry())  # a built-in policy records no fork: the default
    assert (bags / "summary.csv").read_text().count("\n") == trials + 1


def test_ctrl_c_keeps_the_partial_trial(tmp_path):
    bags = tmp_path / "bags"
    proc = subprocess.Popen([*CLI, "eval", "--policy", "builtin:scripted", "--resolution", "70", "--trials", "3",
                                   "--bags", str(bags), "--mode", "realtime"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []  # read on a thread, so that the wait below has a deadline
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")), daemon=True)
    reader.start()
    t_end = time.monotonic() + 120
    while not any("trial 0: episode" in ln and "running" in ln for ln in lines) and time.monotonic() < t_end:
        time.sleep(0.1)  # the reset can take long on a loaded machine: wait for the policy to be enabled
    time.sleep(3.0)  # mid-episode (realtime: 12.8 s per episode)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    reader.join(timeout=10)
    out = "".join(lines)
    assert proc.returncode == 130, out
    topics, n, custom = read_independently(bags / "trial_000")
    assert custom["prpd.partial"] == "true" and custom["prpd.outcome"] == "interrupted"
    assert n > 10 and "/prpd/bucket_target" in topics
    summary = json.loads((bags / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["results"][0]["partial"] is True
    assert "partial" in out
    # no node process left behind
    time.sleep(0.5)
    ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
    assert str(bags) not in ps


def test_bad_input_is_one_line_error(tmp_path):
    r = run_cli(["eval", "--policy", str(tmp_path / "missing.npz"), "--bags", str(tmp_path / "b")], timeout=60)
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "does not exist" in r.stderr
    r = run_cli(["eval", "--policy", "builtin:scripted", "--trials", "0", "--bags", str(tmp_path / "b")], timeout=60)
    assert r.returncode == 2 and "--trials" in r.stderr
    r = run_cli(["eval", "--policy", "builtin:scripted", "--rehearse", "--bags", str(tmp_path / "b")], timeout=60)
    assert r.returncode == 2 and "--rig" in r.stderr
    r = run_cli(["eval", "--policy", "builtin:scripted", "--bag-images", "every:x", "--bags", str(tmp_path / "b")],
                timeout=60)
    assert r.returncode == 2 and "every:N" in r.stderr and not (tmp_path / "b").exists()


def test_up_starts_and_stops_the_node_set(tmp_path):
    params = tmp_path / "p.yaml"
    params.write_text(yaml.safe_dump({"prpd_sim": {"ros__parameters": {"resolution_mm": 70.0, "mode": "realtime",
                                                                       "auto_reset": True}},
                                      "prpd_policy": {"ros__parameters": {"policy": "builtin:scripted",
                                                                          "use_sim_time": True,
                                                                          "enabled": True}}}))
    proc = subprocess.Popen([*CLI, "up", "sim", "--params", str(params), "--run-dir", str(tmp_path / "run")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log = tmp_path / "run" / "logs" / "sim.log"
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end and not (log.is_file() and "sim node up" in log.read_text()):
        time.sleep(0.2)
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert "stopped: sim rc=0, policy rc=0" in out
    assert "sim node up" in log.read_text()
    assert "enabled" in (tmp_path / "run" / "logs" / "policy.log").read_text()  # it got the sim's inputs
