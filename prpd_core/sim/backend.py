"""What a physics engine must provide to the batched env, and how one is made by name.

Both engines (``newton_backend.NewtonBackend``, ``pybullet_backend.PybulletBackend``) take the same
constructor arguments and satisfy ``PhysicsBackend``; the limits they share live here, so the PyBullet
path never imports Warp.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from prpd_core.sim.scene import BucketGeometry, Scene

BACKENDS = ("newton", "pybullet")
BUCKET_LOAD_LIMIT = 30.0
"""Contact load [N] per axis above which the arm's torque limit holds the bucket back (x DR torque weight)."""


class PhysicsBackend(Protocol):
    """N excavation worlds stepped together; arrays are per world, positions in each world's tray frame."""

    name: str
    settings: object
    """The engine's solver settings (a dataclass), recorded in run descriptions."""
    bucket: BucketGeometry
    num_envs: int
    bucket_pose: np.ndarray
    """(N, 4) [x, y, z, pitch] of the bucket after the last step."""
    particle_world: np.ndarray
    """(P,) world index of every soil particle."""

    def build(self, scenes: list[Scene]) -> None:
        """(Re)build one world per scene and reset its state."""

    def step(self, bucket_target: np.ndarray, duration: float) -> None:
        """Drive the buckets towards (N, 4) targets for ``duration`` seconds."""

    def bucket_load(self) -> np.ndarray:
        """(N, 3) contact load on each bucket [N]."""

    def rock_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) rock positions and (N, 4) quaternions (x, y, z, w)."""

    def rock_velocity(self) -> np.ndarray:
        """(N, 3) rock linear velocities [m/s]."""

    def soil_positions(self) -> np.ndarray:
        """(P, 3) soil particle positions."""

    def soil_velocities(self) -> np.ndarray:
        """(P, 3) soil particle velocities."""

    def close(self) -> None:
        """Release what the engine holds (worker processes, device memory)."""


def make_backend(name: str, device: str, resolution_mm: float, bucket: BucketGeometry) -> PhysicsBackend:
    """The physics backend called ``name`` with its settings for Δ and the fork ``bucket``."""
    if name == "newton":
        from prpd_core.sim.newton_backend import NewtonBackend

        return NewtonBackend(device=device, resolution_mm=resolution_mm, bucket=bucket)
    if name == "pybullet":
        from prpd_core.sim.pybullet_backend import PybulletBackend

        return PybulletBackend(device=device, resolution_mm=resolution_mm, bucket=bucket)
    raise ValueError(f"unknown physics backend {name!r} (one of {', '.join(BACKENDS)})")
