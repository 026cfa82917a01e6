"""Both physics engines behind one protocol: same constructor, close(), and no Warp on the PyBullet path."""

import inspect
import subprocess
import sys

from prpd_core.sim.backend import PhysicsBackend, make_backend
from prpd_core.sim.newton_backend import NewtonBackend
from prpd_core.sim.pybullet_backend import PybulletBackend

METHODS = [name for name, _ in inspect.getmembers(PhysicsBackend, inspect.isfunction) if not name.startswith("_")]


def test_both_engines_have_the_protocols_methods_and_constructor():
    assert {"build", "step", "rock_pose", "close"} <= set(METHODS)
    for engine in (NewtonBackend, PybulletBackend):
        assert all(callable(getattr(engine, m, None)) for m in METHODS), engine
        params = list(inspect.signature(engine.__init__).parameters)[1:4]
        assert params == ["device", "resolution_mm", "bucket"], (engine, params)


def test_make_backend_builds_steps_and_closes_newton():
    import numpy as np

    from prpd_core.sim.randomization import sample_episode
    from prpd_core.sim.scene import BucketGeometry, generate_scene

    backend = make_backend("newton", "cpu", 70.0, BucketGeometry())
    rng = np.random.default_rng(0)
    backend.build([generate_scene(70.0, sample_episode("nominal", rng), rng)])
    backend.step(backend.bucket_pose.copy(), 0.1)
    assert backend.rock_pose()[0].shape == (1, 3)
    backend.close()
    assert backend.num_envs == 0


def test_the_pybullet_path_never_imports_warp():
    code = ("import sys, numpy as np\n"
            "from prpd_core.sim.env import EnvConfig, ExcavationVecEnv\n"
            "env = ExcavationVecEnv(EnvConfig(resolution_mm=50, num_envs=1, backend='pybullet'))\n"
            "env.step(np.zeros((1, 4))); env.close()\n"
            "print('warp' in sys.modules, 'newton' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split()[-2:] == ["False", "False"]
