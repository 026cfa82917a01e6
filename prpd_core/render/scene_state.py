"""What the renderer draws: one environment's rock, bucket and soil in ``tray``, from any physics backend.

:class:`SceneState` is plain data (numpy arrays, SI units); build it from a generated scene at rest
(:meth:`SceneState.from_scene`) or from a running batched environment of either backend
(:meth:`SceneState.from_env`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from prpd_core.geometry import quat_to_matrix as quat_matrix
from prpd_core.sim.scene import BucketGeometry, Scene

IDENTITY_QUAT = np.array([0.0, 0.0, 0.0, 1.0])


@dataclass(frozen=True)
class SceneState:
    """One environment's drawable state; positions in ``tray`` [m], quaternions (x, y, z, w)."""

    resolution: float                   # Δ [m]: side of soil boxes / rock cubes, diameter of soil spheres
    soil_positions: np.ndarray          # (n, 3) particle centres
    rock_cube_offsets: np.ndarray       # (m, 3) cube centres in the rock frame (relative to its centre)
    rock_position: np.ndarray           # (3,) rock centre of mass
    rock_quat: np.ndarray               # (4,) rock orientation
    bucket_pose: np.ndarray             # (4,) [x, y, z, pitch]
    floor_z: float
    tray_half_width: float
    tray_centre_xy: np.ndarray          # (2,)
    ground_z: float = 0.0
    soil_shape: str = "box"             # "box" (pybullet, the paper) or "sphere" (Newton)
    bucket: BucketGeometry = field(default_factory=BucketGeometry)

    @classmethod
    def from_scene(cls, scene: Scene, soil_shape: str = "box", bucket: BucketGeometry | None = None) -> SceneState:
        """The generated scene at rest: rock at its initial pose, bucket at its start pose."""
        return cls(resolution=scene.resolution, soil_positions=np.asarray(scene.soil_positions, dtype=float),
                   rock_cube_offsets=np.asarray(scene.rock_cube_offsets, dtype=float),
                   rock_position=np.asarray(scene.rock_position, dtype=float), rock_quat=IDENTITY_QUAT.copy(),
                   bucket_pose=np.asarray(scene.bucket_start, dtype=float), floor_z=scene.floor_z,
                   tray_half_width=scene.tray_half_width, tray_centre_xy=np.asarray(scene.tray_centre_xy, dtype=float),
                   ground_z=scene.ground_z, soil_shape=soil_shape, bucket=bucket or BucketGeometry())

    @classmethod
    def from_env(cls, env, index: int = 0) -> SceneState:
        """Environment ``index`` of a running :class:`~prpd_core.sim.env.ExcavationVecEnv` (either backend)."""
        backend = env.backend
        scene = env.scenes[index]
        rock_pos, rock_quat = backend.rock_pose()
        soil = backend.soil_positions()[np.asarray(backend.particle_world) == index]
        shape = "sphere" if getattr(backend, "name", "") == "newton" else "box"
        base = cls.from_scene(scene, soil_shape=shape, bucket=getattr(env, "bucket", None))
        return cls(**{**base.__dict__, "soil_positions": soil, "rock_position": np.asarray(rock_pos[index], float),
                      "rock_quat": np.asarray(rock_quat[index], float),
                      "bucket_pose": np.asarray(backend.bucket_pose[index], float)})

    def rock_cube_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World (tray) centres (m, 3) of the rock's cubes and their common orientation (4,)."""
        return self.rock_position + self.rock_cube_offsets @ quat_matrix(self.rock_quat).T, self.rock_quat

    def bucket_box_poses(self) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
        """[(centre in tray, half extents)] of the bucket's boxes and their common orientation (4,)."""
        x, y, z, pitch = (float(v) for v in self.bucket_pose)
        q = np.array([0.0, np.sin(pitch / 2), 0.0, np.cos(pitch / 2)])
        rot = quat_matrix(q)
        boxes = [(np.array([x, y, z]) + rot @ centre, half) for centre, half in self.bucket.boxes()]
        return boxes, q

