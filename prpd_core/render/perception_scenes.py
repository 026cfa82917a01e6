"""Rendered scenes with a known rock pose, for measuring the rock detector (tests and bench/rock_pose.py).

Each scene comes from the scene generator with the paper's DR (rock shape from Δ in {50, 40, 30, 20, 10}
mm, rock mass, x-y placement, ground height, soil volume). The rock is tilted about +y by a pitch drawn
from ±``max_pitch`` and set down with its lowest corner on the soil surface (soil grains may cover part
of it). In a fraction ``hidden_fraction`` of the scenes the bucket hovers just above the rock with its
tines over part of it, as when it approaches for a scoop; otherwise it is parked out of view.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from prpd_core.geometry import pitch_quat
from prpd_core.geometry import quat_to_matrix as quat_matrix
from prpd_core.render.scene_state import SceneState
from prpd_core.sim.randomization import sample_episode
from prpd_core.sim.scene import BucketGeometry, generate_scene

PARKED_BUCKET = np.array([-0.25, 0.0, 0.25, 0.0])
"""Bucket pose [x, y, z, pitch] at the workspace corner, out of the camera's view of the rock."""
RESOLUTIONS_MM = (50.0, 40.0, 30.0, 20.0, 10.0)


@dataclass(frozen=True)
class PerceptionScene:
    state: SceneState
    pitch: float
    """The rock's true pitch [rad] (rotation about +y of its generated rest pose)."""
    hidden: bool
    """Whether the bucket covers part of the rock."""


def perception_scenes(
    count: int, seed: int, max_pitch: float = 0.8, hidden_fraction: float = 0.3,
    bucket: BucketGeometry | None = None,
) -> Iterator[PerceptionScene]:
    """``count`` random scenes (see the module docstring), reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    fork = bucket or BucketGeometry()
    for _ in range(count):
        res = float(rng.choice(RESOLUTIONS_MM))
        params = sample_episode("paper", rng)
        params = dataclasses.replace(params, rock_init_bias_xyz=params.rock_init_bias_xyz * np.array([1, 1, 0]))
        scene = generate_scene(res, params, rng)
        pitch = float(rng.uniform(-max_pitch, max_pitch))
        quat = np.asarray(pitch_quat(pitch))
        state = dataclasses.replace(SceneState.from_scene(scene, bucket=fork), rock_quat=quat)
        corners = _cube_corners(state.rock_cube_offsets, scene.resolution) @ quat_matrix(quat).T
        pos = np.asarray(scene.rock_position, dtype=float).copy()
        pos[2] = scene.ground_z - corners[:, 2].min()
        top = pos[2] + corners[:, 2].max()
        hidden = bool(rng.random() < hidden_fraction)
        if hidden:  # tines over 30-80 % of the rock's length, 5-20 mm above its top
            half_len = (corners[:, 0].max() - corners[:, 0].min()) / 2
            cover = rng.uniform(0.3, 0.8) * 2 * half_len
            bucket_pose = np.array([pos[0] - half_len + cover - fork.tine_length, pos[1] + rng.uniform(-0.02, 0.02),
                                    top + fork.tine_thickness / 2 + rng.uniform(0.005, 0.02), 0.0])
        else:
            bucket_pose = PARKED_BUCKET.copy()
        state = dataclasses.replace(state, rock_position=pos, bucket_pose=bucket_pose)
        yield PerceptionScene(state, pitch, hidden)


def _cube_corners(offsets: np.ndarray, side: float) -> np.ndarray:
    """(8m, 3) corners of the cubes centred at ``offsets`` (the rock frame)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    return (np.asarray(offsets, dtype=float)[:, None, :] + signs[None] * side / 2).reshape(-1, 3)
