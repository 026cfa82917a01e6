"""Scene generation: counts, volumes, masses, rock connectivity, no overlaps, validation."""

from collections import deque

import numpy as np
import pytest

from prpd_core.errors import PrpdError
from prpd_core.sim.randomization import PAPER_TABLE, sample_episode
from prpd_core.sim.scene import BucketGeometry, check_resolution_mm, generate_scene, random_polycube

RESOLUTIONS = [70, 60, 50, 40, 30, 20, 10, 7.5]


def _scene(res, profile="nominal", seed=0):
    rng = np.random.default_rng(seed)
    params = sample_episode(profile, rng)
    return params, generate_scene(res, params, rng)


@pytest.mark.parametrize("res", RESOLUTIONS)
def test_counts_volumes_and_masses(res):
    params, scene = _scene(res, "paper", seed=int(res * 10))
    d = res * 1e-3
    n_soil, n_rock = len(scene.soil_positions), len(scene.rock_cube_offsets)
    assert n_soil == max(1, round(params.soil_volume / d**3))
    assert n_rock == max(1, round(params.rock_volume / d**3))
    # The discretised volume is within half a cube of the requested volume (or one cube when coarser).
    assert abs(n_soil * d**3 - params.soil_volume) <= max(d**3 / 2, 0) + 1e-12
    assert abs(n_rock * d**3 - params.rock_volume) <= max(d**3 / 2, abs(d**3 - params.rock_volume)) + 1e-12
    assert scene.soil_particle_mass * n_soil == pytest.approx(params.soil_mass)
    assert scene.rock_mass == pytest.approx(params.rock_mass)
    assert np.allclose(scene.rock_cube_offsets.mean(axis=0), 0.0, atol=1e-9)  # offsets are COM-relative
    assert np.all(np.linalg.eigvalsh(scene.rock_inertia) > 0)


def _connected(cells: np.ndarray) -> bool:
    occupied = {tuple(c) for c in cells}
    seen, queue = {tuple(cells[0])}, deque([tuple(cells[0])])
    while queue:
        c = queue.popleft()
        for axis in range(3):
            for step in (-1, 1):
                n = list(c)
                n[axis] += step
                n = tuple(n)
                if n in occupied and n not in seen:
                    seen.add(n)
                    queue.append(n)
    return len(seen) == len(occupied)


@pytest.mark.parametrize("count", [1, 2, 5, 16, 125])
def test_rock_cubes_are_face_connected_and_distinct(count):
    cells = random_polycube(count, np.random.default_rng(count))
    assert len({tuple(c) for c in cells}) == count
    assert _connected(cells)


@pytest.mark.parametrize("res", [50, 30, 10])
def test_rock_offsets_lie_on_a_face_connected_grid(res):
    _, scene = _scene(res, "paper", seed=3)
    d = scene.resolution
    cells = np.round((scene.rock_cube_offsets - scene.rock_cube_offsets[0]) / d).astype(int)
    assert np.allclose(cells * d, scene.rock_cube_offsets - scene.rock_cube_offsets[0], atol=1e-9)
    assert _connected(cells)


@pytest.mark.parametrize("res", RESOLUTIONS)
def test_soil_and_rock_do_not_overlap_and_stay_in_the_tray(res):
    _, scene = _scene(res, "paper", seed=7)
    d = scene.resolution
    cubes = scene.rock_cube_offsets + scene.rock_position
    gap = np.abs(scene.soil_positions[:, None, :] - cubes[None, :, :]).max(axis=2)
    assert gap.min() >= d - 1e-9  # cube centres at least one side apart in some axis
    soil_gap = np.abs(scene.soil_positions[:, None] - scene.soil_positions[None]).max(axis=2)
    np.fill_diagonal(soil_gap, np.inf)
    assert soil_gap.min() >= d - 1e-9
    inside = np.abs(scene.soil_positions[:, :2] - scene.tray_centre_xy) <= scene.tray_half_width - d / 2 + 1e-9
    assert inside.all()
    assert (scene.soil_positions[:, 2] - d / 2 >= scene.floor_z - 1e-9).all()
    # Partly buried: the rock's lowest cube is below the soil surface and it is not buried deeper than the floor.
    lowest = cubes[:, 2].min() - d / 2
    assert scene.floor_z - 1e-9 <= lowest < scene.ground_z


def test_same_seed_same_scene_and_new_draw_new_rock():
    _, a = _scene(20, "paper", seed=11)
    _, b = _scene(20, "paper", seed=11)
    _, c = _scene(20, "paper", seed=12)
    assert np.array_equal(a.soil_positions, b.soil_positions)
    assert np.array_equal(a.rock_cube_offsets, b.rock_cube_offsets)
    assert not (a.rock_cube_offsets.shape == c.rock_cube_offsets.shape
                and np.allclose(a.rock_cube_offsets, c.rock_cube_offsets))


def test_nominal_soil_volume_is_the_papers():
    assert PAPER_TABLE["soil_volume"][0] == pytest.approx(0.125**3)
    assert PAPER_TABLE["rock_volume"][0] == pytest.approx(0.050**3)


@pytest.mark.parametrize("bad", [4.9, 100.1, float("nan"), float("inf"), "abc", None])
def test_bad_resolution_is_one_line_error_naming_it(bad):
    with pytest.raises(PrpdError) as err:
        check_resolution_mm(bad)
    assert repr(bad) in str(err.value) or str(bad) in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("ok", [5, 100, 12.5, 73.3])
def test_any_resolution_in_range_builds(ok):
    _, scene = _scene(ok)
    assert len(scene.soil_positions) >= 1


def test_bucket_geometry_from_params_fills_defaults_and_keeps_given_fields():
    fork = BucketGeometry.from_params({"width": 0.12, "tine_count": 5})
    assert (fork.width, fork.tine_count, fork.tine_length) == (0.12, 5, BucketGeometry().tine_length)
    assert BucketGeometry.from_params(fork) is fork


@pytest.mark.parametrize(("params", "needle"), [
    ({"width": 0.01}, "bucket.width"), ({"tine_length": float("nan")}, "bucket.tine_length"),
    ({"width": True}, "bucket.width"), ({"plate_height": "tall"}, "bucket.plate_height"),
    ({"tine_count": 1}, "tine_count"), ({"tine_count": 4.0}, "tine_count"),
    ({"tine_count": 16, "width": 0.1}, "do not fit"), ({"widht": 0.1}, "widht"), (0.16, "mapping"),
])
def test_bad_bucket_geometry_is_a_one_line_error_naming_the_field(params, needle):
    with pytest.raises(PrpdError) as err:
        BucketGeometry.from_params(params)
    assert needle in str(err.value) and "\n" not in str(err.value)
