"""Evaluation through the nodes: sim-in-the-loop trials (``prpd ros eval``) and the rig protocol
(``prpd ros eval --rig``), each trial recorded to its own bag.

``run_eval(...)`` is the callable the ``prpd`` CLI (and ``prpd main``) use: it starts the node set as
processes (sim + policy, plus the rig's bridge and perception nodes in the ``hardware`` chain), then
for each trial: open a bag, /prpd/reset, /prpd/enable, wait for the episode's end event, disable, close
the bag with the outcome. Ctrl-C, SIGTERM, a node that dies or a trial that times out close the bag as
``partial`` with the reason and stop the node set; the summary (CSV + JSON) is written in every case.
"""

from __future__ import annotations

import csv
import json
import math
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import rclpy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from prpd_core.contract import AGENT_DT, EPISODE_STEPS
from prpd_core.errors import PrpdError
from prpd_core.ros import launcher, policies
from prpd_core.ros.bag_recorder import DEFAULT_BAG_IMAGES, BagRecorder, image_stride
from prpd_core.ros.topics import CONTRACT_TOPICS, EVENT_QOS, LATCHED_QOS, LATCHED_TOPICS, RIG_TOPICS, TOPICS

MSG_CLASSES = {
    "rosgraph_msgs/msg/Clock": Clock,
    "geometry_msgs/msg/PoseStamped": PoseStamped,
    "std_msgs/msg/Bool": Bool,
    "std_msgs/msg/Float64": Float64,
    "std_msgs/msg/String": String,
    "sensor_msgs/msg/JointState": JointState,
    "trajectory_msgs/msg/JointTrajectory": JointTrajectory,
    "geometry_msgs/msg/WrenchStamped": WrenchStamped,
    "sensor_msgs/msg/CameraInfo": CameraInfo,
    "sensor_msgs/msg/Image": Image,
}
RIG_ANGLES_DEG = (0, 60, 120, 180)
RIG_RADIUS = 0.10


class TrialAbortError(Exception):
    """A trial that could not finish: the reason becomes the bag's outcome."""


@dataclass
class TrialResult:
    trial: int
    episode: int
    success: bool | None
    outcome: str
    partial: bool
    steps: int
    wall_s: float
    bag: str
    start_position: str = ""
    policy_sha256: str = ""
    extra: dict = field(default_factory=dict)


class RunnerNode(Node):
    """The runner's own node: service clients, the episode listener and the bag recorder's raw
    subscriptions (one bag open at a time)."""

    def __init__(self, topics: dict[str, str], context=None, rig: bool = False) -> None:
        super().__init__("prpd_trial_runner", context=context)
        self.reset_client = self.create_client(Trigger, TOPICS["reset"])
        self.enable_client = self.create_client(SetBool, TOPICS["enable"])
        if rig:  # on the rig the runner announces episodes and homes the bucket itself
            self.pub_episode = self.create_publisher(String, TOPICS["episode"], EVENT_QOS)
            self.pub_target = self.create_publisher(PoseStamped, TOPICS["bucket_target"], 10)
        self.events: list[dict] = []
        self.cond = threading.Condition()
        self.recorder: BagRecorder | None = None
        self.rec_lock = threading.Lock()
        self.latest: dict[str, object] = {}
        self.latched: dict[str, tuple[str, bytes]] = {}
        """The last message of each latched topic: every new bag starts with it, as a rosbag2 recording would."""
        self.received: Counter[str] = Counter()
        """Messages received per recorded topic (bucket targets: the policy's steps, and on the rig the
        runner's own homing targets)."""
        reliable = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
        for topic, msgtype in topics.items():
            qos = qos_profile_sensor_data if topic in RIG_TOPICS and "camera" in topic else reliable
            if topic in LATCHED_TOPICS:
                qos = LATCHED_QOS
            self.create_subscription(MSG_CLASSES[msgtype], topic, self._raw_cb(topic, msgtype), qos, raw=True)
        self.create_subscription(String, TOPICS["episode"], self.on_event, EVENT_QOS)
        self.create_subscription(PoseStamped, TOPICS["bucket_pose"], self._keep("bucket_pose"), reliable)
        self.create_subscription(PoseStamped, TOPICS["rock_pose"], self._keep("rock_pose"), reliable)
        self.create_subscription(Bool, TOPICS["rock_in_bucket"], self._keep("rock_in_bucket"), reliable)

    def _raw_cb(self, topic: str, msgtype: str):
        def cb(data: bytes) -> None:
            with self.rec_lock:
                self.received[topic] += 1
                if topic in LATCHED_TOPICS:
                    self.latched[topic] = (msgtype, data)
                rec = self.recorder
                if rec is not None:
                    rec.write(topic, msgtype, data)

        return cb

    def _keep(self, key: str):
        def cb(msg) -> None:
            self.latest[key] = msg

        return cb

    def on_event(self, msg: String) -> None:
        try:
            event = json.loads(msg.data)
        except json.JSONDecodeError:
            return
        with self.cond:
            self.events.append(event)
            self.cond.notify_all()

    def set_recorder(self, rec: BagRecorder | None) -> None:
        with self.rec_lock:
            self.recorder = rec
            if rec is not None:
                for topic, (msgtype, data) in self.latched.items():
                    rec.write(topic, msgtype, data)

    def wait_event(self, pred: Callable[[dict], bool], timeout: float, alive: Callable[[], None]) -> dict:
        """The first event (from now on or already received) matching ``pred``; ``alive()`` raises
        TrialAbortError when a node died."""
        t_end = time.monotonic() + timeout
        with self.cond:
            while True:
                for e in self.events:
                    if pred(e):
                        return e
                alive()
                left = t_end - time.monotonic()
                if left <= 0:
                    raise TrialAbortError("timeout")
                self.cond.wait(min(left, 0.5))

    def wait_service(self, client, timeout: float, alive: Callable[[], None]) -> None:
        t_end = time.monotonic() + timeout
        while not client.service_is_ready():
            alive()
            if time.monotonic() > t_end:
                raise TrialAbortError(f"service {client.srv_name} not available")
            time.sleep(0.1)

    def wait_matched(self, topics: list[str], timeout: float, alive: Callable[[], None]) -> None:
        """Until every topic has a publisher (discovery done), plus a moment for the reverse match."""
        t_end = time.monotonic() + timeout
        while not all(self.count_publishers(t) > 0 for t in topics):
            alive()
            if time.monotonic() > t_end:
                missing = [t for t in topics if self.count_publishers(t) == 0]
                raise TrialAbortError(f"no publisher on {', '.join(missing)}")
            time.sleep(0.1)
        time.sleep(0.5)

    def call(self, client, request, timeout: float, alive: Callable[[], None]):
        t_end = time.monotonic() + timeout
        self.wait_service(client, timeout, alive)
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        while not done.wait(0.2):
            alive()
            if time.monotonic() > t_end:
                raise TrialAbortError(f"service {client.srv_name} did not answer")
        return future.result()


class _Ros:
    """rclpy context + executor thread for the runner node, shut down in ``close()``."""

    def __init__(self, topics: dict[str, str], rig: bool = False) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = RunnerNode(topics, context=self.context, rig=rig)
        self.executor = MultiThreadedExecutor(num_threads=2, context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.thread.join(timeout=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@dataclass(frozen=True)
class EvalSettings:
    """What ``run_eval`` runs: ``policy`` (a policy file, or ``builtin:scripted`` / ``builtin:zero`` /
    ``builtin:constant:...``) at ``resolution_mm`` for ``trials`` episodes, one bag each under ``bags``
    (``bags/trial_000`` ...; the folder must not hold trials yet), through ``chain`` (``processed`` or
    ``hardware``), with ``dr_profile`` (``nominal`` or ``paper``); ``seed`` is the sim node's environment
    seed (trial i is its i-th episode); ``params`` a ROS 2 parameter YAML applied under these settings;
    ``mode`` ``lockstep`` or ``realtime``; ``bag_images`` the image recording profile (``all``,
    ``every:N``, ``none``)."""

    policy: str
    resolution_mm: float
    trials: int
    bags: str | Path
    chain: str = "processed"
    dr_profile: str = "nominal"
    seed: int = 0
    backend: str = "newton"
    params: str | None = None
    mode: str = "lockstep"
    trial_timeout: float | None = None
    startup_timeout: float = 900.0
    bag_images: str = DEFAULT_BAG_IMAGES

    def validated(self) -> EvalSettings:
        """Self after checking every value (one-line PrpdError); nothing has started yet."""
        if self.chain not in ("processed", "hardware"):
            raise PrpdError(f"--chain must be processed or hardware, got '{self.chain}'")
        if self.mode not in ("lockstep", "realtime"):
            raise PrpdError(f"--mode must be lockstep or realtime, got '{self.mode}'")
        if self.trials < 1:
            raise PrpdError(f"--trials must be at least 1, got {self.trials}")
        if not (math.isfinite(self.resolution_mm) and self.resolution_mm > 0):
            raise PrpdError(f"--resolution must be a positive number of mm, got {self.resolution_mm}")
        image_stride(self.bag_images)
        return self


def run_eval(settings: EvalSettings, log: Callable[[str], None] = print) -> dict:
    """Sim-in-the-loop trials through the nodes (what ``prpd ros eval`` runs); callable from Python.
    ``settings``: see ``EvalSettings``; ``log``: where progress lines go.

    Returns the summary (also written to ``bags/summary.json`` and ``bags/summary.csv``): the metadata,
    ``trials``, ``completed``, ``successes``, ``success_rate`` (over completed trials, None if none),
    ``interrupted``, ``bags`` (paths) and ``results`` (one dict per trial). Raises PrpdError for bad
    arguments or a node set that does not come up, KeyboardInterrupt after Ctrl-C / SIGTERM (the summary
    and the partial bag are written first). Signal handling is installed only on the main thread."""
    st = settings.validated()
    policy, resolution_mm, trials, chain, mode = st.policy, st.resolution_mm, st.trials, st.chain, st.mode
    pol = policies.load(policy)  # fail early on a bad file, and for the hash
    bags = launcher.claim_bag_folder(st.bags)
    sim_time = mode == "lockstep"
    common = {"use_sim_time": True}
    bucket = policies.trained_bucket(pol)  # None: the sim node keeps its default fork
    simulated = bucket or policies.default_bucket()
    source = "as the policy was trained" if bucket else "the simulator's default"
    log(f"fork, {source}: {policies.format_bucket(simulated)}")
    overrides = {
        "sim": {
            "resolution_mm": float(resolution_mm),
            "dr_profile": st.dr_profile,
            "backend": st.backend,
            "seed": int(st.seed),
            "mode": mode,
            "chain": chain,
            **{f"bucket_{k}": v for k, v in (bucket or {}).items()},
        },
        "policy": {
            **common,
            "policy": str(Path(policy).resolve()) if not policy.startswith("builtin:") else policy,
            "trigger": "on_input" if sim_time else "timer",
        },
        "ur5e_bridge": dict(common),
        "force_detector": dict(common),
        "bucket_state": dict(common),
        "rock_detector": {**common, "hold_last_s": -1.0},  # lockstep: a hidden rock must not stall the loop
    }
    kind = "sim" if chain == "processed" else "sim-hardware"
    wait_topics = [TOPICS[k] for k in ("episode", "rock_pose", "bucket_pose", "rock_in_bucket", "bucket_target")]
    specs = launcher.node_set(kind, overrides)
    params_file = launcher.write_params(specs, bags / "params.yaml", launcher.load_params_file(st.params))
    topics = dict(CONTRACT_TOPICS)
    if chain == "hardware":
        topics.update(RIG_TOPICS)
    timeout = st.trial_timeout or max(120.0, EPISODE_STEPS * 2.0)
    base_meta = {
        "policy": policy,
        "policy_sha256": pol.sha256,
        "resolution_mm": float(resolution_mm),
        "dr_profile": st.dr_profile,
        "seed": int(st.seed),
        "chain": chain,
        "mode": mode,
        "backend": st.backend,
        "bucket": simulated,
        "agent_dt": AGENT_DT,
        "episode_steps": EPISODE_STEPS,
        "bag_images": st.bag_images,
    }
    results: list[TrialResult] = []
    group = launcher.ProcessGroup(specs, params_file, bags / "logs")
    ros = None
    interrupted = False
    with launcher.sigterm_as_interrupt():  # SIGTERM closes the open bag as Ctrl-C does
        try:
            group.start()
            ros = _Ros(topics)
            node = ros.node

            def alive() -> None:
                dead = group.crashed()
                if dead:
                    name, code = dead[0]
                    raise TrialAbortError(f"node crash: {name} exited with {code}")

            log(
                f"nodes started ({', '.join(s.name for s in specs)}), logs in {bags / 'logs'}; "
                f"waiting for the sim node (a first simulator run compiles kernels for minutes)"
            )
            try:
                node.wait_service(node.reset_client, st.startup_timeout, alive)
                node.wait_service(node.enable_client, 60.0, alive)
                node.wait_matched(wait_topics, 60.0, alive)
            except TrialAbortError as exc:
                raise PrpdError(f"the node set did not come up: {exc}\n{_tails(group)}") from None
            node.call(node.enable_client, SetBool.Request(data=False), 60.0, alive)
            for i in range(trials):
                res = _sim_trial(node, i, bags, base_meta, timeout, alive, log, results)
                if res.outcome.startswith("node crash"):
                    log(_tails(group))
                    break
        except KeyboardInterrupt:
            interrupted = True
            log("interrupted: closing the open bag as partial and stopping the nodes")
        finally:
            if ros is not None:
                rec = ros.node.recorder
                if rec is not None and not rec.closed:  # interrupted mid-trial
                    rec.close(outcome="interrupted", partial=True)
                    results.append(TrialResult(len(results), -1, None, "interrupted", True, 0, 0.0, str(rec.path)))
                ros.close()
            group.stop()
    summary = _summarise(results, base_meta, bags, interrupted)
    log(format_table(summary))
    if interrupted:
        raise KeyboardInterrupt
    return summary


def _sim_trial(
    node: RunnerNode, i: int, bags: Path, base_meta: dict, timeout: float, alive, log, results: list
) -> TrialResult:
    """One trial; its result is appended to ``results`` even when it is interrupted (then re-raised)."""
    path = bags / f"trial_{i:03d}"
    t0 = time.monotonic()
    rec = BagRecorder(path, {**base_meta, "trial_index": i, "start_position": "simulator (seeded)"},
                      images=base_meta["bag_images"])
    node.set_recorder(rec)
    episode, steps, success = -1, 0, None
    outcome, partial = "interrupted", True
    try:
        node.call(node.enable_client, SetBool.Request(data=False), 30.0, alive)
        resp = node.call(node.reset_client, Trigger.Request(), 120.0, alive)
        if not resp.success:
            raise TrialAbortError(f"reset refused: {resp.message}")
        episode = int(resp.message.split()[1])
        try:  # the start event only adds the ground truth to the metadata: don't insist on it
            start = node.wait_event(lambda e: e.get("event") == "start" and e.get("episode") == episode, 5.0, alive)
            rec.update_metadata({"episode": episode, "truth_at_start": start.get("truth", {})})
        except TrialAbortError:
            rec.update_metadata({"episode": episode})
        resp = node.call(node.enable_client, SetBool.Request(data=True), 30.0, alive)
        if not resp.success:
            raise TrialAbortError(f"enable refused: {resp.message}")
        end = node.wait_event(lambda e: e.get("event") == "end" and e.get("episode") == episode, timeout, alive)
        success, steps = bool(end["success"]), int(end["steps"])
        node.call(node.enable_client, SetBool.Request(data=False), 30.0, alive)
        time.sleep(0.1)  # let the last messages reach the recorder
        outcome, partial = ("success" if success else "failure"), False
    except TrialAbortError as exc:
        outcome = str(exc)
    finally:
        node.set_recorder(None)
        wall = round(time.monotonic() - t0, 2)
        rec.close(outcome=outcome, partial=partial, extra={"success": success, "steps": steps, "wall_s": wall})
        res = TrialResult(
            i,
            episode,
            success,
            outcome,
            partial,
            steps,
            wall,
            str(path),
            "simulator (seeded)",
            base_meta["policy_sha256"],
        )
        results.append(res)
        log(
            f"trial {i}: episode {episode} {outcome}{' (partial)' if partial else ''} after {steps} steps, "
            f"{wall:.1f} s, bag {path}"
        )
    return res


def _tails(group: launcher.ProcessGroup) -> str:
    return "\n".join(f"--- {s.name}.log ---\n{group.log_tail(s.name, 8)}" for s in group.specs)


def _summarise(results: list[TrialResult], meta: dict, bags: Path, interrupted: bool) -> dict:
    done = [r for r in results if not r.partial]
    n_succ = sum(1 for r in done if r.success)
    summary = {
        **meta,
        "trials": len(results),
        "completed": len(done),
        "successes": n_succ,
        "success_rate": (n_succ / len(done)) if done else None,
        "interrupted": interrupted,
        "bags": [r.bag for r in results],
        "results": [asdict(r) for r in results],
    }
    bags.mkdir(parents=True, exist_ok=True)
    (bags / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    with open(bags / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        cols = [
            "trial",
            "episode",
            "success",
            "outcome",
            "partial",
            "steps",
            "wall_s",
            "start_position",
            "bag",
        ]
        w.writerow(cols)
        for r in results:
            w.writerow([getattr(r, c) for c in cols])
    return summary


def format_table(summary: dict) -> str:
    """The printed success table."""
    rows = summary["results"]
    lines = [
        f"{'trial':>5}  {'outcome':<22} {'steps':>5} {'wall s':>7}  bag",
        f"{'-' * 5}  {'-' * 22} {'-' * 5} {'-' * 7}  {'-' * 20}",
    ]
    for r in rows:
        out = r["outcome"] + (" *" if r["partial"] else "")
        lines.append(f"{r['trial']:>5}  {out:<22} {r['steps']:>5} {r['wall_s']:>7.1f}  {r['bag']}")
    rate = summary["success_rate"]
    lines.append(
        f"success {summary['successes']}/{summary['completed']} completed trials"
        + (f" = {100 * rate:.1f} %" if rate is not None else "")
        + f"  (policy {summary['policy_sha256'][:12]}, Δ {summary['resolution_mm']} mm, "
        f"DR {summary['dr_profile']}, chain {summary['chain']})"
        + ("; * = partial trial, kept" if any(r["partial"] for r in rows) else "")
    )
    return "\n".join(lines)
