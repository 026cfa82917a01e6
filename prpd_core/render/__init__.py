"""Camera rendering of the excavation scene (colour + aligned depth + camera_info) for hardware-chain mode."""

from prpd_core.camera_model import D435_COLOR_320, D435_COLOR_640, PRESETS, Intrinsics
from prpd_core.render.camera import CameraConfig, look_at
from prpd_core.render.renderer import CameraRenderer, Frame, RenderConfig, RenderNoise
from prpd_core.render.scene_state import SceneState

__all__ = [
           "D435_COLOR_320",
           "D435_COLOR_640",
           "PRESETS",
           "CameraConfig",
           "CameraRenderer",
           "Frame",
           "Intrinsics",
           "RenderConfig",
           "RenderNoise",
           "SceneState",
           "look_at",
]
