"""Ambient occlusion: how much of the hemisphere above each visible point is open.

For every camera sample the first hit x with normal N (facing the camera) sends one ray
in a cosine-distributed direction ω; the sample is 1 when nothing lies on it within
``settings.ao_distance``, else 0. The pixel mean estimates

    AO(x) = (1/π) ∫_Ω V(x, ω) max(N·ω, 0) dω,

the irradiance a uniform white sky of radiance 1/π would give x. Camera rays that miss
everything show ``settings.background``. Term buffers: ``normal`` (first-hit normal).
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from numba import njit, prange

from ..sampling import qmc_2d, seed_state, square_to_cosine_hemisphere
from ..unowned import unowned_fields
from ..vecmath import FASTMATH, add, neg, to_world
from .kernels import (camera_ray, flip_to, intersect_scene, keep_alive, new_tile_scratch, occluded, offset_origin,
                      surface_at, unowned, unowned_scratch, unowned_tracer)
from .packed import pack_scene
from .progressive import Progressive, resolve_budget
from .result import IntegratorResult

AOV_NAMES = ("normal",)


@njit(fastmath=FASTMATH, cache=True)
def trace_ao(tracer, triangles, geometric_normals, normals, lights, o, d, state, distance, background, epsilon, stack,
             words, floats):
    """One AO sample along a camera ray: ``(value, normal)`` 3-tuples."""
    t, tri, u, v, shape = intersect_scene(tracer, lights, o, d, np.inf, stack, words, floats)
    if tri < 0:
        if shape < 0:
            return background, (0.0, 0.0, 0.0)
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    p, ng, ns = surface_at(triangles, geometric_normals, normals, tri, u, v)
    nf = flip_to(ns, neg(d))
    # One cosine-distributed occlusion ray within the AO distance
    u1, u2 = qmc_2d(state, 1)
    w = to_world(square_to_cosine_hemisphere(u1, u2), nf)
    origin = offset_origin(p, flip_to(ng, nf), w, epsilon)
    if occluded(tracer, lights, origin, w, distance, stack, words, floats):
        return (0.0, 0.0, 0.0), nf
    return (1.0, 1.0, 1.0), nf


@njit(fastmath=FASTMATH, cache=True, parallel=True)
def _render_tiles(tiles, sample_start, sample_count, seed, camera, width, height, tracer, triangles,
                  geometric_normals, normals, lights, distance, background, epsilon, accumulator, terms, want_terms):
    for k in prange(tiles.shape[0]):
        tile_tracer = unowned_tracer(tracer)
        tile_lights = unowned_fields(lights)
        tile_triangles, tile_normals = unowned(triangles), unowned(normals)
        tile_geometric = unowned(geometric_normals)
        scratch = new_tile_scratch()
        state, stack, words, floats = unowned_scratch(scratch)
        x0, y0, x1, y1 = tiles[k, 0], tiles[k, 1], tiles[k, 2], tiles[k, 3]
        for y in range(y0, y1):
            for x in range(x0, x1):
                pixel = y * width + x
                total = (0.0, 0.0, 0.0)
                normal_sum = (0.0, 0.0, 0.0)
                for s in range(sample_start, sample_start + sample_count):
                    seed_state(state, seed, pixel, s)
                    jitter_x, jitter_y = qmc_2d(state, 0)
                    o, d = camera_ray(camera, x, y, jitter_x, jitter_y, width, height)
                    value, normal = trace_ao(tile_tracer, tile_triangles, tile_geometric, tile_normals, tile_lights, o, d, state,
                                             distance, background, epsilon, stack, words, floats)
                    total = add(total, value)
                    normal_sum = add(normal_sum, normal)
                for c in range(3):
                    accumulator[y, x, c] += total[c]
                    if want_terms:
                        terms[y, x, c] += normal_sum[c]
        keep_alive(scratch)


def render_ao(scene, *, spp: Optional[int] = None, time_budget: Optional[float] = None, seed: Optional[int] = None,
              progress: Optional[Callable[[int, Optional[int]], None]] = None, aovs: bool = False) -> IntegratorResult:
    """Render ambient occlusion (``settings.ao_distance``); arguments as :func:`inei.integrators.path.render_path`."""
    settings = scene.settings
    spp, time_budget = resolve_budget(settings.spp, spp, time_budget)
    seed = settings.seed if seed is None else int(seed)
    packed = pack_scene(scene)
    width, height = scene.camera.width, scene.camera.height
    background = tuple(float(c) for c in settings.background)

    def kernel(tiles, start, count, accumulator, terms):
        _render_tiles(tiles, start, count, seed, packed.camera, width, height, packed.tracer, packed.triangles,
                      packed.surfaces.geometric_normals, packed.surfaces.normals, packed.lights, float(settings.ao_distance), background,
                      packed.scene_scale, accumulator, terms, aovs)

    renderer = Progressive(kernel, width, height, 3 if aovs else 0)
    interrupted = renderer.run(spp, time_budget, progress)
    terms = {"normal": renderer.term(0, 3)} if aovs else {}
    return IntegratorResult(image=renderer.image(), aovs=terms, spp=renderer.samples_per_pixel,
                            interrupted=interrupted)
