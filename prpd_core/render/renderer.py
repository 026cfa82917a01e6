"""Camera renderer: colour + aligned depth (uint16 mm) + camera_info of a :class:`SceneState`.

The state is mirrored into a private pybullet client (DIRECT, visual shapes only, no physics) and drawn
with TinyRenderer from the configured camera. Bodies are created once per scene layout (particle count,
rock shape, Δ) and only moved on later frames, so a stream of frames of one episode is cheap.

    renderer = CameraRenderer(RenderConfig())           # D435 colour 640x480, default pose
    frame = renderer.render(SceneState.from_env(env, 0))
    frame.rgb (H, W, 3) uint8, frame.depth_mm (H, W) uint16 (0 = no depth), frame.camera_info (dict)
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from prpd_core.render.camera import CameraConfig
from prpd_core.render.scene_state import SceneState
from prpd_core.sim.scene import TABLE_HALF_WIDTH

ROCK_RGB = (30, 60, 200)
"""Rock colour: saturated blue, inside the rock detector's default HSV range (H 100-130)."""
SOIL_RGB = (140, 110, 70)
BUCKET_RGB = (150, 150, 150)
TRAY_RGB = (90, 80, 70)
TABLE_RGB = (200, 200, 195)
TRAY_WALL_THICKNESS = 0.02
TRAY_WALL_ABOVE_GROUND = 0.06


@dataclass(frozen=True)
class RenderNoise:
    """Randomised appearance; all zero/False gives a deterministic image."""

    random_light: bool = False
    """Draw the light direction (upper hemisphere), colour and ambient/diffuse/specular mix per frame."""
    colour_jitter: float = 0.0
    """Per-frame per-channel gain of the whole image, uniform in [1 - j, 1 + j]."""
    pixel_noise_std: float = 0.0
    """Gaussian noise added to every colour value (0-255 scale)."""
    rock_colour_jitter: float = 0.0
    """Per-frame per-channel uniform change of the rock's RGB (0-255 scale, half-width)."""
    depth_noise_mm: float = 0.0
    """Gaussian depth noise [mm] on valid pixels."""


@dataclass(frozen=True)
class RenderConfig:
    """Camera (intrinsics, pose in ``tray``, depth range) + appearance."""

    camera: CameraConfig = field(default_factory=CameraConfig)
    noise: RenderNoise = field(default_factory=RenderNoise)
    rock_rgb: tuple[int, int, int] = ROCK_RGB
    soil_rgb: tuple[int, int, int] = SOIL_RGB
    bucket_rgb: tuple[int, int, int] = BUCKET_RGB
    shadow: bool = False
    seed: int = 0


@dataclass(frozen=True)
class Frame:
    """One rendered camera frame, as realsense2_camera publishes it (colour rgb8, aligned depth 16UC1 mm)."""

    rgb: np.ndarray            # (H, W, 3) uint8
    depth_mm: np.ndarray       # (H, W) uint16, depth along the optical axis, 0 where there is none
    camera_info: dict          # sensor_msgs/CameraInfo fields (frame_id, width, height, K, D, R, P, ...)
    camera_in_tray: tuple[float, ...]  # optical-frame pose [x, y, z, qx, qy, qz, qw] (the detector's extrinsics)


def _rgba(rgb: tuple[float, float, float]) -> list[float]:
    return [float(np.clip(c, 0, 255)) / 255.0 for c in rgb] + [1.0]


class CameraRenderer:
    """Renders :class:`SceneState` s from one configured camera; ``close()`` frees the pybullet client."""

    def __init__(self, config: RenderConfig | None = None):
        self.config = config or RenderConfig()
        self.rng = np.random.default_rng(self.config.seed)
        self.client = BulletClient(connection_mode=p.DIRECT)
        self._layout: tuple | None = None
        cam = self.config.camera
        self._view = cam.view().T.ravel().tolist()  # pybullet takes column-major 4x4 matrices
        self._proj = cam.intrinsics.projection(cam.near, cam.far).T.ravel().tolist()

    # ------------------------------------------------------------------ mirror
    def _layout_key(self, s: SceneState) -> tuple:
        return (round(s.resolution, 9), len(s.soil_positions), s.soil_shape, s.rock_cube_offsets.shape,
                round(s.floor_z, 9), round(s.tray_half_width, 9), tuple(np.round(s.tray_centre_xy, 9)), s.bucket)

    def _build(self, s: SceneState) -> None:
        """Recreate every visual body for this layout (first frame of a new scene)."""
        c, cfg = self.client, self.config
        c.resetSimulation()
        half, t = s.tray_half_width, TRAY_WALL_THICKNESS
        cx, cy = s.tray_centre_xy
        wall_h = (s.ground_z - s.floor_z) + TRAY_WALL_ABOVE_GROUND
        zc = s.floor_z + wall_h / 2
        # The table the tray stands on doubles as the tray's floor (top at floor_z), as in both backends.
        boxes = [((cx, cy, s.floor_z - t), (TABLE_HALF_WIDTH, TABLE_HALF_WIDTH, t), TABLE_RGB)]
        for sx, sy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            centre = (cx + sx * (half + t), cy + sy * (half + t), zc)
            extent = (t, half + 2 * t, wall_h / 2) if sx else (half + 2 * t, t, wall_h / 2)
            boxes.append((centre, extent, TRAY_RGB))
        for centre, extent, rgb in boxes:
            vis = c.createVisualShape(p.GEOM_BOX, halfExtents=list(extent), rgbaColor=_rgba(rgb))
            c.createMultiBody(0.0, -1, vis, basePosition=list(centre))
        h = s.resolution / 2
        if s.soil_shape == "sphere":
            soil_vis = c.createVisualShape(p.GEOM_SPHERE, radius=h, rgbaColor=_rgba(cfg.soil_rgb))
        else:
            soil_vis = c.createVisualShape(p.GEOM_BOX, halfExtents=[h, h, h], rgbaColor=_rgba(cfg.soil_rgb))
        self._soil = self._bodies(soil_vis, len(s.soil_positions))
        rock_vis = c.createVisualShape(p.GEOM_BOX, halfExtents=[h, h, h], rgbaColor=_rgba(cfg.rock_rgb))
        self._rock = self._bodies(rock_vis, len(s.rock_cube_offsets))
        self._bucket = []
        for _, half_ext in s.bucket.boxes():
            vis = c.createVisualShape(p.GEOM_BOX, halfExtents=np.asarray(half_ext).tolist(),
                                      rgbaColor=_rgba(cfg.bucket_rgb))
            self._bucket.append(c.createMultiBody(0.0, -1, vis))
        self._layout = self._layout_key(s)

    def _bodies(self, visual: int, count: int) -> list[int]:
        if count == 0:
            return []
        far = [[0.0, 0.0, -10.0 - i] for i in range(count)]
        ids = self.client.createMultiBody(0.0, -1, visual, batchPositions=far)
        return list(ids) if isinstance(ids, (list, tuple)) else [ids]

    def _place(self, s: SceneState) -> None:
        """Move the mirrored bodies to the state's poses."""
        c = self.client
        for body, pos in zip(self._soil, s.soil_positions, strict=True):
            c.resetBasePositionAndOrientation(body, pos.tolist(), [0.0, 0.0, 0.0, 1.0])
        centres, q = s.rock_cube_poses()
        for body, pos in zip(self._rock, centres, strict=True):
            c.resetBasePositionAndOrientation(body, pos.tolist(), q.tolist())
        boxes, bq = s.bucket_box_poses()
        for body, (pos, _) in zip(self._bucket, boxes, strict=True):
            c.resetBasePositionAndOrientation(body, pos.tolist(), bq.tolist())

    # ------------------------------------------------------------------ render
    def render(self, state: SceneState) -> Frame:
        """Colour, aligned depth and camera_info of ``state`` from the configured camera."""
        cfg, noise, rng = self.config, self.config.noise, self.rng
        if self._layout != self._layout_key(state):
            self._build(state)
        self._place(state)
        if noise.rock_colour_jitter > 0:
            rgb = np.asarray(cfg.rock_rgb, float) + rng.uniform(-1, 1, 3) * noise.rock_colour_jitter
            for body in self._rock:
                self.client.changeVisualShape(body, -1, rgbaColor=_rgba(rgb))
        light = self._light(rng) if noise.random_light else {}
        k = cfg.camera.intrinsics
        _, _, rgba, zbuf, _ = self.client.getCameraImage(
            k.width, k.height, viewMatrix=self._view, projectionMatrix=self._proj, renderer=p.ER_TINY_RENDERER,
            shadow=int(cfg.shadow), flags=p.ER_NO_SEGMENTATION_MASK, **light)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[..., :3]
        if noise.colour_jitter > 0 or noise.pixel_noise_std > 0:
            img = rgb.astype(np.float32) * rng.uniform(1 - noise.colour_jitter, 1 + noise.colour_jitter, 3)
            if noise.pixel_noise_std > 0:
                img += rng.normal(0.0, noise.pixel_noise_std, img.shape).astype(np.float32)
            rgb = np.clip(img, 0, 255).astype(np.uint8)
        depth = cfg.camera.depth_from_zbuffer(np.asarray(zbuf, dtype=np.float64).reshape(k.height, k.width)) * 1e3
        if noise.depth_noise_mm > 0:
            depth = depth + rng.normal(0.0, noise.depth_noise_mm, depth.shape)
        valid = np.isfinite(depth) & (depth > 0) & (depth < 65535)
        depth_mm = np.where(valid, np.round(depth), 0).astype(np.uint16)
        return Frame(np.ascontiguousarray(rgb), depth_mm, k.camera_info(cfg.camera.frame_id),
                     tuple(float(v) for v in cfg.camera.pose_in_tray))

    @staticmethod
    def _light(rng: np.random.Generator) -> dict:
        azimuth, elevation = rng.uniform(0, 2 * np.pi), rng.uniform(np.radians(30), np.radians(90))
        direction = [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
        return {"lightDirection": [float(v) for v in direction],
                "lightColor": [float(v) for v in rng.uniform(0.85, 1.0, 3)],
                "lightAmbientCoeff": float(rng.uniform(0.5, 0.7)),
                "lightDiffuseCoeff": float(rng.uniform(0.3, 0.5)),
                "lightSpecularCoeff": float(rng.uniform(0.0, 0.1))}

    def close(self) -> None:
        """Disconnect the private pybullet client (idempotent)."""
        with contextlib.suppress(p.error):
            self.client.disconnect()

    def __enter__(self) -> CameraRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
