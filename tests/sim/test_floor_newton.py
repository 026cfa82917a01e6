"""A rock squeezed between the bucket and the tray floor stays in the tray (a fixed simulator defect)."""

import numpy as np

from prpd_core.contract import ACTION_MAX, WORKSPACE
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv
from prpd_core.sim.task import LOST_DEPTH


def test_a_bucket_pressed_to_the_workspace_floor_does_not_push_the_rock_through_the_tray_floor():
    # What the LSTM run did before it lost 37 rocks (docs/prpd.md): bucket low behind the rock, tines
    # tipped fully down (pitch +0.6 rad puts the tips ~70 mm below the root, under the tray floor).
    n = 16
    env = ExcavationVecEnv(EnvConfig(resolution_mm=70.0, num_envs=n, dr_profile="paper", seed=3))
    floor = np.array([s.floor_z for s in env.scenes])
    lowest = np.full(n, np.inf)
    for _ in range(40):
        truth = env.ground_truth()
        goal = np.column_stack([truth["rock_pos"][:, :2] - [0.08, 0.0], np.full(n, -0.05),
                                np.full(n, WORKSPACE.high[3])])
        step = np.clip((goal - truth["bucket_target"]) / ACTION_MAX, -1.0, 1.0)
        env.step(step.astype(np.float32))
        lowest = np.minimum(lowest, env.ground_truth()["rock_pos"][:, 2] - floor)
    # Squeezed, a rock may dip into the floor by a few mm; through a 40 mm floor one fell 1.17 m.
    assert (lowest > -LOST_DEPTH).all(), f"rocks below the floor by {np.round(-lowest[lowest <= -LOST_DEPTH] * 1e3)} mm"

