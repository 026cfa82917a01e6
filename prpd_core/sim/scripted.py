"""Scripted scoop: approach behind the rock, lower the tines under it, slide in, curl, lift.

It reads only the contract's observation, so it runs on any backend, in the sim node and on the rig.
It is the oracle that the task is solvable and the reference that learned policies are compared with.
"""

from __future__ import annotations

import numpy as np

from prpd_core.contract import ACTION_MAX
from prpd_core.sim.scene import BucketGeometry

APPROACH, DESCEND, SLIDE, CURL, LIFT, HOLD = range(6)
PHASE_NAMES = ("approach", "descend", "slide", "curl", "lift", "hold")


class ScriptedScoop:
    """Phase machine per environment; ``act(obs)`` returns (N, 4) actions in [-1, 1]."""

    def __init__(self, num_envs: int, bucket: BucketGeometry | None = None, dig_z: float = -0.045,
                 hover_z: float = 0.05, lift_z: float = 0.15, curl_pitch: float = -0.6):
        self.bucket = bucket or BucketGeometry()
        self.dig_z, self.hover_z, self.lift_z, self.curl_pitch = dig_z, hover_z, lift_z, curl_pitch
        self.phase = np.zeros(num_envs, dtype=int)
        self.rock_xy = np.zeros((num_envs, 2))

    def reset(self) -> None:
        """Start every environment's script from the beginning."""
        self.phase[:] = APPROACH

    def goals(self, obs: np.ndarray) -> np.ndarray:
        """The (N, 4) bucket pose each environment's current phase steers to."""
        rock = obs[:, 0:2]
        # The rock position is latched when the tines go down, so a nudged rock does not drag the goal.
        latch = self.phase <= DESCEND
        self.rock_xy[latch] = rock[latch]
        back = self.rock_xy[:, 0] - self.bucket.tine_length - 0.05
        under = self.rock_xy[:, 0] - self.bucket.tine_length / 2
        g = np.zeros((len(obs), 4))
        g[:, 1] = self.rock_xy[:, 1]
        table = {
            APPROACH: (back, self.hover_z, 0.0),
            DESCEND: (back, self.dig_z, 0.0),
            SLIDE: (under, self.dig_z, 0.0),
            CURL: (under, self.dig_z + 0.01, self.curl_pitch),
            LIFT: (under, self.lift_z, self.curl_pitch),
            HOLD: (under, self.lift_z, self.curl_pitch),
        }
        for phase, (x, z, pitch) in table.items():
            m = self.phase == phase
            g[m, 0] = x[m] if isinstance(x, np.ndarray) else x
            g[m, 2], g[m, 3] = z, pitch
        return g

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions for (N, 8) observations; advances each environment's phase when its goal is reached."""
        obs = np.asarray(obs, dtype=np.float64)
        goal = self.goals(obs)
        error = goal - obs[:, 4:8]
        reached = np.all(np.abs(error) < np.array([0.004, 0.004, 0.004, 0.02]), axis=1)
        self.phase = np.where(reached & (self.phase < HOLD), self.phase + 1, self.phase)
        return np.clip(error / ACTION_MAX, -1.0, 1.0)
