"""Grain-shape (soft) contacts for the excavation scene, found by shape instead of by every grain-shape pair.

Newton's ``create_soft_contacts`` runs one thread per (grain, shape) pair of a world: at Δ10 that is ~2,000
grains x ~145 shapes per world at every substep, and 78 % of an agent step. Here one thread per shape finds
the same contacts: a tray box scans its world's grains (as Newton does), and a rock cube asks a hash grid of
the grains for the few near it. Contacts are written in Newton's order (by shape, then by grain index), with
Newton's tests and values, so on the CPU the solver sees the same contact list and the physics is
bit-identical (``tests/sim/test_grain_contacts.py``); the shapes are the scene's boxes only.
"""

from __future__ import annotations

import numpy as np
import warp as wp
from newton import ParticleFlags, ShapeFlags
from newton._src.geometry.kernels import sdf_box, sdf_box_grad

SCAN, NEAR = 0, 1
"""How a shape finds its grains: scan every grain of its world (tray boxes), or query the grid (rock cubes)."""
NO_GRAIN = 2**31 - 1


@wp.func
def _box_distance(px: wp.vec3, x_sw: wp.transform, scale: wp.vec3):
    x_local = wp.transform_point(x_sw, px)
    return sdf_box(x_local, scale[0], scale[1], scale[2]), x_local


@wp.func
def _in_culled_box(px: wp.vec3, lower: wp.vec3, upper: wp.vec3, extent: float) -> bool:
    return not (px[0] < lower[0] - extent or px[0] > upper[0] + extent or px[1] < lower[1] - extent
                or px[1] > upper[1] + extent or px[2] < lower[2] - extent or px[2] > upper[2] + extent)


@wp.func
def _write_contact(i: int, s: int, x_local: wp.vec3, d: float, scale: wp.vec3, x_bs: wp.transform,
                   x_ws: wp.transform, soft_contact_max: int, count: wp.array[wp.int32],
                   contact_particle: wp.array[int], contact_indices: wp.array[wp.vec3i],
                   contact_barycentric: wp.array[wp.vec3], contact_shape: wp.array[int],
                   contact_body_pos: wp.array[wp.vec3], contact_body_vel: wp.array[wp.vec3],
                   contact_normal: wp.array[wp.vec3]):
    """Append one contact exactly as Newton 1.8's ``create_soft_contacts`` writes a box contact."""
    n = sdf_box_grad(x_local, scale[0], scale[1], scale[2])
    index = wp.atomic_add(count, 0, 1)
    if index < soft_contact_max:
        contact_shape[index] = s
        contact_body_pos[index] = wp.transform_point(x_bs, x_local - n * d)
        contact_body_vel[index] = wp.transform_vector(x_bs, wp.vec3(0.0))
        contact_particle[index] = i
        contact_indices[index] = wp.vec3i(i, -1, -1)
        contact_barycentric[index] = wp.vec3(1.0, 0.0, 0.0)
        contact_normal[index] = wp.transform_vector(x_ws, n)


@wp.kernel
def _grain_shape_contacts(
    shapes: wp.array[wp.int32],
    search: wp.array[wp.int32],
    grid: wp.uint64,
    query_radius: wp.array[float],
    particle_q: wp.array[wp.vec3],
    particle_radius: wp.array[float],
    particle_flags: wp.array[wp.int32],
    particle_world: wp.array[int],
    particle_world_start: wp.array[wp.int32],
    body_q: wp.array[wp.transform],
    shape_transform: wp.array[wp.transform],
    shape_body: wp.array[int],
    shape_scale: wp.array[wp.vec3],
    shape_world: wp.array[int],
    shape_aabb_lower: wp.array[wp.vec3],
    shape_aabb_upper: wp.array[wp.vec3],
    shape_gap: wp.array[float],
    margin: float,
    shape_margin: wp.array[float],
    soft_contact_max: int,
    count: wp.array[wp.int32],
    contact_particle: wp.array[int],
    contact_indices: wp.array[wp.vec3i],
    contact_barycentric: wp.array[wp.vec3],
    contact_shape: wp.array[int],
    contact_body_pos: wp.array[wp.vec3],
    contact_body_vel: wp.array[wp.vec3],
    contact_normal: wp.array[wp.vec3],
):
    """One box shape: its contacts with every grain of its world, in grain-index order."""
    s = shapes[wp.tid()]
    w = shape_world[s]
    x_bs = shape_transform[s]
    x_ws = x_bs
    if shape_body[s] >= 0:
        x_ws = wp.transform_multiply(body_q[shape_body[s]], x_bs)
    x_sw = wp.transform_inverse(x_ws)
    scale = shape_scale[s]
    lower = shape_aabb_lower[s]
    upper = shape_aabb_upper[s]
    gap_extra = wp.max(margin - shape_gap[s], 0.0)
    reach = margin + shape_margin[s]
    if search[wp.tid()] == SCAN:
        for i in range(particle_world_start[w], particle_world_start[w + 1]):
            if (particle_flags[i] & ParticleFlags.ACTIVE) != 0:
                px = particle_q[i]
                r = particle_radius[i]
                if _in_culled_box(px, lower, upper, r + gap_extra):
                    d, x_local = _box_distance(px, x_sw, scale)
                    if d < reach + r:
                        _write_contact(i, s, x_local, d, scale, x_bs, x_ws, soft_contact_max, count,
                                       contact_particle, contact_indices, contact_barycentric, contact_shape,
                                       contact_body_pos, contact_body_vel, contact_normal)
        return
    # A rock cube: the grid gives the grains near it in no particular order, so take its hits one by one
    # in increasing grain index (a cube touches a handful of grains).
    centre = wp.transform_get_translation(x_ws)
    last = int(-1)  # noqa: RUF046, UP018 -- int() makes a Warp variable the loop may change
    while True:
        best = int(NO_GRAIN)
        query = wp.hash_grid_query(grid, centre, query_radius[wp.tid()])
        i = int(0)  # noqa: RUF046, UP018 -- a Warp variable the query writes, not a constant
        while wp.hash_grid_query_next(query, i):
            if i > last and i < best and particle_world[i] == w and (particle_flags[i] & ParticleFlags.ACTIVE) != 0:
                px = particle_q[i]
                r = particle_radius[i]
                if _in_culled_box(px, lower, upper, r + gap_extra):
                    d, x_local = _box_distance(px, x_sw, scale)
                    if d < reach + r:
                        best = i
        if best == NO_GRAIN:
            return
        d, x_local = _box_distance(particle_q[best], x_sw, scale)
        _write_contact(best, s, x_local, d, scale, x_bs, x_ws, soft_contact_max, count, contact_particle,
                       contact_indices, contact_barycentric, contact_shape, contact_body_pos, contact_body_vel,
                       contact_normal)
        last = best


class GrainContacts:
    """Soft contacts of one Newton model's grains with its boxes, replacing the pipeline's own pass."""

    def __init__(self, model, pipeline, rock_bodies: np.ndarray, grid_dims: tuple[int, int, int], margin: float):
        shape_flags = model.shape_flags.numpy()
        collides = np.flatnonzero(shape_flags & int(ShapeFlags.COLLIDE_PARTICLES))
        is_cube = np.isin(model.shape_body.numpy()[collides], rock_bodies)
        scale = model.shape_scale.numpy()[collides]
        max_radius = float(model.particle_radius.numpy().max()) if model.particle_count else 0.0
        reach = np.linalg.norm(scale, axis=1) + max_radius + margin + model.shape_margin.numpy()[collides]
        self.model, self.margin = model, margin
        self.shapes = wp.array(collides.astype(np.int32), dtype=wp.int32)
        self.search = wp.array(np.where(is_cube, NEAR, SCAN).astype(np.int32), dtype=wp.int32)
        self.query_radius = wp.array(reach.astype(np.float32), dtype=float)
        self.grid = wp.HashGrid(*grid_dims)
        self.grid.reserve(model.particle_count)
        self.cell = max(float(reach[is_cube].max()) if is_cube.any() else 0.0, 2.0 * max_radius, 1e-3)
        if pipeline.soft_contact_pair_count != len(pipeline.soft_rigid_contact_pairs):
            raise RuntimeError("Newton's CollisionPipeline changed: its soft-contact pass cannot be replaced")
        pipeline._soft_contact_pair_count = 0  # Newton 1.8.0's pass is skipped when it has no pairs

    def collide(self, state, contacts, shape_aabb_lower: wp.array, shape_aabb_upper: wp.array) -> None:
        """Append this substep's grain-box contacts (after the pipeline's ``collide``, which zeroes counts)."""
        model = self.model
        if not model.particle_count or not len(self.shapes):
            return
        self.grid.build(state.particle_q, radius=self.cell)
        wp.launch(_grain_shape_contacts, dim=len(self.shapes),
                  inputs=[self.shapes, self.search, self.grid.id, self.query_radius, state.particle_q,
                          model.particle_radius, model.particle_flags, model.particle_world,
                          model.particle_world_start, state.body_q, model.shape_transform, model.shape_body,
                          model.shape_scale, model.shape_world, shape_aabb_lower, shape_aabb_upper, model.shape_gap,
                          self.margin, model.shape_margin, contacts.soft_contact_max],
                  outputs=[contacts.soft_contact_count, contacts.soft_contact_particle, contacts.soft_contact_indices,
                           contacts.soft_contact_barycentric, contacts.soft_contact_shape,
                           contacts.soft_contact_body_pos, contacts.soft_contact_body_vel,
                           contacts.soft_contact_normal])
