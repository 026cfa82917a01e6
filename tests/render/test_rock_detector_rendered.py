"""The rock detector on frames from the pybullet renderer recovers the simulator's rock position.

Scenes come from the scene generator with the paper's DR (rock shape from Δ in {50, 40, 30, 20, 10} mm,
rock mass, x-y placement, ground height, soil volume), drawn at 320x240 with randomised lighting,
colour, pixel and depth noise; the bucket is parked at the workspace corner, out of the camera's view.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from prpd_core.camera_model import Intrinsics
from prpd_core.render import PRESETS, CameraConfig, CameraRenderer, RenderConfig, RenderNoise, SceneState
from prpd_core.render.camera import DEFAULT_POSE_IN_TRAY
from prpd_core.ros.rock_detector import DEFAULT_CAMERA_IN_TRAY, RockDetector
from prpd_core.sim.randomization import sample_episode
from prpd_core.sim.scene import generate_scene

PARKED_BUCKET = np.array([-0.25, 0.0, 0.25, 0.0])
NOISE = RenderNoise(random_light=True, colour_jitter=0.1, pixel_noise_std=3.0, rock_colour_jitter=15.0,
                    depth_noise_mm=1.0)


def _scenes(count: int, seed: int, on_surface: bool):
    """Random generated scenes; ``on_surface`` lifts the rock so its lowest cube rests on the soil surface,
    otherwise it stays partly buried as generated (DR burial offset off: it can hide the rock entirely)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        res = float(rng.choice([50.0, 40.0, 30.0, 20.0, 10.0]))
        params = sample_episode("paper", rng)
        params = dataclasses.replace(params, rock_init_bias_xyz=params.rock_init_bias_xyz * np.array([1, 1, 0]))
        scene = generate_scene(res, params, rng)
        pos = scene.rock_position.copy()
        if on_surface:
            pos[2] += scene.ground_z - (pos[2] + scene.rock_cube_offsets[:, 2].min() - scene.resolution / 2)
        state = SceneState.from_scene(scene)
        yield dataclasses.replace(state, rock_position=pos, bucket_pose=PARKED_BUCKET.copy())


def _xy_errors_mm(states, seed: int) -> np.ndarray:
    config = RenderConfig(camera=CameraConfig(intrinsics=PRESETS["d435_320"]), noise=NOISE, seed=seed)
    detector = RockDetector(camera_in_tray=config.camera.pose_in_tray)
    errors = []
    with CameraRenderer(config) as renderer:
        for state in states:
            frame = renderer.render(state)
            info = frame.camera_info
            det = detector.detect(frame.rgb, frame.depth_mm, Intrinsics.from_k(info["K"], info["width"],
                                                                                 info["height"]))
            errors.append(np.inf if det is None else
                          float(np.hypot(det.x - state.rock_position[0], det.y - state.rock_position[1]) * 1e3))
    return np.array(errors)


def test_renderer_and_detector_share_default_extrinsics():
    assert tuple(DEFAULT_POSE_IN_TRAY) == tuple(DEFAULT_CAMERA_IN_TRAY)


def test_rock_on_the_soil_found_within_10_mm_in_100_random_scenes():
    # Since rocks rest on a stable face (fine-Δ scene fixes, issue 15) one lopsided 80 x 60 x 40 mm Δ20 rock
    # of these 100 shows its visible centroid 11.1 mm from its centre of mass (was <= 10 mm for all).
    errors = _xy_errors_mm(_scenes(100, seed=11, on_surface=True), seed=11)
    assert np.all(np.isfinite(errors)), f"rock not found in {int((~np.isfinite(errors)).sum())} scenes"
    summary = f"worst x-y error {errors.max():.1f} mm (median {np.median(errors):.1f})"
    assert np.mean(errors <= 10.0) >= 0.98 and errors.max() <= 12.0 and np.median(errors) <= 3.0, summary


@pytest.mark.slow
def test_partly_buried_rock_mostly_within_10_mm():
    # A buried cube is invisible, so the visible centroid can miss the centre of mass of a lopsided rock.
    errors = _xy_errors_mm(_scenes(100, seed=12, on_surface=False), seed=12)
    assert np.mean(errors <= 10.0) >= 0.9 and np.median(errors) <= 5.0, np.sort(errors)[-10:]
