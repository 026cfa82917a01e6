"""The batched excavation env sharded over worker processes: one simulator per process, shared memory.

Warp's CPU kernels run on one thread (NVIDIA/warp#1309), so one :class:`ExcavationVecEnv` keeps one core
busy. :class:`ShardedVecEnv` splits N environments over W worker processes, each stepping its own
``ExcavationVecEnv`` with about N / W of them. Actions, observations, rewards and the done/success flags
live in shared-memory arrays that every worker reads and writes in its own rows; a pipe per worker carries
the commands and the few scalars of an episode's end. The learner stays in the calling process.

Worker k simulates with seed ``SeedSequence(seed).spawn(W)[k]``: with the same seed and the same W a run
is identical; a different W draws different scenes (docs/decisions.md, "Sharded environments").
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing as mp
import os
import signal
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np
import torch

from prpd_core import source_identity
from prpd_core.contract import NUM_ACTIONS, NUM_OBS
from prpd_core.errors import PrpdError
from prpd_core.machine import machine_cores
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv, checked_actions
from prpd_core.values import is_count, split_evenly

_BUFFERS = {  # name -> (ctypes code, columns); one row per environment
    "actions": ("d", NUM_ACTIONS),
    "obs": ("f", NUM_OBS),
    "final_obs": ("f", NUM_OBS),
    "rewards": ("f", 1),
    "success": ("b", 1),
}
_DTYPES = {"d": np.float64, "f": np.float32, "b": np.bool_}


def resolve_workers(workers: int, num_envs: int) -> int:
    """Worker processes to use: ``workers`` (0 = one per core), never more than ``num_envs``."""
    if not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 0):
        raise PrpdError(f"workers must be an integer >= 0 (0 = one per core), got {workers!r}")
    return max(1, min(workers or machine_cores(), num_envs))


def worker_seeds(seed: int, workers: int) -> list[int]:
    """The simulator seed of each worker, derived from the run's seed (NumPy ``SeedSequence.spawn``)."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(workers)]


def make_excavation_env(config: EnvConfig, workers: int = 0) -> ExcavationVecEnv | ShardedVecEnv:
    """The batched env of ``config``: in this process for one worker, else sharded over ``workers``."""
    n = resolve_workers(workers, config.num_envs)
    if n == 1:
        return ExcavationVecEnv(config)
    return ShardedVecEnv(config, n)


def _view(raw: Any, code: str, columns: int) -> np.ndarray:
    arr = np.frombuffer(raw, dtype=_DTYPES[code])
    return arr if columns == 1 else arr.reshape(-1, columns)


def _worker_main(config: EnvConfig, rows: slice, raw: dict[str, Any], conn: Connection, core: int | None,
                 parent_sources: str = "") -> None:
    """One worker: build its env, then serve commands until ``close`` or the parent goes away. A worker whose
    ``prpd_core`` sources are not its parent's (``parent_sources``, a digest) refuses to start."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle; it closes us
    if core is not None:
        os.sched_setaffinity(0, {core})  # one core each: no migrations between the simulators
    torch.set_num_threads(1)
    buf = {name: _view(raw[name], code, cols)[rows] for name, (code, cols) in _BUFFERS.items()}
    if parent_sources and parent_sources != source_identity.IMPORTED:
        conn.send(("error", f"{source_identity.CHANGED_HINT} (parent {parent_sources[:12]}, this worker "
                            f"{source_identity.IMPORTED[:12]})"))
        return
    try:
        env = ExcavationVecEnv(config)
        buf["obs"][:] = env.get_observations().numpy()
    except Exception as exc:  # reported to the parent as one line
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ok", {"max_episode_length": env.max_episode_length}))
    while True:
        try:
            command = conn.recv()
        except (EOFError, KeyboardInterrupt):
            break
        try:
            if command == "step":
                obs, rewards, dones, extras = env.step(buf["actions"])
                buf["obs"][:] = obs.numpy()
                buf["rewards"][:] = rewards.numpy()
                buf["success"][:] = extras["success"].numpy()
                done = bool(dones.all())
                if done:
                    buf["final_obs"][:] = extras["final_observation"].numpy()
                reply: Any = {"done": done, "episode": extras.get("episode")}
            elif command == "reset":
                buf["obs"][:] = env.reset().numpy()
                reply = None
            elif isinstance(command, tuple) and command[0] == "reseed":
                env.reseed(command[1])
                reply = None
            elif command == "ground_truth":
                reply = env.ground_truth()
            elif command == "describe":
                reply = env.describe()
            elif command == "close":
                break
            else:
                raise PrpdError(f"unknown worker command {command!r}")
        except Exception as exc:
            conn.send(("error", f"{type(exc).__name__}: {exc}"))
            continue
        conn.send(("ok", reply))
    env.close()
    conn.close()


class ShardedVecEnv:
    """N excavation environments over W worker processes, with the :class:`ExcavationVecEnv` interface."""

    num_obs = NUM_OBS
    num_actions = NUM_ACTIONS

    def __init__(self, config: EnvConfig, workers: int):
        self.config = config.validated()
        if not is_count(workers) or workers > config.num_envs:
            raise PrpdError(f"workers must be an integer in [1, num_envs = {config.num_envs}], got {workers!r}")
        self.num_envs = config.num_envs
        self.workers = workers
        self.resolution_mm = float(config.resolution_mm)
        self.device = torch.device(config.device)
        self.seeds = worker_seeds(config.seed, workers)
        self.envs_per_worker = split_evenly(config.num_envs, workers)
        bounds = np.concatenate([[0], np.cumsum(self.envs_per_worker)])
        self._rows = [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        ctx = mp.get_context("spawn")  # Warp and torch are not fork-safe
        raw = {name: ctx.RawArray(code, self.num_envs * cols) for name, (code, cols) in _BUFFERS.items()}
        self._buf = {name: _view(raw[name], code, cols) for name, (code, cols) in _BUFFERS.items()}
        self._conns: list[Connection] = []
        self._procs: list[mp.process.BaseProcess] = []
        self._closed = False
        cores = sorted(os.sched_getaffinity(0))
        pin = len(cores) >= workers  # with fewer cores than workers, the OS shares them out
        for k, (rows, n, seed) in enumerate(zip(self._rows, self.envs_per_worker, self.seeds, strict=True)):
            parent, child = ctx.Pipe()
            shard = EnvConfig(**{**config.__dict__, "num_envs": n, "seed": seed})
            proc = ctx.Process(target=_worker_main, name=f"prpd-env-worker-{k}", daemon=True,
                               args=(shard, rows, raw, child, cores[k] if pin else None, source_identity.IMPORTED))
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        ready = self._gather("start")
        self.max_episode_length = int(ready[0]["max_episode_length"])
        self._obs = torch.from_numpy(self._buf["obs"].copy())

    # ------------------------------------------------------------------ VecEnv
    def reset(self) -> torch.Tensor:
        """Start new episodes in every environment of every worker."""
        self._broadcast("reset")
        self._obs = torch.from_numpy(self._buf["obs"].copy())
        return self._obs

    def get_observations(self) -> torch.Tensor:
        """The current observation (N, 8)."""
        return self._obs

    def reseed(self, seed: int) -> None:
        """Restart every worker's random stream as a new env of ``seed`` would seed it (``worker_seeds``)."""
        self._send_each([("reseed", s) for s in worker_seeds(seed, self.workers)], "reseed")

    def step(self, actions: torch.Tensor | np.ndarray) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        """Apply (N, 4) actions in every worker at once; returns ``(obs, rewards, dones, extras)``."""
        self._buf["actions"][:] = checked_actions(actions, self.num_envs)
        replies = self._broadcast("step")
        done = replies[0]["done"]
        if any(r["done"] != done for r in replies):
            raise PrpdError("env workers disagree on the episode's end (their episode_steps differ)")
        self._obs = torch.from_numpy(self._buf["obs"].copy())
        rewards = torch.from_numpy(self._buf["rewards"].copy())
        dones = torch.full((self.num_envs,), done, dtype=torch.bool)
        extras: dict = {"time_outs": dones.clone(), "success": torch.from_numpy(self._buf["success"].copy())}
        if done:
            extras["final_observation"] = torch.from_numpy(self._buf["final_obs"].copy())
            extras["episode"] = self._merge_episode([r["episode"] for r in replies])
        return self._obs, rewards, dones, extras

    def close(self) -> None:
        """Stop every worker (politely, then by force) and release the pipes."""
        if self._closed:
            return
        self._closed = True
        for conn, proc in zip(self._conns, self._procs, strict=True):
            if proc.is_alive():
                with contextlib.suppress(BrokenPipeError, OSError):
                    conn.send("close")
        for proc in self._procs:
            proc.join(timeout=10)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=5)
        for conn in self._conns:
            conn.close()

    def __del__(self) -> None:
        if hasattr(self, "_procs"):
            self.close()

    # ------------------------------------------------------------------ state
    def ground_truth(self) -> dict[str, Any]:
        """Noise-free state of all N environments (worker dicts concatenated in environment order)."""
        parts = self._broadcast("ground_truth")
        return {key: parts[0][key] if key == "step" else np.concatenate([p[key] for p in parts])
                for key in parts[0]}

    def describe(self) -> dict:
        """Resolved configuration, scene sizes of every environment, and the worker layout."""
        parts = self._broadcast("describe")
        out = dict(parts[0])
        for key in ("particles_per_env", "rock_cubes_per_env"):
            out[key] = [v for p in parts for v in p[key]]
        out.update(num_envs=self.num_envs, seed=self.config.seed, workers=self.workers, worker_seeds=self.seeds,
                   envs_per_worker=self.envs_per_worker)
        return out

    # ------------------------------------------------------------------ plumbing
    def _broadcast(self, command: str) -> list[Any]:
        return self._send_each([command] * len(self._conns), command)

    def _send_each(self, commands: list[Any], name: str) -> list[Any]:
        """Send worker k ``commands[k]``; their replies, in worker order."""
        if self._closed:
            raise PrpdError("the sharded environment is closed")
        for k, (conn, command) in enumerate(zip(self._conns, commands, strict=True)):
            try:
                conn.send(command)
            except (BrokenPipeError, OSError):
                self._fail(k, name)
        return self._gather(name)

    def _gather(self, command: str) -> list[Any]:
        """Each worker's reply to ``command``, in worker order; a dead or failing worker stops the env."""
        replies: dict[int, Any] = {}
        pending = dict(enumerate(self._conns))
        while pending:
            ready = wait([*pending.values(), *(self._procs[k].sentinel for k in pending)])
            for k, conn in list(pending.items()):
                if conn in ready or conn.poll():
                    try:
                        status, payload = conn.recv()
                    except (EOFError, OSError):
                        self._fail(k, command)
                    if status == "error":
                        self.close()
                        raise PrpdError(f"env worker {k} failed during {command}: {payload}")
                    replies[k] = payload
                    del pending[k]
                elif self._procs[k].sentinel in ready:
                    self._fail(k, command)
        return [replies[k] for k in range(len(self._conns))]

    def _fail(self, k: int, command: str) -> None:
        proc = self._procs[k]
        proc.join(timeout=1)
        code = proc.exitcode
        self.close()
        how = f"was killed by signal {-code}" if code is not None and code < 0 else f"exited with code {code}"
        raise PrpdError(f"env worker {k} (pid {proc.pid}) {how} during {command}; the run stops here "
                        "(prpd train --resume continues from the last checkpoint)")

    def _merge_episode(self, parts: list[dict]) -> dict:
        """One episode summary over all workers (means weighted by each worker's environments)."""
        weights = self.envs_per_worker
        return {"success": float(np.average([p["success"] for p in parts], weights=weights)),
                "final_rock_height": float(np.average([p["final_rock_height"] for p in parts], weights=weights)),
                "rock_lost": int(sum(p["rock_lost"] for p in parts))}
