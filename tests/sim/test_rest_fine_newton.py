"""Rocks stay at rest at fine Δ (20 and 10 mm) under the paper's DR, tall and perched rocks included.

Before the fix a rock reaching into the flush tray wall was thrown out at the speed limit, a rock perched on
the soil (upward burial offset, partial top layer) toppled off its peg, and a rock settling by itself woke
the grains under it, which gave way like quicksand: 16 of 64 Δ20 paper-DR rocks sank 55-100 mm.
"""

from __future__ import annotations

import numpy as np
import pytest

from prpd_core.contract import AGENT_DT
from prpd_core.sim.randomization import sample_episode
from prpd_core.sim.scene import Scene, generate_scene

REST_SINK_MM = 5.0


def _scenes(res: float, count: int, seed: int) -> list[Scene]:
    rng = np.random.default_rng(seed)
    return [generate_scene(res, sample_episode("paper", rng), rng) for _ in range(count)]


def _hardest(scenes: list[Scene], keep: int) -> list[Scene]:
    """The tallest rocks sitting highest on the soil: the ones that toppled or sank before the fix."""
    score = [s.rock_half_height + (s.rock_position[2] - s.ground_z) for s in scenes]
    return [scenes[i] for i in np.argsort(score)[::-1][:keep]]


@pytest.mark.parametrize("res", [20.0, 10.0])
def test_every_rock_cube_is_inside_the_walls_and_carried_from_below(res):
    for scene in _scenes(res, 48, seed=1):
        d = scene.resolution
        cubes = scene.rock_cube_offsets + scene.rock_position
        inner = scene.tray_half_width - d / 2 + 1e-9
        assert (np.abs(cubes[:, :2] - scene.tray_centre_xy) <= inner).all()
        rock = {tuple(c) for c in np.round((cubes - np.r_[0.0, 0.0, scene.floor_z + d / 2]) / d).astype(int)}
        soil = {tuple(c) for c in np.round((scene.soil_positions - np.r_[0.0, 0.0, scene.floor_z + d / 2])
                                           / d).astype(int)}
        for i, j, k in rock:
            assert k == 0 or (i, j, k - 1) in rock or (i, j, k - 1) in soil


def _sink_mm(res: float, scenes: list[Scene], steps: int) -> np.ndarray:
    pytest.importorskip("warp")
    from prpd_core.sim.newton_backend import NewtonBackend

    backend = NewtonBackend(resolution_mm=res)
    backend.build(scenes)
    z0 = backend.rock_pose()[0][:, 2].copy()
    for _ in range(steps):
        backend.step(backend.bucket_pose, AGENT_DT)
    return (z0 - backend.rock_pose()[0][:, 2]) * 1e3


@pytest.mark.parametrize(("res", "keep"), [(20.0, 6), (10.0, 2)])
def test_tall_perched_rocks_rest_at_fine_resolution(res, keep):
    sink = _sink_mm(res, _hardest(_scenes(res, 64, seed=0), keep), steps=10)
    assert np.all(np.isfinite(sink)) and sink.max() <= REST_SINK_MM, sink


@pytest.mark.slow
@pytest.mark.parametrize("res", [20.0, 10.0])
def test_paper_dr_rest_checks_pass_over_64_scenes(res):
    from prpd_core.sim.checks import paper_rest_checks

    failed = [f"{r.name}: {r.value} (bound {r.bound})" for r in paper_rest_checks(res, num_envs=64, seed=0)
              if not r.passed]
    assert not failed, failed
