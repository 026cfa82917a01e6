"""Scripted scoop: approach behind the rock, lower the tines under it, slide in, curl, lift.

It reads only the contract's observation, so it runs on any backend, in the sim node and on the rig.
It is the oracle that the task is solvable and the reference that learned policies are compared with.

The bucket's torque limit can hold an axis back while the rock pushes against the motion (the rock is
wedged against the soil or the tray wall). The observation holds the bucket's *reached* pose, so such a
stall shows as a pose that stops following the commanded motion; after ``stall_steps`` such steps the
script recovers, depending on the phase it is stuck in:

- descend (the tines landed on a rock that reaches far back): approach again from further back;
- slide (the tines hit the rock's side below its bottom): back off, lower the tines deeper, slide again;
- curl: lift at once;
- lift (the curl pressed the rock into the wall behind it): curl back halfway (pitch is never held back) and
  move the lift goal forward, away from the wall.
"""

from __future__ import annotations

import numpy as np

from prpd_core.contract import ACTION_MAX, WORKSPACE
from prpd_core.sim.scene import BucketGeometry

APPROACH, DESCEND, SLIDE, CURL, LIFT, HOLD = range(6)
PHASE_NAMES = ("approach", "descend", "slide", "curl", "lift", "hold")

REACHED_TOLERANCE = np.array([0.004, 0.004, 0.004, 0.02])
"""|goal - reached pose| per axis [m, m, m, rad] under which a phase's goal counts as reached."""


class ScriptedScoop:
    """Phase machine per environment; ``act(obs)`` returns (N, 4) actions in [-1, 1].

    A step *stalls* when the reached pose moved less than ``stall_fraction`` of the previous step's
    commanded motion (largest axis, in action units); ``stall_steps`` stalls in a row trigger the phase's
    recovery. Every recovery shifts a goal by a fixed amount, up to a bound, so the script stays
    deterministic and cannot loop forever.
    """

    def __init__(self, num_envs: int, bucket: BucketGeometry | None = None, dig_z: float = -0.045,
                 hover_z: float = 0.05, lift_z: float = 0.15, curl_pitch: float = -0.6, stall_steps: int = 3,
                 stall_fraction: float = 0.25, retreat_step: float = 0.03, max_retreat: float = 0.06,
                 deepen_step: float = 0.02, forward_step: float = 0.02, max_forward: float = 0.06):
        self.bucket = bucket or BucketGeometry()
        self.dig_z, self.hover_z, self.lift_z, self.curl_pitch = dig_z, hover_z, lift_z, curl_pitch
        self.stall_steps, self.stall_fraction = stall_steps, stall_fraction
        self.retreat_step, self.max_retreat = retreat_step, max_retreat
        self.deepen_step, self.forward_step, self.max_forward = deepen_step, forward_step, max_forward
        self.min_dig_z = float(WORKSPACE.low[2]) + 0.002  # the deepest the tines may go, inside the workspace
        self.phase = np.zeros(num_envs, dtype=int)
        self.rock_xy = np.zeros((num_envs, 2))
        self.retreat = np.zeros(num_envs)          # extra distance behind the rock for approach and descend [m]
        self.deepen = np.zeros(num_envs)           # extra dig depth below ``dig_z`` [m]
        self.forward = np.zeros(num_envs)          # lift goal shift along +x, away from the wall behind [m]
        self.lift_pitch = np.full(num_envs, curl_pitch)  # pitch held while lifting [rad]
        self.stalls = np.zeros(num_envs, dtype=int)  # consecutive stalled steps
        self.last_pose: np.ndarray | None = None
        self.last_action = np.zeros((num_envs, 4))

    def reset(self) -> None:
        """Start every environment's script from the beginning."""
        self.phase[:] = APPROACH
        self.retreat[:] = self.deepen[:] = self.forward[:] = 0.0
        self.lift_pitch[:] = self.curl_pitch
        self.stalls[:] = 0
        self.last_pose = None
        self.last_action[:] = 0.0

    def goals(self, obs: np.ndarray) -> np.ndarray:
        """The (N, 4) bucket pose each environment's current phase steers to."""
        rock = obs[:, 0:2]
        # The rock position is latched when the tines go down, so a nudged rock does not drag the goal.
        latch = self.phase <= DESCEND
        self.rock_xy[latch] = rock[latch]
        back = self.rock_xy[:, 0] - self.bucket.tine_length - 0.05 - self.retreat
        under = self.rock_xy[:, 0] - self.bucket.tine_length / 2
        dig = np.maximum(self.dig_z - self.deepen, self.min_dig_z)
        g = np.zeros((len(obs), 4))
        g[:, 1] = self.rock_xy[:, 1]
        table = {
            APPROACH: (back, self.hover_z, 0.0),
            DESCEND: (back, dig, 0.0),
            SLIDE: (under, dig, 0.0),
            CURL: (under, dig + 0.01, self.curl_pitch),
            LIFT: (under + self.forward, self.lift_z, self.lift_pitch),
            HOLD: (under + self.forward, self.lift_z, self.lift_pitch),
        }
        for phase, (x, z, pitch) in table.items():
            m = self.phase == phase
            g[m, 0] = x[m] if isinstance(x, np.ndarray) else x
            g[m, 2] = z[m] if isinstance(z, np.ndarray) else z
            g[m, 3] = pitch[m] if isinstance(pitch, np.ndarray) else pitch
        return g

    def _recover(self, obs: np.ndarray) -> None:
        """Count stalled steps and apply each stuck environment's recovery (see the module docstring)."""
        pose = obs[:, 4:8]
        if self.last_pose is not None:
            moved = np.max(np.abs(pose - self.last_pose) / ACTION_MAX, axis=1)
            commanded = np.max(np.abs(self.last_action), axis=1)
            stalled = (commanded > 0) & (moved < self.stall_fraction * commanded)
            self.stalls = np.where(stalled, self.stalls + 1, 0)
        self.last_pose = pose.copy()
        stuck = self.stalls >= self.stall_steps
        # Descend: the tines sit on the rock; approach again from further back (hover first).
        m = stuck & (self.phase == DESCEND) & (self.retreat < self.max_retreat - 1e-9)
        self.retreat[m] += self.retreat_step
        self.phase[m] = APPROACH
        # Slide: the tines push the rock's side; back off to the descend point, deeper.
        m = stuck & (self.phase == SLIDE) & (self.dig_z - self.deepen > self.min_dig_z + 1e-9)
        self.deepen[m] += self.deepen_step
        self.phase[m] = DESCEND
        # Curl: held low; lift with what is on the tines.
        m = stuck & (self.phase == CURL)
        self.phase[m] = LIFT
        # Lift: the rock is pressed into the wall behind it; curl back halfway and lift further forward.
        m = stuck & (self.phase == LIFT) & (self.forward < self.max_forward - 1e-9)
        self.forward[m] += self.forward_step
        self.lift_pitch[m] *= 0.5
        self.stalls[stuck] = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions for (N, 8) observations; advances each environment's phase when its goal is reached."""
        obs = np.asarray(obs, dtype=np.float64)
        self._recover(obs)
        goal = self.goals(obs)
        error = goal - obs[:, 4:8]
        reached = np.all(np.abs(error) < REACHED_TOLERANCE, axis=1)
        self.phase = np.where(reached & (self.phase < HOLD), self.phase + 1, self.phase)
        self.last_action = np.clip(error / ACTION_MAX, -1.0, 1.0)
        return self.last_action.copy()
