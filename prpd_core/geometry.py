"""Rigid transforms in plain numpy: quaternions (x, y, z, w), 4x4 matrices, the 7-number pose parameter.

Poses in the contract are [x, y, z, pitch] in ``tray`` with pitch the rotation about the tray's +y axis
(positive pitch tips the bucket's tines down). A 7-number parameter ``[x, y, z, qx, qy, qz, qw]`` is the
pose of a child frame in a parent frame (e.g. ``tray`` in ``base_link``, camera in ``tray``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from prpd_core.errors import PrpdError


def quat_normalize(q: Sequence[float]) -> np.ndarray:
    """Unit quaternion (x, y, z, w); raises PrpdError for a zero or non-finite one."""
    q = np.asarray(q, dtype=float)
    n = float(np.linalg.norm(q))
    if not np.isfinite(n) or n < 1e-9:
        raise PrpdError(f"quaternion {list(q)} is not a rotation (norm {n:g})")
    return q / n


def quat_to_matrix(q: Sequence[float]) -> np.ndarray:
    """3x3 rotation matrix of a (x, y, z, w) quaternion."""
    x, y, z, w = quat_normalize(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """(x, y, z, w) quaternion of a 3x3 rotation matrix, with w >= 0."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
    q = np.asarray(q)
    return q if q[3] >= 0 else -q


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) (x, y, z, w) quaternions."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def pitch_quat(pitch: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation by ``pitch`` about +y."""
    return (0.0, math.sin(pitch / 2.0), 0.0, math.cos(pitch / 2.0))


def pitch_from_matrix(R: np.ndarray) -> float:
    """Rotation about +y of a frame whose x axis is R[:, 0] (the x axis projected on the x-z plane)."""
    return math.atan2(-R[2, 0], R[0, 0])


def pitch_from_quat(q: Sequence[float]) -> float:
    """Pitch (about +y) of an orientation; exact for rotations about y, the x-axis tilt otherwise."""
    return pitch_from_matrix(quat_to_matrix(q))


def make_transform(R: np.ndarray, t: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    R = T[:3, :3]
    return make_transform(R.T, -R.T @ T[:3, 3])


def pose7_to_matrix(p: Sequence[float], name: str = "pose") -> np.ndarray:
    """4x4 matrix of a 7-number pose [x, y, z, qx, qy, qz, qw]; PrpdError naming ``name`` if malformed."""
    vals = [float(v) for v in p]
    if len(vals) != 7 or not all(math.isfinite(v) for v in vals):
        raise PrpdError(f"{name} must be 7 finite numbers [x, y, z, qx, qy, qz, qw], got {list(p)}")
    try:
        R = quat_to_matrix(vals[3:])
    except PrpdError as exc:
        raise PrpdError(f"{name}: {exc}") from None
    return make_transform(R, vals[:3])


def pose4_to_matrix(pose: Sequence[float]) -> np.ndarray:
    """4x4 matrix of a contract pose [x, y, z, pitch]."""
    x, y, z, pitch = (float(v) for v in pose)
    return make_transform(rot_y(pitch), (x, y, z))


def matrix_to_pose4(T: np.ndarray) -> np.ndarray:
    """Contract pose [x, y, z, pitch] of a 4x4 matrix (pitch of its x axis about +y)."""
    return np.array([T[0, 3], T[1, 3], T[2, 3], pitch_from_matrix(T[:3, :3])])


def wrap_angle(a: float) -> float:
    """Angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
