"""The interface contract in code: observation/action layout, units, scaling, workspace, task timing.

Everything that the simulator, the trainer, the policy file and the ROS nodes must agree on lives here
(docs/contract.md explains it). SI units, REP-103 axes, frame ``tray`` (origin at the centre of the soil
tray on the undisturbed soil surface, z up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OBS_NAMES: tuple[str, ...] = (
    "rock_x", "rock_y", "rock_pitch", "rock_in_bucket",
    "bucket_x", "bucket_y", "bucket_z", "bucket_pitch",
)
OBS_UNITS: tuple[str, ...] = ("m", "m", "rad", "bool", "m", "m", "m", "rad")
ACTION_NAMES: tuple[str, ...] = ("dx", "dy", "dz", "dpitch")
ACTION_UNITS: tuple[str, ...] = ("m", "m", "m", "rad")
NUM_OBS = len(OBS_NAMES)
NUM_ACTIONS = len(ACTION_NAMES)

AGENT_DT = 0.1
"""Simulated (and real) seconds per agent step."""
EPISODE_STEPS = 128
"""T: agent steps per episode."""
ACTION_MAX = np.array([0.02, 0.02, 0.02, 0.1], dtype=np.float32)
"""Per-step maxima of [dx, dy, dz, dpitch]: an action of 1 moves the bucket target by this much."""


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned box in ``tray`` for the bucket target [x, y, z, pitch]; pitch is about +y."""

    low: tuple[float, float, float, float] = (-0.25, -0.25, -0.07, -1.2)
    high: tuple[float, float, float, float] = (0.25, 0.25, 0.25, 0.6)

    def clamp(self, pose: np.ndarray) -> np.ndarray:
        """Clamp a [..., 4] pose array into the box."""
        return np.clip(pose, np.asarray(self.low, pose.dtype), np.asarray(self.high, pose.dtype))

    def contains(self, pose: np.ndarray, tol: float = 1e-6) -> bool:
        """True when every pose in a [..., 4] array is inside the box (within ``tol``)."""
        p = np.asarray(pose)
        return bool(np.all(p >= np.asarray(self.low) - tol) and np.all(p <= np.asarray(self.high) + tol))


WORKSPACE = Workspace()

LAYOUT = {
    "observation": [{"name": n, "unit": u} for n, u in zip(OBS_NAMES, OBS_UNITS, strict=True)],
    "action": [{"name": n, "unit": u} for n, u in zip(ACTION_NAMES, ACTION_UNITS, strict=True)],
    "frame": "tray",
    "agent_dt": AGENT_DT,
    "episode_steps": EPISODE_STEPS,
}
"""The layout block stored in every policy file and checked by every reader."""
