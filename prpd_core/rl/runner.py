"""The training loop: rollouts, updates, the resolution schedule, logging, checkpoints, the policy file.

``Runner(cfg, out_dir).train()`` runs PRPD, fixed-resolution PPO or "Mix" as the config says. The
runner owns the loop and the files; the maths lives in ``learner.py`` and ``transfer.py`` (PPO) and in
``offpolicy/`` (``policy.algo`` sac, esac, tqc, redq, iql).

Files in ``out_dir``: ``config.yaml`` (resolved), ``run_info.json`` (versions, git commit, seed),
``metrics.jsonl`` (+ ``tb/``), ``checkpoint.pt`` (every ``log.checkpoint_interval`` iterations and at
every shift), ``policy.npz`` (the contract's policy file) and ``summary.json``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from prpd_core.errors import PrpdError
from prpd_core.machine import cpu_ticks
from prpd_core.progress import Progress
from prpd_core.provenance import git_commit, versions
from prpd_core.rl.checkpoint import load_checkpoint, save_checkpoint
from prpd_core.rl.config import RunConfig, config_from_dict
from prpd_core.rl.envs import EnvFactory, VecEnv, make_env_factory, make_mix_env
from prpd_core.rl.evaluate import run_episodes
from prpd_core.rl.fork import check_fork, scheduler_at_fork, shift_checkpoint, shift_checkpoints
from prpd_core.rl.history import widen_history, with_history
from prpd_core.rl.learner import Learner
from prpd_core.rl.metrics import MetricsLog, read_metrics
from prpd_core.rl.networks import ActorCritic, Hidden, QNetwork
from prpd_core.rl.offpolicy import OffPolicyLearner, SquashedGaussianActor, build_actor, build_learner
from prpd_core.rl.policy_file import save_policy
from prpd_core.rl.scheduler import ResolutionScheduler
from prpd_core.rl.storage import RolloutStorage
from prpd_core.rl.tasks import resolve_task

log = logging.getLogger(__name__)

CHECKPOINT = "checkpoint.pt"
REPLAY = "replay.pt"
"""An off-policy learner's replay at the last checkpoint (its own file: up to ~90 MB, never archived)."""
POLICY = "policy.npz"
BUDGET_KEYS = ("max_iterations", "max_wall_s")
"""``schedule`` keys a resumed run may change: they bound the run, they do not change what it learns."""
NETWORK_KEYS = ("arch", "hidden", "lstm_size", "activation")
"""``policy`` keys a warm start's source run must share with this one (the networks' shapes)."""


EVALUATION_PURPOSES = ("evaluation", "final_test", "probe")
"""The trainer's deterministic evaluations: periodic, the final test's confirmation, auto_interval's probes."""


def evaluation_seed(seed: int, iteration: int, purpose: str) -> int:
    """The scene seed of a deterministic evaluation of run ``seed`` at ``iteration`` (NumPy ``SeedSequence``):
    the same evaluation draws the same episodes in every run that reaches it, however often it was resumed."""
    entropy = [seed, iteration, EVALUATION_PURPOSES.index(purpose)]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0])


def without_budget(config: dict) -> dict:
    """A config dict without the budget keys (``BUDGET_KEYS``), the part a resumed run may change."""
    schedule = {k: v for k, v in config.get("schedule", {}).items() if k not in BUDGET_KEYS}
    return {**config, "schedule": schedule}


def differing_keys(a: dict, b: dict, prefix: str = "") -> list[str]:
    """Dotted paths of the entries that differ between two nested config dicts."""
    keys = []
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            keys += differing_keys(va, vb, f"{prefix}{k}.")
        elif va != vb:
            keys.append(f"{prefix}{k}")
    return keys


@dataclass
class TrainResult:
    """What a finished (or budget-stopped) run achieved."""

    out_dir: Path
    policy_path: Path
    finished: bool
    iterations: int
    samples: int
    wall_s: float
    schedule: dict
    stop_reason: str


def _mask_hidden(hidden: Hidden, dones: torch.Tensor) -> Hidden:
    if hidden is None:
        return None
    keep = (~dones).float().view(1, -1, 1)
    return hidden[0] * keep, hidden[1] * keep


def build_policy(cfg: RunConfig, frame_obs: int, num_actions: int) -> ActorCritic | SquashedGaussianActor:
    """The policy network the config's ``policy`` section describes, for observations of ``frame_obs`` values:
    PPO's actor-critic, or the off-policy learners' squashed-Gaussian actor."""
    pol = cfg.policy
    if pol.algo != "ppo":
        return build_actor(cfg, frame_obs * pol.obs_history, num_actions)
    return ActorCritic(frame_obs * pol.obs_history, num_actions, pol.arch, tuple(pol.hidden), pol.lstm_size,
                       pol.activation, pol.init_std, pol.obs_history)


def write_policy_file(path: Path, ac: ActorCritic | SquashedGaussianActor, cfg: RunConfig, layout: dict,
                      scheduler: ResolutionScheduler, iteration: int, samples: int, elapsed_s: float,
                      last_eval: float | None) -> None:
    """The contract's policy file of an actor (critic weights dropped) with the run's provenance."""
    state = {k: v for k, v in ac.state_dict().items() if not k.startswith("critic.")}
    per_res = {str(h.resolution): h.last_success for h in scheduler.history}
    provenance = {
        "task": cfg.env.task, "mode": cfg.schedule.mode, "seed": cfg.seed,
        "schedule": scheduler.state_dict(), "final_success_per_resolution": per_res,
        "eval_success_finest": last_eval, "finest_resolution": cfg.schedule.resolutions()[-1],
        "iterations": iteration, "samples": samples, "wall_s": round(elapsed_s, 3),
        "config": cfg.to_dict(), "code_version": git_commit(), "versions": versions(),
    }
    action_max = resolve_task(cfg.env.task).action_scale(cfg.env.options, len(layout["action"]))
    save_policy(path, state, ac.architecture(), layout, action_max, provenance)


def export_checkpoint(run_dir: str | Path, path: str | Path) -> Path:
    """Write the policy file of ``run_dir``'s last checkpoint to ``path``, leaving the run untouched.

    For a run that is still going or was killed: the checkpoint's actor, scheduler and counters, nothing
    else is read or written (no environment is built).
    """
    ckpt = Path(run_dir) / CHECKPOINT
    payload, meta = load_checkpoint(ckpt)
    try:
        cfg = config_from_dict(meta["config"])
        layout = meta.get("layout") or resolve_task(cfg.env.task).layout  # older checkpoints: the task's own
        ac = build_policy(cfg, len(layout["observation"]), len(layout["action"]))
        ac.load_state_dict(payload["actor_critic"])
        scheduler = ResolutionScheduler.from_state_dict(meta["scheduler"])
        write_policy_file(Path(path), ac, cfg, layout, scheduler, meta["iteration"], meta["samples"], meta["elapsed_s"],
                          meta.get("last_eval"))
    except (KeyError, RuntimeError, ValueError, TypeError) as exc:
        raise PrpdError(f"checkpoint {ckpt} cannot be exported: {str(exc).splitlines()[0]}") from exc
    return Path(path)


class Runner:
    """Trains one configured run into ``out_dir``; ``resume=True`` continues from its checkpoint."""

    def __init__(self, cfg: RunConfig, out_dir: str | Path, make_env: EnvFactory | None = None,
                 resume: bool = False, progress: bool | None = None, fork: str | Path | None = None) -> None:
        self.cfg, self.out_dir = cfg, Path(out_dir)
        self.make_env = make_env or make_env_factory(cfg.env)
        self.progress = cfg.log.progress if progress is None else progress
        if cfg.torch_threads:
            torch.set_num_threads(cfg.torch_threads)
        torch.manual_seed(cfg.seed)
        sched = cfg.schedule
        rungs = [sched.resolutions()[-1]] if sched.mode == "mix" else sched.resolutions()
        self.scheduler = ResolutionScheduler(rungs, sched.middle_target, sched.final_target)
        self.finest = sched.resolutions()[-1]
        self.eval_resolution = cfg.log.eval_resolution or self.finest
        self.iteration, self.samples, self.elapsed = 0, 0, 0.0
        self._ticks = cpu_ticks()
        self.env: VecEnv | None = None
        self.env_resolution: float | None = None
        self.eval_envs: dict[tuple[float, int], VecEnv] = {}
        """Deterministic-evaluation envs by (resolution, num_envs), built once each."""
        self.schedule_record: dict[str, Any] = {}
        """What the scheduler's evaluations found in the iteration in flight: the final test's confirmation
        (``schedule.final_test: evaluation``) and the rungs probed at a shift (``schedule.auto_interval``)."""
        self.last_eval: float | None = None
        self.obs: torch.Tensor | None = None
        self.hidden: Hidden = None
        self.prev_hidden: Hidden = None
        probe = self._build_env(self.scheduler.resolution, seed=cfg.seed)
        self.num_obs, self.num_actions = probe.num_obs, probe.num_actions
        self.layout = resolve_task(cfg.env.task).layout_for(self.num_obs // cfg.policy.obs_history, self.num_actions)
        self.ac = build_policy(cfg, self.num_obs // cfg.policy.obs_history, self.num_actions)
        self.offpolicy = cfg.policy.algo != "ppo"
        if self.offpolicy:
            self.learner: Learner | OffPolicyLearner = build_learner(cfg, self.ac)
        else:
            self.q_net = QNetwork(self.num_obs, self.num_actions, tuple(cfg.transfer.q_hidden), cfg.policy.activation)
            self.learner = Learner(self.ac, self.q_net, cfg.ppo, cfg.transfer, seed=cfg.seed)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        start_record: dict[str, Any] = {}  # what this start changed, for run_info.json
        resume_iteration, prefix = None, []
        if resume:
            resume_iteration, budget_change = self._resume()
            if budget_change:
                start_record["budget_change"] = budget_change
            replay = self._resume_replay()
            if replay is not None:
                start_record["replay"] = replay
        elif fork is not None:
            resume_iteration, start_record["fork"] = self._fork(Path(fork))
            prefix = self._fork_prefix(Path(fork), resume_iteration)  # the source's iterations: this run's too
        elif cfg.warm_start.checkpoint:
            start_record["warm_start"] = self._load_warm_start(Path(cfg.warm_start.checkpoint), cfg.warm_start.std)
        if resume_iteration is None:
            self.env, self.env_resolution = probe, self.scheduler.resolution
        else:
            self._close(probe)
        start_record.update(self._retire_previous_end(fresh=not resume))
        self._write_run_info(resumed=resume, start_record=start_record)
        self.metrics = MetricsLog(self.out_dir, cfg.log.tensorboard, resume_iteration if resume else None)
        for row in prefix:
            self.metrics.write(row)

    # -- environments ---------------------------------------------------------------------------
    def _build_env(self, resolution: float, seed: int) -> VecEnv:
        if self.cfg.schedule.mode == "mix":
            env = make_mix_env(self.make_env, self.cfg.schedule.resolutions(), self.cfg.env.num_envs, seed)
        else:
            env = self.make_env(resolution, self.cfg.env.num_envs, seed)
        return with_history(env, self.cfg.policy.obs_history)

    def _env_seed(self) -> int:
        """Distinct, reproducible environment seeds per rung and per (re)start point."""
        return self.cfg.seed * 1_000_003 + 7919 * (self.scheduler.stage + 1) + self.iteration

    def _ensure_env(self) -> VecEnv:
        if self.env is None or self.env_resolution != self.scheduler.resolution:
            self._close(self.env)
            self.env = self._build_env(self.scheduler.resolution, self._env_seed())
            self.env_resolution = self.scheduler.resolution
            self.obs = None
        return self.env

    @staticmethod
    def _close(env: Any) -> None:
        if env is not None and hasattr(env, "close"):
            env.close()

    # -- files ----------------------------------------------------------------------------------
    def _retire_previous_end(self, fresh: bool) -> dict[str, Any]:
        """Remove the ``summary.json`` of an earlier end of the run in ``out_dir`` (a resume with a raised budget,
        or a fresh start in an old run's folder), and on a fresh start the old run's ``policy.npz`` and shift
        checkpoints: while this start trains, the folder holds no result that is not its own (an experiment driver
        reads a summary as "finished", and forks from a shift checkpoint). What they said goes into this start's
        ``run_info.json`` record."""
        record: dict[str, Any] = {}
        summary = self.out_dir / "summary.json"
        if summary.is_file():
            try:
                old = json.loads(summary.read_text())
            except ValueError:
                old = {}
            keys = ("finished", "iterations", "samples", "wall_s", "stop_reason")
            record["previous_summary"] = {k: old.get(k) for k in keys} if isinstance(old, dict) else {}
            summary.unlink()
        policy = self.out_dir / POLICY
        if fresh and policy.is_file():
            record["previous_policy_sha256"] = hashlib.sha256(policy.read_bytes()).hexdigest()
            policy.unlink()
        if fresh:  # an old run's shift checkpoints would be forked from as this run's
            for old in shift_checkpoints(self.out_dir):
                old.unlink()
        return record

    def _write_run_info(self, resumed: bool, start_record: dict[str, Any]) -> None:
        (self.out_dir / "config.yaml").write_text(yaml.safe_dump(self.cfg.to_dict(), sort_keys=False))
        info_path = self.out_dir / "run_info.json"
        info = json.loads(info_path.read_text()) if resumed and info_path.exists() else {"starts": []}
        info.update({"seed": self.cfg.seed, "task": self.cfg.env.task, "mode": self.cfg.schedule.mode})
        start = {"time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "iteration": self.iteration,
                 "versions": versions(), **start_record}
        info["starts"].append(start)
        info_path.write_text(json.dumps(info, indent=2))

    def _checkpoint_meta(self) -> dict:
        return {
            "iteration": self.iteration, "samples": self.samples, "elapsed_s": self.elapsed,
            "scheduler": self.scheduler.state_dict(), "learning_rate": self.learner.learning_rate,
            "config": self.cfg.to_dict(), "has_prev": self.learner.prev is not None,
            "last_eval": self.last_eval, "layout": self.layout,
        }

    def save_checkpoint(self, shift: bool = False) -> None:
        """Write ``checkpoint.pt`` (and an off-policy learner's replay); at a ``shift`` of a PPO run also keep a
        copy as ``shiftN.pt``, the point a variant may fork from (``prpd_core/rl/fork.py``)."""
        tensors: dict[str, Any] = {
            "actor_critic": self.ac.state_dict(), **self.learner.state_tensors(),
            "torch_rng": torch.get_rng_state(),
            "learner_rng": self.learner.generator.get_state(),
        }
        if self.learner.prev is not None:
            tensors["prev_policy"] = self.learner.prev.state_dict()
        replay = self.learner.replay_state()
        if replay is not None:  # first: a checkpoint never points at a replay that is not there yet
            save_checkpoint(self.out_dir / REPLAY, {"replay": replay}, {"iteration": self.iteration})
        save_checkpoint(self.out_dir / CHECKPOINT, tensors, self._checkpoint_meta())
        if shift and not self.offpolicy:
            save_checkpoint(shift_checkpoint(self.out_dir, self.scheduler.stage), tensors,
                            {**self._checkpoint_meta(), "shift": True})

    def _machine_share(self) -> dict[str, float]:
        """What else the machine did during this iteration, beside its wall time: the 1-minute load average
        and the share of CPU time stolen by the hypervisor since the previous iteration."""
        out = {"load_1m": os.getloadavg()[0]}
        ticks, self._ticks = self._ticks, cpu_ticks()
        if ticks and self._ticks and self._ticks[0] > ticks[0]:
            out["cpu_steal"] = (self._ticks[1] - ticks[1]) / (self._ticks[0] - ticks[0])
        return out

    def _load_warm_start(self, path: Path, std: float | None) -> dict[str, Any]:
        """Copy another run's actor-critic and Q network into this one; returns their provenance."""
        payload, meta = load_checkpoint(path)
        source = config_from_dict(meta.get("config") or {})
        differing = [f"policy.{k}" for k in NETWORK_KEYS
                     if getattr(source.policy, k) != getattr(self.cfg.policy, k)]
        if source.env.task != self.cfg.env.task:
            differing.insert(0, "env.task")
        old_k, new_k = source.policy.obs_history, self.cfg.policy.obs_history
        if old_k > new_k:
            differing.append(f"policy.obs_history ({old_k} frames, this run {new_k})")
        if differing:
            raise PrpdError(f"warm_start: {path} was trained with other networks or task ({', '.join(differing)})")
        try:
            ac_state, q_state = payload["actor_critic"], payload["q_net"]
            if old_k < new_k:
                ac_state, q_state = widen_history(ac_state, q_state, len(self.layout["observation"]), old_k, new_k)
            self.ac.load_state_dict(ac_state)
            self.q_net.load_state_dict(q_state)
        except (KeyError, RuntimeError, ValueError) as exc:
            raise PrpdError(f"warm_start: {path} does not fit this run's networks: "
                            f"{str(exc).splitlines()[0]}") from exc
        loaded_std = self.ac.log_std.detach().exp().tolist()
        if std is not None:
            with torch.no_grad():
                self.ac.log_std.fill_(math.log(std))
        return {"checkpoint": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                "source_iteration": meta["iteration"], "source_samples": meta["samples"],
                "source_elapsed_s": meta["elapsed_s"], "source_schedule": meta["scheduler"],
                "loaded_std": loaded_std, "std": self.ac.log_std.detach().exp().tolist(),
                "source_obs_history": old_k}

    def _resume(self) -> tuple[int, dict[str, list]]:
        """Restore the run in ``out_dir``; returns its iteration and the budget keys that changed."""
        payload, meta = load_checkpoint(self.out_dir / CHECKPOINT)
        saved, current, differing = self._differing(meta)
        if differing:
            raise PrpdError(f"--resume: the config differs from the one {self.out_dir / CHECKPOINT} used in "
                            f"{', '.join(differing)}; only schedule.{' and schedule.'.join(BUDGET_KEYS)} may change")
        budget_change = {k: [saved["schedule"].get(k), current["schedule"][k]] for k in BUDGET_KEYS
                         if saved["schedule"].get(k) != current["schedule"][k]}
        self._restore(self.out_dir / CHECKPOINT, payload, meta)
        return self.iteration, budget_change

    def _fork(self, path: Path) -> tuple[int, dict[str, Any]]:
        """Restore another run's shift checkpoint into this run (``prpd_core/rl/fork.py``); returns its iteration
        and the provenance for run_info.json."""
        payload, meta = load_checkpoint(path)
        saved, current, differing = self._differing(meta)
        check_fork(path, meta, saved, current, differing)
        self._restore(path, payload, meta)
        self.scheduler = scheduler_at_fork(meta["scheduler"], self.cfg.schedule.resolutions())
        info = path.parent / "run_info.json"
        starts = json.loads(info.read_text()).get("starts", []) if info.is_file() else []
        return self.iteration, {
            "checkpoint": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "iteration": self.iteration, "stage": self.scheduler.stage, "differing": differing,
            "source_starts": [s for s in starts if s.get("iteration", 0) < self.iteration]}

    @staticmethod
    def _fork_prefix(path: Path, iteration: int) -> list[dict]:
        """The metrics rows of the forked run's iterations before ``iteration``, from beside its checkpoint."""
        rows = read_metrics(path.parent / "metrics.jsonl")[:iteration]
        if [r.get("iteration") for r in rows] != list(range(iteration)):
            raise PrpdError(f"--fork: {path.parent / 'metrics.jsonl'} lacks iterations before {iteration}, the "
                            "checkpoint's: the fork needs the source's metrics to account its time")
        return rows

    def _differing(self, meta: dict) -> tuple[dict, dict, list[str]]:
        """(the checkpoint's config, this run's, the keys but the budget's in which they differ)."""
        # Through the config loader, so sections added since the checkpoint was written take their defaults.
        saved, current = config_from_dict(meta.get("config") or {}).to_dict(), self.cfg.to_dict()
        return saved, current, differing_keys(without_budget(saved), without_budget(current))

    def _restore(self, path: Path, payload: dict, meta: dict) -> None:
        """Load a checkpoint's networks, optimiser, random streams, scheduler and counters."""
        try:
            self.ac.load_state_dict(payload["actor_critic"])
            self.learner.load_state_tensors(payload)
            if meta["has_prev"]:
                self.learner.freeze_previous_policy()
                self.learner.prev.load_state_dict(payload["prev_policy"])
            torch.set_rng_state(payload["torch_rng"])
            self.learner.generator.set_state(payload["learner_rng"])
        except (KeyError, RuntimeError, ValueError) as exc:
            raise PrpdError(f"checkpoint {path} does not match this config: {str(exc).splitlines()[0]}") from exc
        self.scheduler = ResolutionScheduler.from_state_dict(meta["scheduler"])
        self.iteration, self.samples, self.elapsed = meta["iteration"], meta["samples"], meta["elapsed_s"]
        self.learner.learning_rate = meta["learning_rate"]
        self.last_eval = meta.get("last_eval")

    def _resume_replay(self) -> str | None:
        """An off-policy learner's replay from ``replay.pt`` when it belongs to the checkpoint's iteration;
        otherwise the replay starts empty, and the log says so. Returns what happened (None: no replay)."""
        if self.learner.replay_state() is None:
            return None
        path = self.out_dir / REPLAY
        try:
            payload, meta = load_checkpoint(path)
            if meta.get("iteration") != self.iteration:
                raise PrpdError(f"{path} is from iteration {meta.get('iteration')}, the checkpoint from "
                                f"{self.iteration}")
            self.learner.load_replay_state(payload["replay"])
        except (PrpdError, KeyError, ValueError) as exc:
            reason = str(exc).splitlines()[0]
            log.warning("resume: the replay starts empty (%s)", reason)
            return f"empty: {reason}"
        return f"restored {int(payload['replay']['counters'][0]):,} transitions from {path}"

    def write_policy(self, path: Path | None = None) -> Path:
        path = path or self.out_dir / POLICY
        write_policy_file(path, self.ac, self.cfg, self.layout, self.scheduler, self.iteration, self.samples,
                          self.elapsed, self.last_eval)
        return path

    # -- one iteration --------------------------------------------------------------------------
    def _rollout(self, storage: RolloutStorage) -> dict[str, Any]:
        env = self._ensure_env()
        if self.obs is None:
            self.obs = env.reset()
            self.hidden = self.ac.initial_hidden(env.num_envs)
            self.prev_hidden = self.ac.initial_hidden(env.num_envs)
        storage.clear()
        storage.hidden0 = None if self.hidden is None else (self.hidden[0].clone(), self.hidden[1].clone())
        t_sim = t_act = 0.0
        succ_count, ep_count, reward_sum, rocks_lost = 0, 0, 0.0, 0
        res_of_env = getattr(env, "resolution_of_env", None)
        by_res: dict[float, list[int]] = {}
        for _ in range(self.cfg.ppo.num_steps):
            t0 = time.perf_counter()
            actions, log_prob, values, mu, sigma, next_hidden = self.learner.act(self.obs, self.hidden)
            t1 = time.perf_counter()
            obs, rewards, dones, extras = env.step(actions.clamp(-1.0, 1.0))
            t_sim += time.perf_counter() - t1
            t_act += t1 - t0
            dones = dones.bool()
            time_outs = extras.get("time_outs", torch.zeros_like(dones)).bool()
            storage.add(self.obs, actions, log_prob, values, mu, sigma, rewards.float(), dones, time_outs)
            reward_sum += float(rewards.float().mean())
            if bool(dones.any()) and "final_observation" in extras:
                final_obs = extras["final_observation"].float()
                storage.add_final(dones, final_obs, *self.learner.evaluate(final_obs, next_hidden))
            if bool(dones.any()):
                success = extras["success"].bool()
                ended = dones if res_of_env is None else dones & (res_of_env == self.finest)
                succ_count += int((success & ended).sum())
                rocks_lost += int(extras.get("episode", {}).get("rock_lost", 0))
                ep_count += int(ended.sum())
                if res_of_env is not None:
                    for r in res_of_env.unique().tolist():
                        m = dones & (res_of_env == r)
                        acc = by_res.setdefault(r, [0, 0])
                        acc[0] += int((success & m).sum())
                        acc[1] += int(m.sum())
            self.obs, self.hidden = obs, _mask_hidden(next_hidden, dones)
        out: dict[str, Any] = {"time_sim_s": t_sim, "time_act_s": t_act, "episodes": ep_count,
                               "reward_per_step": reward_sum / self.cfg.ppo.num_steps,
                               "success": succ_count / ep_count if ep_count else None, "rocks_lost": rocks_lost}
        for r, (s, n) in by_res.items():
            out[f"success_res_{r:g}"] = s / n if n else None
        return out

    def _evaluate_finest(self) -> float:
        """The periodic evaluation: ``log.eval_episodes`` deterministic episodes at ``eval_resolution``."""
        return self._deterministic_success(self.eval_resolution, self.cfg.log.eval_episodes, "evaluation")

    def _confirm_final(self) -> float:
        """The final test's confirming evaluation at the finest Δ (``schedule.final_test: evaluation``)."""
        t0 = time.perf_counter()
        success = self._deterministic_success(self.finest, self.cfg.schedule.final_test_episodes, "final_test")
        self.schedule_record = {"final_test_success": success, "time_final_test_s": time.perf_counter() - t0}
        return success

    def _probe(self, resolution: float) -> float:
        """The current policy's success at a finer rung (``schedule.auto_interval``)."""
        return self._deterministic_success(resolution, self.cfg.schedule.probe_episodes, "probe")

    def _eval_env(self, resolution: float, n_envs: int, seed: int) -> VecEnv:
        """The deterministic-evaluation env at (``resolution``, ``n_envs``), its episodes drawn from ``seed``:
        built once and reseeded (``reseed``), or, for a task's env without ``reseed``, built anew each time."""
        key = (float(resolution), n_envs)
        env = self.eval_envs.get(key)
        if env is not None and not hasattr(env, "reseed"):
            self._close(self.eval_envs.pop(key))
            env = None
        if env is None:
            env = self.eval_envs[key] = with_history(self.make_env(resolution, n_envs, seed),
                                                     self.cfg.policy.obs_history)
        if hasattr(env, "reseed"):
            env.reseed(seed)
        return env

    def _deterministic_success(self, resolution: float, episodes: int, purpose: str) -> float:
        """Success over ``episodes`` deterministic episodes at ``resolution``. The episodes depend only on the
        seed, the iteration and ``purpose`` (``evaluation_seed``), so a resumed or forked run draws what the
        uninterrupted run would."""
        n_envs = self.cfg.log.eval_num_envs or min(episodes, self.cfg.env.num_envs)
        env = self._eval_env(resolution, n_envs, evaluation_seed(self.cfg.seed, self.iteration, purpose))
        state: dict[str, Hidden] = {"h": None}

        def reset() -> None:
            state["h"] = self.ac.initial_hidden(n_envs)

        @torch.no_grad()
        def policy(obs: torch.Tensor) -> torch.Tensor:
            feat, state["h"] = self.ac.features(obs, state["h"])
            return self.ac.mean_action(feat)

        successes, n = run_episodes(env, policy, episodes, reset)
        return successes / max(n, 1)

    def _iterate(self, storage: RolloutStorage) -> tuple[dict[str, Any], str]:
        resolution = self.scheduler.resolution
        roll = self._rollout(storage)
        t0 = time.perf_counter()
        if self.offpolicy:
            storage.last_obs = self.obs  # the next observation of the rollout's last step
        else:
            self.prev_hidden = self.learner.previous_policy_on(storage, self.prev_hidden)
            last_values = self.learner.evaluate_last(storage, self.obs, self.hidden)
            ppo = self.cfg.ppo
            storage.compute_returns(last_values, ppo.gamma, ppo.lam, ppo.bootstrap_time_outs)
        losses = self.learner.update(storage)
        self.ac.normalizer.update(storage.obs)  # after the update, so old log-probs stay exact
        t_update = time.perf_counter() - t0
        samples = self.cfg.ppo.num_steps * self.env.num_envs
        self.samples += samples
        confirm = self._confirm_final if self.cfg.schedule.final_test != "iteration" else None
        probe = self._probe if self.cfg.schedule.auto_interval else None
        self.schedule_record = {}
        left = self.scheduler.history[self.scheduler.stage]
        event = self.scheduler.observe(roll["success"], samples, confirm, probe)
        if event == "shift" and probe is not None:
            self.schedule_record["probes"] = left.probes
        if event == "shift":
            self.learner.freeze_previous_policy()
        record: dict[str, Any] = {
            "iteration": self.iteration, "resolution": resolution, "stage": self.scheduler.stage,
            "samples": self.samples, "time_update_s": t_update, **roll, **losses, "event": event,
            **self.schedule_record,
        }
        return record, event

    # -- the loop -------------------------------------------------------------------------------
    def train(self) -> TrainResult:
        cfg, sched, log = self.cfg, self.cfg.schedule, self.cfg.log
        storage: RolloutStorage | None = None
        stop_reason = self._stop_reason()  # a run resumed at its budget trains no further iteration
        start = time.perf_counter() - self.elapsed
        with self._progress_bar() as bar:
            while not stop_reason:
                env = self._ensure_env()
                if storage is None or storage.num_envs != env.num_envs:
                    storage = RolloutStorage(cfg.ppo.num_steps, env.num_envs, self.num_obs, self.num_actions)
                t_iter = time.perf_counter()
                record, event = self._iterate(storage)
                self.iteration += 1
                if log.eval_interval and (self.iteration % log.eval_interval == 0 or event == "done"):
                    t_eval = time.perf_counter()
                    self.last_eval = self._evaluate_finest()
                    record["eval_success_finest"] = self.last_eval
                    record["eval_resolution"] = self.eval_resolution
                    record["time_eval_s"] = time.perf_counter() - t_eval
                    if sched.final_test == "any_evaluation" and self.scheduler.accept_evaluation(self.last_eval):
                        event = record["event"] = "done"
                        record["ended_by_evaluation"] = True
                self.elapsed = time.perf_counter() - start
                record["time_iteration_s"] = time.perf_counter() - t_iter
                record["wall_s"] = self.elapsed
                record.update(self._machine_share())
                self.metrics.write(record)
                stop_reason = self._stop_reason()
                if stop_reason or event == "shift" or self.iteration % log.checkpoint_interval == 0:
                    self.save_checkpoint(shift=event == "shift")
                bar(record)
        policy_path = self.write_policy()
        self.metrics.close()
        self._close(self.env)
        for env in self.eval_envs.values():
            self._close(env)
        result = TrainResult(self.out_dir, policy_path, self.scheduler.finished, self.iteration, self.samples,
                             self.elapsed, self.scheduler.state_dict(), stop_reason)
        summary = {k: (str(v) if isinstance(v, Path) else v) for k, v in result.__dict__.items()}
        summary["eval_success_finest"] = self.last_eval
        (self.out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
        return result

    def _stop_reason(self) -> str:
        """Why training ends now: "finished" (the scheduler's final test passed: its event "done"), the budget
        that is spent, or "" to go on."""
        sched = self.cfg.schedule
        if self.scheduler.finished:
            return "finished"
        if self.iteration >= sched.max_iterations:
            return "max_iterations"
        if sched.max_samples and self.samples >= sched.max_samples:
            return "max_samples"
        if sched.max_wall_s and self.elapsed >= sched.max_wall_s:
            return "max_wall_s"
        return ""

    @contextlib.contextmanager
    def _progress_bar(self):
        """Yields ``update(record)``: Δ, success, alpha and samples, as a bar on a terminal and as a line
        every ~30 s in a log (prpd_core.progress)."""
        if not self.progress:
            yield lambda record: None
            return
        with Progress("PRPD", self.cfg.schedule.max_iterations, done=self.iteration) as progress:

            def update(record: dict) -> None:
                succ = record.get("success")
                info = (f"Δ {record['resolution']:g}  success {'-' if succ is None else f'{succ:.2f}'}  "
                        f"α {record.get('alpha', 0.0):.2f}  samples {record['samples']:,}")
                if record.get("eval_success_finest") is not None:
                    info += f"  eval@Δ{self.eval_resolution:g} {record['eval_success_finest']:.2f}"
                progress.update(self.iteration, info)

            yield update
