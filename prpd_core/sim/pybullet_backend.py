"""pybullet physics backend: one physics client per environment, in a small pool of worker processes.

Same interface as :class:`prpd_core.sim.newton_backend.NewtonBackend` (``build``, ``step``,
``bucket_pose``, ``rock_pose``, ``rock_velocity``, ``soil_positions``, ``soil_velocities``,
``particle_world``, ``num_envs``, ``settings``) plus ``close``. Soil grains are boxes of side Δ (as in
the paper), not Newton's spheres; see docs/backends.md. Each worker owns a contiguous slice of the
environments and steps them one after another; workers talk to this process over pipes and exit when
it closes them, when it is garbage-collected, or when it dies (their pipe reaches end of file).
"""

from __future__ import annotations

import contextlib
import itertools
import os
import socket
import subprocess
import sys
import traceback
import weakref
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

from prpd_core.errors import PrpdError
from prpd_core.sim.backend import BUCKET_LOAD_LIMIT
from prpd_core.sim.pybullet_world import ExcavationWorld, PybulletSettings
from prpd_core.sim.scene import BucketGeometry, Scene

__all__ = ["PybulletBackend", "PybulletSettings", "settings_for"]


def settings_for(resolution_mm: float) -> PybulletSettings:
    """Solver settings used at resolution Δ (mm): finer soil needs more solver iterations."""
    return PybulletSettings(solver_iterations=10 if resolution_mm >= 40 else 20, bucket_load_limit=BUCKET_LOAD_LIMIT)


def _worker_main(fd: int) -> None:
    """Serve one socket: ``(settings, bucket)`` first, then ``build``, ``step``, ``soil``, ``bucket``, ``close``."""
    conn = Connection(fd)
    worlds: list[ExcavationWorld] = []
    try:
        settings, bucket = conn.recv()
        while True:
            cmd, *args = conn.recv()
            if cmd == "close":
                break
            try:
                if cmd == "build":
                    scenes: list[Scene] = args[0]
                    while len(worlds) > len(scenes):
                        worlds.pop().close()
                    while len(worlds) < len(scenes):
                        worlds.append(ExcavationWorld(settings, bucket))
                    counts = [w.build(s) for w, s in zip(worlds, scenes, strict=True)]
                    reply: Any = (counts, np.stack([w.rock_state() for w in worlds]))
                elif cmd == "step":
                    targets, duration = args
                    for w, t in zip(worlds, targets, strict=True):
                        w.step(t, duration)
                    reply = (np.stack([w.rock_state() for w in worlds]), np.stack([w.bucket_pose for w in worlds]),
                             np.stack([w.load for w in worlds]))
                elif cmd == "soil":
                    states = [w.soil_state() for w in worlds]
                    reply = (np.concatenate([s[0] for s in states]), np.concatenate([s[1] for s in states]))
                elif cmd == "bucket":
                    reply = np.stack([w.bucket_actual() for w in worlds])
                else:
                    raise ValueError(f"unknown command {cmd!r}")
                conn.send(("ok", reply))
            except Exception:  # report any failure to the parent, keep serving
                conn.send(("error", traceback.format_exc()))
    except (EOFError, OSError, KeyboardInterrupt):
        pass  # the parent closed the pipe or died
    finally:
        for w in worlds:
            w.close()
        conn.close()


def _shutdown(procs: list[subprocess.Popen], conns: list[Connection]) -> None:
    """Ask the workers to exit, then terminate/kill stragglers and reap them (no zombies)."""
    for conn in conns:
        with contextlib.suppress(OSError, ValueError):
            conn.send(("close",))
    for proc in procs:
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    for conn in conns:
        conn.close()
    procs.clear()
    conns.clear()


class PybulletBackend:
    """Steps N excavation environments with pybullet, one DIRECT client per environment."""

    name = "pybullet"

    def __init__(self, device: str = "cpu", resolution_mm: float = 50.0, bucket: BucketGeometry | None = None,
                 settings: PybulletSettings | None = None, workers: int | None = None):
        if device != "cpu":
            raise PrpdError(f"the pybullet backend runs on the CPU only, not on {device!r}")
        self.settings = settings or settings_for(float(resolution_mm))
        self.bucket = bucket or BucketGeometry()
        self.max_workers = max(1, int(workers if workers is not None else min(2, os.cpu_count() or 1)))
        self.num_envs = 0
        self.bucket_pose = np.zeros((0, 4), dtype=np.float32)
        self.particle_world = np.zeros(0, dtype=np.int64)
        self._procs: list[subprocess.Popen] = []
        self._conns: list[Connection] = []
        self._slices: list[slice] = []
        self._rock = np.zeros((0, 10))
        self._load = np.zeros((0, 3))
        self._soil: tuple[np.ndarray, np.ndarray] | None = None
        self._finalizer = weakref.finalize(self, _shutdown, self._procs, self._conns)

    # ---------------------------------------------------------------- workers
    @property
    def worker_pids(self) -> list[int]:
        """Process ids of the live workers."""
        return [p.pid for p in self._procs if p.poll() is None]

    def _start(self, count: int) -> None:
        """Start ``count`` fresh interpreters (not multiprocessing: no re-import of ``__main__``, no fork of
        a process holding torch/warp threads), each serving one end of a socket pair."""
        root = str(Path(__file__).resolve().parents[2])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
        for _ in range(count):
            parent, child = socket.socketpair()
            fd = child.fileno()
            code = f"from prpd_core.sim.pybullet_backend import _worker_main; _worker_main({fd})"
            proc = subprocess.Popen([sys.executable, "-c", code], pass_fds=(fd,), env=env, stdin=subprocess.DEVNULL,
                                    stdout=subprocess.DEVNULL)
            child.close()
            self._procs.append(proc)
            conn = Connection(parent.detach())
            conn.send((self.settings, self.bucket))
            self._conns.append(conn)

    def _call(self, messages: list[tuple]) -> list[Any]:
        """Send one message to each worker, then collect the replies (the workers run in parallel)."""
        try:
            for conn, msg in zip(self._conns, messages, strict=True):
                conn.send(msg)
            replies = [conn.recv() for conn in self._conns]
        except (EOFError, OSError) as exc:
            self.close()
            raise PrpdError(f"a pybullet worker process exited unexpectedly ({exc!r})") from None
        for status, payload in replies:
            if status != "ok":
                last = payload.strip().splitlines()[-1]
                raise PrpdError(f"pybullet worker failed: {last}\n{payload}")
        return [payload for _, payload in replies]

    def close(self) -> None:
        """Stop the worker processes (idempotent); ``build`` starts new ones."""
        _shutdown(self._procs, self._conns)
        self._slices = []
        self.num_envs = 0

    # ---------------------------------------------------------------- build / step
    def build(self, scenes: list[Scene]) -> None:
        """(Re)build every environment from its scene (new rock shapes on every reset)."""
        if not scenes:
            raise PrpdError("build needs at least one scene")
        count = min(self.max_workers, len(scenes))
        if len(self._procs) != count or any(p.poll() is not None for p in self._procs):
            self.close()
            self._start(count)
        bounds = np.linspace(0, len(scenes), count + 1).round().astype(int)
        self._slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        replies = self._call([("build", scenes[s]) for s in self._slices])
        counts = [c for reply in replies for c in reply[0]]
        self._rock = np.concatenate([reply[1] for reply in replies])
        self.particle_world = np.repeat(np.arange(len(scenes)), counts)
        self.num_envs = len(scenes)
        self.scenes = scenes
        self.bucket_pose = np.array([s.bucket_start for s in scenes], dtype=np.float32)
        self._load = np.zeros((len(scenes), 3))
        self._soil = None

    def step(self, bucket_target: np.ndarray, duration: float) -> None:
        """Advance every environment by ``duration`` s, the bucket moving linearly to ``bucket_target``.

        ``bucket_target`` is (N, 4) [x, y, z, pitch] in the tray frame. Afterwards ``bucket_pose`` is the
        commanded pose reached, which lags the target along any axis the torque limit held back (as in the
        Newton backend); the constraint-driven body trails it by well under a millimetre.
        """
        target = np.asarray(bucket_target, dtype=np.float64).reshape(self.num_envs, 4)
        replies = self._call([("step", target[s], float(duration)) for s in self._slices])
        self._rock = np.concatenate([r[0] for r in replies])
        self.bucket_pose = np.concatenate([r[1] for r in replies]).astype(np.float32)
        self._load = np.concatenate([r[2] for r in replies])
        self._soil = None

    def bucket_load(self) -> np.ndarray:
        """The rock's contact force on each bucket in the last substep (N, 3) [N], world axes."""
        return self._load.copy()

    # ---------------------------------------------------------------- read
    def rock_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Rock centre of mass (N, 3) in the tray frame and orientation (N, 4, xyzw)."""
        return self._rock[:, :3].copy(), self._rock[:, 3:7].copy()

    def rock_velocity(self) -> np.ndarray:
        """Rock linear velocity (N, 3)."""
        return self._rock[:, 7:10].copy()

    def _soil_state(self) -> tuple[np.ndarray, np.ndarray]:
        if self._soil is None:
            replies = self._call([("soil",)] * len(self._conns))
            self._soil = (np.concatenate([r[0] for r in replies]).reshape(-1, 3),
                          np.concatenate([r[1] for r in replies]).reshape(-1, 3))
        return self._soil

    def soil_positions(self) -> np.ndarray:
        """All soil box centres (P, 3) of all environments in the tray frame; see ``particle_world``."""
        return self._soil_state()[0].copy()

    def soil_velocities(self) -> np.ndarray:
        """All soil box linear velocities (P, 3)."""
        return self._soil_state()[1].copy()

    def bucket_actual(self) -> np.ndarray:
        """(N, 4) pose of the driven bucket bodies (diagnostics: how far they trail ``bucket_pose``)."""
        return np.concatenate(self._call([("bucket",)] * len(self._conns)))
