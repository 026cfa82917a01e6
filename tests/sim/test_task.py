"""Task layer: observation layout (contract order), rock-in-bucket, success, pitch."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prpd_core.contract import OBS_NAMES
from prpd_core.sim import task
from prpd_core.sim.randomization import sample_episode
from prpd_core.sim.scene import BucketGeometry, generate_scene

BUCKET = BucketGeometry()


def test_observation_layout_follows_the_contract_without_dr():
    params = [sample_episode("nominal", np.random.default_rng(0))] * 2
    rock = np.array([[0.01, -0.02, 0.03], [0.1, 0.2, 0.3]])
    quat = Rotation.from_euler("y", [[0.3], [-0.2]]).as_quat()  # xyzw
    bucket = np.array([[-0.1, 0.0, 0.05, 0.0], [0.0, 0.1, 0.2, -0.5]])
    obs = task.observe(rock, quat, np.array([True, False]), bucket, params, np.random.default_rng(0))
    assert obs.dtype == np.float32 and obs.shape == (2, len(OBS_NAMES))
    col = {n: i for i, n in enumerate(OBS_NAMES)}
    assert np.allclose(obs[:, col["rock_x"]], rock[:, 0]) and np.allclose(obs[:, col["rock_y"]], rock[:, 1])
    assert np.allclose(obs[:, col["rock_pitch"]], [0.3, -0.2], atol=1e-6)
    assert obs[:, col["rock_in_bucket"]].tolist() == [1.0, 0.0]
    assert np.allclose(obs[:, col["bucket_x"]:col["bucket_pitch"] + 1], bucket)


def test_dr_noise_bias_and_flag_errors_are_applied():
    rng = np.random.default_rng(3)
    params = [sample_episode("paper", rng) for _ in range(2000)]
    rock = np.zeros((2000, 3))
    obs = task.observe(rock, np.tile([0, 0, 0, 1.0], (2000, 1)), np.ones(2000, bool), np.zeros((2000, 4)),
                       params, rng)
    bias = np.array([p.rock_obs_bias_xy for p in params])
    noise = obs[:, :2] - bias
    assert np.abs(noise).max() <= 0.025 + 1e-6 and noise.std() > 0.01
    assert 0.17 < 1 - obs[:, 3].mean() < 0.23  # 20 % flag errors


def test_rock_in_bucket_geometry():
    bucket = np.array([[0.0, 0.0, 0.1, 0.0]] * 4)
    rock = np.array([
        [0.06, 0.0, 0.1 + 0.03],   # resting on the tines
        [0.06, 0.0, 0.1 - 0.03],   # under the tines
        [0.30, 0.0, 0.13],         # beyond the tips
        [0.06, 0.2, 0.13],         # beside the fork
    ])
    got = task.rock_in_bucket(rock, bucket, np.full(4, 0.025), BUCKET)
    assert got.tolist() == [True, False, False, False]


def test_rock_in_bucket_follows_the_bucket_pitch():
    pitch = -0.6  # curled: tine ends up
    bucket = np.array([[0.0, 0.0, 0.1, pitch]])
    # A point 6 cm along the tines and 3 cm above them, in the bucket frame, rotated into the tray.
    r = Rotation.from_euler("y", pitch).apply([0.06, 0.0, 0.03]) + np.array([0.0, 0.0, 0.1])
    assert task.rock_in_bucket(r[None], bucket, np.array([0.025]), BUCKET)[0]


def test_success_needs_rock_and_bucket_above_the_ground_and_rock_held():
    rng = np.random.default_rng(0)
    scene = generate_scene(50, sample_episode("nominal", rng), rng)
    half = scene.rock_half_height
    bucket = np.array([[0.0, 0.0, 0.1, -0.5], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.1, -0.5]])
    rock = np.array([[0.05, 0, 0.1 + half + 0.01], [0.05, 0, half + 0.01], [0.05, 0, half - 0.01]])
    held = np.array([True, True, True])
    got = task.success(rock, held, bucket, [scene] * 3, BUCKET)
    assert got.tolist() == [True, False, False]
    assert not task.success(rock[:1], np.array([False]), bucket[:1], [scene], BUCKET)[0]


@pytest.mark.parametrize("angle", [-1.0, -0.3, 0.0, 0.4, 1.2])
def test_rock_pitch_matches_scipy(angle):
    q = Rotation.from_euler("y", angle).as_quat()[None]
    assert task.rock_pitch(q)[0] == pytest.approx(angle, abs=1e-9)


def test_reward_is_the_rise_above_the_start_height_bounded_below():
    start = np.array([0.02, -0.01, 0.0])
    rock_z = np.array([0.12, -0.01, -7.0])  # lifted 10 cm, at rest, fallen off the table
    assert np.allclose(task.reward(rock_z, start), [0.10, 0.0, 0.0])
    assert np.allclose(task.reward(rock_z, start, floor=-0.1), [0.10, 0.0, -0.1])


def test_to_bucket_frame_follows_the_tines() -> None:
    """A point 50 mm along the tines of a pitched bucket, 10 mm above them and 20 mm across, maps back."""
    pitch = -0.5
    pose = np.array([[0.1, 0.2, 0.3, pitch]])
    along = np.array([np.cos(pitch), 0.0, -np.sin(pitch)])    # tine direction in the tray frame
    normal = np.array([np.sin(pitch), 0.0, np.cos(pitch)])    # tine normal in the tray frame
    point = pose[:, :3] + 0.05 * along + 0.01 * normal + np.array([0.0, 0.02, 0.0])
    np.testing.assert_allclose(task.to_bucket_frame(point, pose), [[0.05, 0.02, 0.01]], atol=1e-12)


def test_held_shaping_pays_held_steps_and_costs_the_sideways_seat_offset() -> None:
    """Worked by hand: level bucket at the origin; rocks 30 mm left, 10 mm right and off the fork."""
    pose = np.zeros((3, 4))
    rock = np.array([[0.05, 0.03, 0.02], [0.05, -0.01, 0.02], [0.05, 0.20, 0.02]])
    held = np.array([True, True, False])
    on_fork = np.array([True, True, False])
    shaped = task.held_shaping(held, rock, pose, on_fork, held_bonus=0.2, seat_offset_penalty=2.0)
    np.testing.assert_allclose(shaped, [0.2 - 2.0 * 0.03, 0.2 - 2.0 * 0.01, 0.0], atol=1e-12)
    assert np.all(task.held_shaping(held, rock, pose, on_fork, 0.0, 0.0) == 0.0)


def test_rock_in_bucket_follows_the_fork_width():
    """A rock 70 mm beside the centre line sits on a 160 mm fork, not on a 120 mm one."""
    bucket = np.array([[0.0, 0.0, 0.1, 0.0]])
    rock = np.array([[0.06, 0.07, 0.13]])
    wide, narrow = BucketGeometry(width=0.16, tine_count=7), BucketGeometry(width=0.12, tine_count=5)
    assert task.rock_in_bucket(rock, bucket, np.array([0.025]), wide)[0]
    assert not task.rock_in_bucket(rock, bucket, np.array([0.025]), narrow)[0]
