"""Every light operation of the kernels, switching on the light's kind to its own module.

Kernels see lights only through these functions and the :class:`~inei.lights.table.LightTable`:

- :func:`local_incidence`: L, r, d and C_spot of a local-model light at a point (Whitted,
  and the path tracer's point, spot and directional lights through :func:`sample_light`);
- :func:`sample_light`: next-event estimation, a direction toward a light with its
  incident radiance and density;
- :func:`nearest_shape`, :func:`any_shape`, :func:`shape_emission`, :func:`shape_pdf`: the
  analytic area lights (rect, disk, sphere) that rays can hit;
- :func:`infinite_emission`: the lights at infinity that escaping rays see;
- :func:`mesh_pdf`: the density of having sampled a point on an emissive mesh.

Densities are per unit solid angle and do not count the choice of the light.

Only the families of lights a scene has are compiled. The table's ``shapes``, ``infinite``
and ``local`` rows are None where it has no such light, and the functions that switch on
a light's kind take them as arguments and test ``is None``: numba then drops the branch
before typing it, so none of that family's code is compiled, and the kernels of a scene
with only an emissive mesh hold no sky, sun, environment map or spot light.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..inlined import inlined
from ..vecmath import FASTMATH
from . import directional, disk, envmap, gradient_sky, mesh, point, rect, sphere, spot, sun, uniform_sky
from .kinds import DIRECTIONAL, DISK, ENVMAP, GRADIENT_SKY, MESH, POINT, RECT, SPHERE, SPOT, SUN, UNIFORM_SKY

NO_SHAPE = -1   # nearest_shape's e when no analytic light is hit
# Shadow rays toward a sampled light point stop this fraction short of it.
SHADOW_RAY_SHRINK = 1e-4


@inlined()
def light_count(lights):
    return lights.kind.shape[0]


@inlined(fastmath=FASTMATH)
def nearest_shape(shapes, lights, o, d, t_max):
    """``(t, e)``: the nearest analytic light along o + t d in (0, t_max), else (t_max, NO_SHAPE).

    ``shapes`` is ``lights.shapes``, None without such lights (nothing of them is compiled).
    """
    nearest, hit = t_max, NO_SHAPE
    if shapes is None:
        return nearest, hit
    for e in shapes:
        t = intersect_shape(lights, e, o, d, 0.0, nearest)
        if t < nearest:
            nearest, hit = t, e
    return nearest, hit


@inlined(fastmath=FASTMATH)
def any_shape(shapes, lights, o, d, t_max):
    """Whether an analytic light lies on o + t d, t in (0, t_max) (``shapes`` as :func:`nearest_shape`'s)."""
    if shapes is None:
        return False
    for e in shapes:
        if intersect_shape(lights, e, o, d, 0.0, t_max) < np.inf:
            return True
    return False


@inlined(fastmath=FASTMATH)
def local_incidence(lights, e, p):
    """(L, r, d, C_spot) of directional, point or spot light ``e`` at point ``p``.

    L is the unit direction toward the light, r its distance (∞ for a directional light),
    d = 1/(s_c + s_l r + s_q r²) and C_spot the spot factor (1 but for spot lights).
    """
    kind = lights.kind[e]
    if kind == DIRECTIONAL:
        return directional.incidence(lights, e, p)
    if kind == SPOT:
        return spot.incidence(lights, e, p)
    return point.incidence(lights, e, p)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def intersect_shape(lights, e, o, d, t_min, t_max):
    """Distance along the ray to analytic light ``e`` (rect, disk, sphere) in (t_min, t_max), else inf."""
    kind = lights.kind[e]
    if kind == SPHERE:
        return sphere.intersect(lights, e, o, d, t_min, t_max)
    if kind == RECT:
        return rect.intersect(lights, e, o, d, t_min, t_max)
    return disk.intersect(lights, e, o, d, t_min, t_max)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def shape_emission(lights, e, x, d):
    """Radiance leaving analytic light ``e`` at its point ``x`` back along the ray direction ``d``."""
    kind = lights.kind[e]
    if kind == SPHERE:
        return sphere.emission(lights, e, x, d)
    if kind == RECT:
        return rect.emission(lights, e, x, d)
    return disk.emission(lights, e, x, d)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def shape_pdf(lights, e, ref, x, d):
    """Density of :func:`sample_light` for analytic light ``e`` having hit ``x`` from ``ref`` along ``d``."""
    kind = lights.kind[e]
    if kind == SPHERE:
        return sphere.pdf(lights, e, ref, x, d)
    if kind == RECT:
        return rect.pdf(lights, e, ref, x, d)
    return disk.pdf(lights, e, ref, x, d)


@inlined(fastmath=FASTMATH)
def mesh_pdf(lights, e, ref, x, d, n_light):
    """Density of :func:`sample_light` for mesh light ``e`` at its point ``x`` of normal ``n_light``."""
    return mesh.pdf(lights, e, ref, x, d, n_light)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _infinite_emission(lights, e, d, n):
    kind = lights.kind[e]
    if kind == UNIFORM_SKY:
        return uniform_sky.emission(lights, e, d, n)
    if kind == GRADIENT_SKY:
        return gradient_sky.emission(lights, e, d, n)
    if kind == SUN:
        return sun.emission(lights, e, d, n)
    return envmap.emission(lights, e, d, n)


@inlined(fastmath=FASTMATH)
def infinite_emission(lights, e, d, n):
    """Radiance of light ``e`` at infinity toward direction ``d`` and the density with which
    :func:`sample_light` (for a point with normal ``n``) picks ``d``."""
    return _infinite_emission(lights, e, d, n)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _sample_shape(lights, e, ref, u1, u2):
    kind = lights.kind[e]
    if kind == SPHERE:
        return sphere.sample(lights, e, ref, u1, u2)
    if kind == RECT:
        return rect.sample(lights, e, ref, u1, u2)
    return disk.sample(lights, e, ref, u1, u2)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _sample_delta(lights, e, ref):
    kind = lights.kind[e]
    if kind == DIRECTIONAL:
        return directional.sample(lights, e, ref)
    if kind == SPOT:
        return spot.sample(lights, e, ref)
    return point.sample(lights, e, ref)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _sample_infinite(lights, e, n, u1, u2):
    kind = lights.kind[e]
    if kind == SUN:
        return sun.sample(lights, e, n, u1, u2)
    if kind == ENVMAP:
        return envmap.sample(lights, e, n, u1, u2)
    if kind == GRADIENT_SKY:
        return gradient_sky.sample(lights, e, n, u1, u2)
    return uniform_sky.sample(lights, e, n, u1, u2)


@inlined(fastmath=FASTMATH)
def sample_light(lights, triangles, triangle_normals, e, ref, n, u1, u2):
    """Sample a direction from point ``ref`` (shading normal ``n``) toward light ``e``.

    ``triangles`` and ``triangle_normals`` are the scene's (T, 3, 3) v0/e1/e2 and (T, 3)
    unit geometric normals, for emissive meshes.

    Returns
    -------
    wi : 3-tuple
        Unit direction toward the light.
    distance : float
        To the sampled light point (inf for directional, sun, sky, envmap).
    Li : 3-tuple
        Incident radiance; for delta lights the intensity × d(r) C_spot (point, spot) or
        the irradiance (directional), so that the contribution is f_r Li cos θ / pdf.
    pdf : float
        Solid-angle density (1 for delta lights), not counting the choice of the light.
    delta : bool
        A delta light (point, spot, directional).
    """
    return _sample_family(lights.shapes, lights.local, lights.infinite, lights, triangles, triangle_normals, e, ref,
                          n, u1, u2)


@inlined(fastmath=FASTMATH)
def _sample_family(shapes, local, infinite, lights, triangles, triangle_normals, e, ref, n, u1, u2):
    """:func:`sample_light`, compiled only for the families of lights the table has (the others None)."""
    kind = lights.kind[e]
    if shapes is not None:
        if kind == RECT or kind == DISK or kind == SPHERE:
            wi, dist, Li, pdf = _sample_shape(lights, e, ref, u1, u2)
            return wi, dist, Li, pdf, False
    if local is not None:
        if kind == POINT or kind == SPOT or kind == DIRECTIONAL:
            wi, dist, Li = _sample_delta(lights, e, ref)
            return wi, dist, Li, 1.0, True
    if infinite is not None:
        if kind != MESH:
            wi, Li, pdf = _sample_infinite(lights, e, n, u1, u2)
            return wi, np.inf, Li, pdf, False
    wi, dist, Li, pdf = mesh.sample(lights, triangles, triangle_normals, e, ref, u1, u2)
    return wi, dist, Li, pdf, False
