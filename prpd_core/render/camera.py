"""Camera model: intrinsics (``prpd_core.camera_model``), pose in ``tray``, OpenGL matrices.

The pose is that of ``camera_color_optical_frame`` (z forward, x right, y down) in the tray frame, as 7
numbers [x, y, z, qx, qy, qz, qw], the same convention as the rock detector's ``camera_in_tray``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from prpd_core.camera_model import D435_COLOR_640, OPTICAL_FRAME_ID, Intrinsics
from prpd_core.geometry import matrix_to_quat, quat_to_matrix


def look_at(eye: tuple[float, float, float], target: tuple[float, float, float],
            up: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> tuple[float, ...]:
    """Optical-frame pose (7 numbers) at ``eye`` looking at ``target``; ``up`` points to the image top."""
    e, t = np.asarray(eye, dtype=float), np.asarray(target, dtype=float)
    z = (t - e) / np.linalg.norm(t - e)
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: 'up' is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return (*map(float, e), *map(float, matrix_to_quat(np.column_stack([x, y, z]))))


DEFAULT_POSE_IN_TRAY: tuple[float, ...] = (0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0)
"""0.6 m above the tray centre looking straight down (Rx(pi)): the rock detector's default extrinsics, so the
rendered chain works unconfigured. A tilted view (e.g. ``look_at((-0.1, 0, 0.55), (0, 0, 0))``) sees less of
the tray floor hidden behind the 60 mm walls the further it tilts."""


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics + optical-frame pose in ``tray`` + depth range [m]."""

    intrinsics: Intrinsics = D435_COLOR_640
    pose_in_tray: tuple[float, ...] = field(default=DEFAULT_POSE_IN_TRAY)
    near: float = 0.05
    far: float = 3.0
    frame_id: str = OPTICAL_FRAME_ID

    def matrix(self) -> np.ndarray:
        """4x4 transform optical frame -> tray."""
        p = np.asarray(self.pose_in_tray, dtype=float)
        out = np.eye(4)
        out[:3, :3] = quat_to_matrix(p[3:7])
        out[:3, 3] = p[:3]
        return out

    def view(self) -> np.ndarray:
        """4x4 OpenGL view matrix (tray -> eye; eye frame = optical frame rotated by pi about x)."""
        t = self.matrix()
        t[:3, :3] = t[:3, :3] @ np.diag([1.0, -1.0, -1.0])
        return np.linalg.inv(t)

    def depth_from_zbuffer(self, zbuf: np.ndarray) -> np.ndarray:
        """Metric depth along the optical axis [m] from an OpenGL depth buffer in [0, 1] (inf = no hit)."""
        n, f = self.near, self.far
        z = np.asarray(zbuf, dtype=np.float64)
        depth = n * f / (f - z * (f - n))
        return np.where(z >= 1.0 - 1e-7, np.inf, depth)
