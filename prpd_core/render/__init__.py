"""Camera rendering of the excavation scene (colour + aligned depth + camera_info) for hardware-chain mode."""

from prpd_core.render.camera import D435_COLOR_320, D435_COLOR_640, PRESETS, CameraConfig, CameraIntrinsics, look_at
from prpd_core.render.renderer import CameraRenderer, Frame, RenderConfig, RenderNoise
from prpd_core.render.scene_state import SceneState

__all__ = ["D435_COLOR_320", "D435_COLOR_640", "PRESETS", "CameraConfig", "CameraIntrinsics", "CameraRenderer",
           "Frame", "RenderConfig", "RenderNoise", "SceneState", "look_at"]
