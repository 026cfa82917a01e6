"""The excavation task, independent of the physics engine: observation, reward, success, DR noise.

Inputs are ground-truth arrays read from a backend; outputs follow ``prpd_core.contract``.
"""

from __future__ import annotations

import numpy as np

from prpd_core.sim.randomization import EpisodeParams
from prpd_core.sim.scene import BucketGeometry, Scene


def rock_pitch(quat_xyzw: np.ndarray) -> np.ndarray:
    """Pitch of (N, 4) rock orientations: angle of the rock's x axis in the tray x-z plane [rad]."""
    x, y, z, w = (quat_xyzw[:, i] for i in range(4))
    r00 = 1 - 2 * (y * y + z * z)
    r20 = 2 * (x * z - w * y)
    return np.arctan2(-r20, r00)


def to_bucket_frame(points: np.ndarray, bucket_pose: np.ndarray) -> np.ndarray:
    """(N, 3) tray-frame points in the bucket frame of (N, 4) poses [x, y, z, pitch]: x along the tines."""
    d = points - bucket_pose[:, :3]
    c, s = np.cos(bucket_pose[:, 3]), np.sin(bucket_pose[:, 3])
    # Rotation about +y by pitch maps bucket -> tray; its inverse maps tray -> bucket.
    return np.stack([c * d[:, 0] - s * d[:, 2], d[:, 1], s * d[:, 0] + c * d[:, 2]], axis=1)


def rock_in_bucket(rock_pos: np.ndarray, bucket_pose: np.ndarray, rock_half_height: np.ndarray,
                   bucket: BucketGeometry) -> np.ndarray:
    """True where the rock's centre lies on the fork: over the tines, inside the width, resting on them.

    Positions are (N, 3), bucket poses (N, 4) [x, y, z, pitch]; the test is made in the bucket frame.
    """
    bx, by, bz = to_bucket_frame(rock_pos, bucket_pose).T
    on_tines = (bx > -0.01) & (bx < bucket.tine_length + 0.01)
    inside = np.abs(by) < bucket.width / 2 + 0.01
    resting = (bz > 0.0) & (bz < rock_half_height + bucket.tine_thickness + 0.02)
    return on_tines & inside & resting


REWARD_FLOOR = 0.0
"""Default lower bound of the per-step reward [m]: pushing the rock below its start height costs nothing,
so random contact is not punished before the policy has found a lift (docs/decisions.md measures why).
``EnvConfig.reward_floor`` sets it per run, down to -1 m (e.g. -0.1 m, about the tray's depth)."""

LOST_DEPTH = 0.05
"""A rock this far below the tray floor [m] has left the tray and the table: counted as lost."""


def reward(rock_z: np.ndarray, start_z: np.ndarray, floor: float = REWARD_FLOOR) -> np.ndarray:
    """The paper's r = h_rock, measured from the rock's height at the start of its episode, floored at ``floor``.

    The datum is the only change from the tray-frame height: ground bias, burial depth and rock size move the
    start height by about ±30 mm between episodes under the paper's DR, and the observation holds none of them,
    so with a fixed datum that offset is return variance no critic can explain (docs/decisions.md).
    """
    return np.maximum(rock_z - start_z, floor)


def held_shaping(success_now: np.ndarray, rock_pos: np.ndarray, bucket_pose: np.ndarray, in_bucket: np.ndarray,
                 held_bonus: float, seat_offset_penalty: float) -> np.ndarray:
    """Optional reward terms beyond the paper's (both 0 by default; docs/decisions.md, "Held-rock shaping").

    ``held_bonus`` [m per step] is paid while the success condition holds at that step;
    ``seat_offset_penalty`` [per m] costs the rock's sideways distance from the fork's centre line while it
    is on the fork. Inputs are (N,) success and in-bucket flags and (N, 3) / (N, 4) rock and bucket poses.
    """
    offset = np.abs(to_bucket_frame(rock_pos, bucket_pose)[:, 1])
    return held_bonus * success_now - seat_offset_penalty * offset * in_bucket


def bucket_lowest_z(bucket_pose: np.ndarray, bucket: BucketGeometry) -> np.ndarray:
    """Lowest height of the tines (root or tip) for (N, 4) bucket poses."""
    tip_z = bucket_pose[:, 2] - np.sin(bucket_pose[:, 3]) * bucket.tine_length
    return np.minimum(bucket_pose[:, 2], tip_z) - bucket.tine_thickness / 2


def clearances(rock_pos: np.ndarray, bucket_pose: np.ndarray, scenes: list[Scene],
               bucket: BucketGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Success's two ground tests per environment: (the rock's bottom above the ground, the tines' lowest point
    above the ground)."""
    ground = np.array([s.ground_z for s in scenes])
    half = np.array([s.rock_half_height for s in scenes])
    return rock_pos[:, 2] - half > ground, bucket_lowest_z(bucket_pose, bucket) > ground


def success(rock_pos: np.ndarray, in_bucket: np.ndarray, bucket_pose: np.ndarray, scenes: list[Scene],
            bucket: BucketGeometry) -> np.ndarray:
    """The contract's success: rock above the ground, held in the bucket, bucket off the ground."""
    rock_clear, bucket_clear = clearances(rock_pos, bucket_pose, scenes, bucket)
    return rock_clear & in_bucket & bucket_clear


def observe(rock_pos: np.ndarray, rock_quat: np.ndarray, in_bucket: np.ndarray, bucket_pose: np.ndarray,
            params: list[EpisodeParams], rng: np.random.Generator) -> np.ndarray:
    """The (N, 8) float32 observation, with the episode's DR noise, bias and flag errors applied."""
    n = len(params)
    bias = np.array([p.rock_obs_bias_xy for p in params])
    half_width = np.array([p.rock_obs_noise_xy for p in params])[:, None]
    noise = rng.uniform(-1.0, 1.0, (n, 2)) * half_width
    error_rate = np.array([p.rock_in_bucket_error_rate for p in params])
    flip = rng.random(n) < error_rate
    obs = np.empty((n, 8), dtype=np.float32)
    obs[:, 0:2] = rock_pos[:, :2] + bias + noise
    obs[:, 2] = rock_pitch(rock_quat)
    obs[:, 3] = np.logical_xor(in_bucket, flip)
    obs[:, 4:8] = bucket_pose
    return obs
