"""Ambient occlusion: how much of the hemisphere above each visible point is open.

For every camera sample the first hit x with normal N (facing the camera) sends one ray
in a cosine-distributed direction ω; the sample is 1 when nothing lies on it within
``settings.ao_distance``, else 0. The pixel mean estimates

    AO(x) = (1/π) ∫_Ω V(x, ω) max(N·ω, 0) dω,

the irradiance a uniform white sky of radiance 1/π would give x. Camera rays that miss
everything show ``settings.background``. Term buffers: ``normal`` (first-hit normal).
"""
from __future__ import annotations

from collections import namedtuple
from typing import Callable, Optional

import numpy as np
from numba import njit

from ..sampling import qmc_2d, square_to_cosine_hemisphere
from ..vecmath import FASTMATH, neg, to_world, vec3
from .kernels import flip_to, intersect_scene, occluded, offset_origin, surface_at
from .result import IntegratorResult
from .tiles import register_integrator, render_progressive, run_tile_worker

AOV_NAMES = ("normal",)

AOSettings = namedtuple("AOSettings", ["distance", "background"])
AOSettings.__doc__ = """Ambient occlusion's settings: the occlusion ``distance`` and the ``background``, a (3,)
RGB array, of camera rays that miss."""


@njit(fastmath=FASTMATH, cache=True, inline="always")
def trace_ao(scene, settings, o, d, state, rays):
    """One AO sample along a camera ray: ``(value, normal)`` 3-tuples."""
    zero = (0.0, 0.0, 0.0)
    t, tri, u, v, shape = intersect_scene(scene.tracer, scene.lights, o, d, np.inf, rays[0], rays[1], rays[2])
    if tri < 0:
        return (vec3(settings.background) if shape < 0 else zero), zero
    p, ng, ns = surface_at(scene.triangles, scene.surfaces.geometric_normals, scene.surfaces.normals, tri, u, v)
    nf = flip_to(ns, neg(d))
    # One cosine-distributed occlusion ray within the AO distance
    u1, u2 = qmc_2d(state, 1)
    w = to_world(square_to_cosine_hemisphere(u1, u2), nf)
    origin = offset_origin(p, flip_to(ng, nf), w, scene.epsilon)
    if occluded(scene.tracer, scene.lights, origin, w, settings.distance, rays[0], rays[1], rays[2]):
        return zero, nf
    return (1.0, 1.0, 1.0), nf


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _ao_sample(settings, scene, o, d, state, rays, scratch):
    value, normal = trace_ao(scene, settings, o, d, state, rays)
    return value, (normal,)


def _no_scratch(settings, arrays) -> tuple:
    return (np.empty(0),)


@njit(fastmath=FASTMATH, cache=True, nogil=True, _nrt=False)
def _ao_worker(worker, worker_count, next_tile, tiles, samples, tracer, triangles, surfaces, materials, textures,
               lights, view, settings, out, scratch):
    """A tile worker of ambient occlusion (:mod:`inei.integrators.tiles`)."""
    run_tile_worker(_ao_sample, next_tile, tiles, samples, tracer, triangles, surfaces, materials, textures, lights,
                    view, settings, out, scratch)


register_integrator(AOSettings, _ao_worker, _no_scratch)


def ao_settings(settings) -> AOSettings:
    """The :data:`AOSettings` of a scene's render settings."""
    return AOSettings(float(settings.ao_distance), np.asarray(settings.background, np.float64))


def render_ao(scene, *, spp: Optional[int] = None, time_budget: Optional[float] = None, seed: Optional[int] = None,
              progress: Optional[Callable[[int, Optional[int]], None]] = None, aovs: bool = False, first_sample: int = 0) -> IntegratorResult:
    """Render ambient occlusion (``settings.ao_distance``); arguments as :func:`inei.integrators.path.render_path`."""
    return render_progressive(scene, ao_settings(scene.settings), AOV_NAMES, spp=spp, time_budget=time_budget,
                              seed=seed, progress=progress, aovs=aovs, first_sample=first_sample)
