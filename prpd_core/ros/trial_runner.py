"""Sim-in-the-loop evaluation through the nodes (``prpd ros eval``), each trial recorded to its own bag.

``run_eval(EvalSettings(...))`` is what the ``prpd`` CLI (and ``prpd main``) call: it starts the node set
as processes (sim + policy, plus the rig's bridge and perception nodes in the ``hardware`` chain), then for
each trial: open a bag, /prpd/reset, /prpd/enable, wait for the episode's end event, disable, close the
bag with the outcome. The ``EvalSession`` around it closes a bag cut short by Ctrl-C, SIGTERM, a dead node
or a timeout as ``partial`` with the reason, stops the nodes and writes the summary in every case.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from std_srvs.srv import SetBool, Trigger

from prpd_core.contract import AGENT_DT, EPISODE_STEPS
from prpd_core.errors import PrpdError
from prpd_core.robot import policies
from prpd_core.ros import launcher
from prpd_core.ros.bag_recorder import DEFAULT_BAG_IMAGES, BagRecorder, image_stride
from prpd_core.ros.eval_session import EvalSession, TrialResult
from prpd_core.ros.runner_node import RunnerNode, TrialAbortError
from prpd_core.ros.topics import CONTRACT_TOPICS, RIG_TOPICS, TOPICS


@dataclass(frozen=True)
class EvalSettings:
    """What ``run_eval`` runs: ``policy`` (a policy file, or ``builtin:scripted`` / ``builtin:zero`` /
    ``builtin:constant:...``) at ``resolution_mm`` for ``trials`` episodes, one bag each under ``bags``
    (``bags/trial_000`` ...; the folder must not hold trials yet), through ``chain`` (``processed`` or
    ``hardware``), with ``dr_profile`` (``nominal`` or ``paper``); ``seed`` is the sim node's environment
    seed (trial i is its i-th episode); ``params`` a ROS 2 parameter YAML applied under these settings;
    ``mode`` ``lockstep`` or ``realtime``; ``bag_images`` the image recording profile (``all``,
    ``every:N``, ``none``); ``rock`` the simulated rock (a spec of ``prpd_core.sim.rocks``) and ``ground`` its
    ground (a preset of ``prpd_core.sim.grounds``)."""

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
    rock: str = "random"
    ground: str = "silica_sand"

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
        from prpd_core.sim.grounds import parse_ground
        from prpd_core.sim.rocks import parse_rock

        parse_rock(self.rock)
        parse_ground(self.ground)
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
            "rock": st.rock,
            "ground": st.ground,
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
        "rock": st.rock,
        "ground": st.ground,
    }
    session = EvalSession(st.bags, base_meta, topics, log=log)
    with session:
        session.start_nodes(specs, launcher.load_params_file(st.params))
        node = session.node
        log(
            f"nodes started ({', '.join(s.name for s in specs)}), logs in {session.bags / 'logs'}; "
            f"waiting for the sim node (a first simulator run compiles kernels for minutes)"
        )
        try:
            node.wait_service(node.reset_client, st.startup_timeout, session.alive)
            node.wait_service(node.enable_client, 60.0, session.alive)
            node.wait_matched(wait_topics, 60.0, session.alive)
        except TrialAbortError as exc:
            raise PrpdError(f"the node set did not come up: {exc}\n{session.log_tails()}") from None
        node.call(node.enable_client, SetBool.Request(data=False), 60.0, session.alive)
        for i in range(trials):
            res = _sim_trial(node, i, session.bags, base_meta, timeout, session.alive, log, session.results)
            if res.outcome.startswith("node crash"):
                log(session.log_tails())
                break
    return session.summary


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
        log(f"trial {i}: episode {episode} running, policy enabled")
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
