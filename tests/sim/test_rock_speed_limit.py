"""The rock speed limit (``scene.RockSpeedLimit``) in both engines: an ejected rock is slowed, a falling one is not.

The rock is first lifted 0.5 m above the soil, so no contact slows it and only the limit can.
"""

from __future__ import annotations

import numpy as np
import pytest

from prpd_core.sim.randomization import sample_episode
from prpd_core.sim.scene import ROCK_SPEED_LIMIT, BucketGeometry, generate_scene

EJECTED = (3.0, -2.0, 4.0)      # m/s: what a squeeze between bucket and floor produced (measured 2.4 m/s up)
SPINNING = (0.0, 40.0, 0.0)     # rad/s
LIFT = 0.5                      # m


def _scene(res: float = 50.0):
    return generate_scene(res, sample_episode("nominal", np.random.default_rng(0)), np.random.default_rng(0))


def _check_clamped(v: np.ndarray, w: np.ndarray) -> None:
    lim = ROCK_SPEED_LIMIT
    assert 0.9 * lim.horizontal <= np.hypot(v[0], v[1]) <= lim.horizontal + 1e-4  # slowed, not stopped
    assert v[2] <= lim.rise + 1e-4
    assert 0.9 * lim.spin <= np.linalg.norm(w) <= lim.spin + 1e-3


def test_newton_clamps_an_ejected_spinning_rock_but_lets_it_fall():
    warp = pytest.importorskip("warp")
    from prpd_core.sim.newton_backend import NewtonBackend

    backend = NewtonBackend()
    backend.build([_scene()])
    rock = int(backend.rock_bodies[0])

    def throw(linear, angular) -> None:
        q = backend.state_0.body_q.numpy()
        q[rock, 2] += LIFT
        backend.state_0.body_q.assign(warp.array(q, dtype=warp.transform))
        qd = backend.state_0.body_qd.numpy()
        qd[rock] = (*linear, *angular)  # Newton's spatial vector: linear (top), angular (bottom)
        backend.state_0.body_qd.assign(warp.array(qd, dtype=warp.spatial_vector))

    throw(EJECTED, SPINNING)
    backend.step(backend.bucket_pose.copy(), 0.01)
    qd = backend.state_0.body_qd.numpy()[rock]
    _check_clamped(qd[:3], qd[3:])
    throw((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    backend.step(backend.bucket_pose.copy(), 0.2)
    assert backend.state_0.body_qd.numpy()[rock][2] < -1.5  # free fall: -1.96 m/s after 0.2 s


def test_pybullet_clamps_an_ejected_spinning_rock_but_lets_it_fall():
    import pybullet

    from prpd_core.sim.pybullet_backend import settings_for
    from prpd_core.sim.pybullet_world import ExcavationWorld

    world = ExcavationWorld(settings_for(50.0), BucketGeometry())
    world.build(_scene())
    c = world.client

    def throw(linear, angular) -> None:
        c.changeDynamics(world.rock, -1, activationState=pybullet.ACTIVATION_STATE_WAKE_UP)  # settled asleep
        pos, orn = c.getBasePositionAndOrientation(world.rock)
        c.resetBasePositionAndOrientation(world.rock, (pos[0], pos[1], pos[2] + LIFT), orn)
        c.resetBaseVelocity(world.rock, linear, angular)

    throw(EJECTED, SPINNING)
    world.step(world.bucket_pose.copy(), 0.01)
    v, w = (np.asarray(a) for a in c.getBaseVelocity(world.rock))
    _check_clamped(v, w)
    throw((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    world.step(world.bucket_pose.copy(), 0.2)
    assert c.getBaseVelocity(world.rock)[0][2] < -1.5
