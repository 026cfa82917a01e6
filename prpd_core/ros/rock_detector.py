"""Rock pose in ``tray`` from a colour image + aligned depth + camera intrinsics + camera extrinsics.

Steps: HSV colour segmentation (OpenCV) -> largest connected blob -> its pixels deprojected with the
aligned depth (pinhole model of camera_info's K, optical frame z forward, x right, y down) -> points in
``tray`` through the camera pose -> position = centroid, pitch = principal axis of the points in the tray
x-z plane, as the rotation about +y that maps +x onto it (folded into [-pi/2, pi/2), a rock has no
front). The camera sees the top surface, so the centroid's z lies above the rock's centre.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from prpd_core.camera_model import Intrinsics
from prpd_core.errors import PrpdError
from prpd_core.ros import geometry as g

DEFAULT_CAMERA_IN_TRAY: tuple[float, ...] = (0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0)
"""camera_color_optical_frame in tray: 0.6 m above the centre looking straight down (Rx(pi))."""


@dataclass
class RockDetection:
    x: float
    y: float
    z: float
    pitch: float
    area_px: int
    n_points: int


@dataclass
class RockDetector:
    """Configured once (colour range, extrinsics), then ``detect(rgb, depth_mm, intrinsics)``."""

    hsv_low: Sequence[int] = (100, 120, 50)
    hsv_high: Sequence[int] = (130, 255, 255)
    """OpenCV HSV range of the rock's colour (H in 0-179); hsv_low H > hsv_high H wraps through red."""
    camera_in_tray: Sequence[float] = DEFAULT_CAMERA_IN_TRAY
    min_area_px: int = 30
    depth_scale: float = 0.001
    """Metres per depth unit (realsense 16UC1: mm)."""
    min_depth: float = 0.1
    max_depth: float = 3.0
    _T: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._T = g.pose7_to_matrix(self.camera_in_tray, "camera_in_tray")
        for name, v in (("hsv_low", self.hsv_low), ("hsv_high", self.hsv_high)):
            if len(v) != 3 or not all(0 <= int(c) <= 255 for c in v):
                raise PrpdError(f"{name} must be 3 numbers in 0..255, got {list(v)}")

    def segment(self, rgb: np.ndarray) -> np.ndarray:
        """uint8 mask (255 = rock) of the largest blob in the colour range."""
        hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
        lo, hi = np.array(self.hsv_low, np.uint8), np.array(self.hsv_high, np.uint8)
        if lo[0] <= hi[0]:
            mask = cv2.inRange(hsv, lo, hi)
        else:  # hue range wraps around 180 (red)
            mask = cv2.inRange(hsv, lo, np.array([179, hi[1], hi[2]], np.uint8))
            mask |= cv2.inRange(hsv, np.array([0, lo[1], lo[2]], np.uint8), hi)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return np.zeros_like(mask)
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        return np.where(labels == best, 255, 0).astype(np.uint8)

    def points_in_tray(self, mask: np.ndarray, depth: np.ndarray, K: Intrinsics) -> np.ndarray:
        """(N, 3) tray-frame points of the mask pixels with valid depth."""
        v, u = np.nonzero(mask)
        z = depth[v, u].astype(np.float64) * self.depth_scale
        ok = (z > self.min_depth) & (z < self.max_depth)
        u, v, z = u[ok], v[ok], z[ok]
        pts_cam = np.stack([(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z], axis=1)
        return pts_cam @ self._T[:3, :3].T + self._T[:3, 3]

    def detect(self, rgb: np.ndarray, depth: np.ndarray, K: Intrinsics) -> RockDetection | None:
        """The rock's pose in ``tray``, or None when no blob of at least ``min_area_px`` with depth."""
        if rgb.shape[:2] != depth.shape[:2]:
            raise PrpdError(f"colour {rgb.shape[:2]} and aligned depth {depth.shape[:2]} differ in size")
        mask = self.segment(rgb)
        area = int(np.count_nonzero(mask))
        if area < self.min_area_px:
            return None
        pts = self.points_in_tray(mask, depth, K)
        if len(pts) < max(3, self.min_area_px // 2):
            return None
        c = pts.mean(axis=0)
        return RockDetection(float(c[0]), float(c[1]), float(c[2]), principal_pitch(pts), area, len(pts))


def principal_pitch(points: np.ndarray) -> float:
    """Rotation about +y of the points' principal axis in the x-z plane, in [-pi/2, pi/2)."""
    xz = points[:, [0, 2]] - points[:, [0, 2]].mean(axis=0)
    w, V = np.linalg.eigh(xz.T @ xz)
    ax, az = V[:, int(np.argmax(w))]
    pitch = math.atan2(-az, ax)  # Ry(p) maps +x to (cos p, 0, -sin p)
    return (pitch + math.pi / 2) % math.pi - math.pi / 2
