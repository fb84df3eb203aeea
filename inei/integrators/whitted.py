"""Whitted ray tracing: the lecture's local equation with shadow rays, plus mirrors and glass.

At each hit the local model is evaluated exactly as :func:`inei.shading.shade` does with
the lecture's convention (the same terms, the same Phong or Blinn-Phong choice, two-sided
lighting with the back material when ``settings.two_sided``), except that a light whose
shadow ray is blocked contributes only its ambient term:

    I_local = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + S^k d^k (I_diff^k + I_spec^k) },

with S^k = 1 when nothing lies between the point and light k, else 0 (a hard shadow). V is
the direction back along the ray. Then, recursively (Whitted 1980),

    I = I_local + K_mirror ⊗ I(R) + K_trans ⊗ (F I(R) + (1 − F) I(T)),

R the mirror direction, T the refracted direction (Snell's law, ``ior``), F the exact
dielectric Fresnel reflectance (1 under total internal reflection). ``max_depth`` is the
number of mirror or refraction bounces followed (0: the local model with shadows only);
rays that miss everything see ``settings.background``. Area and sky lights are not
part of this model (they need the path tracer). Shadow rays are blocked by every surface,
glass included.

Term buffers: ``local`` (I_local at the first hit), ``reflection`` (K_mirror ⊗ I(R) +
K_trans ⊗ F I(R)), ``refraction`` (K_trans ⊗ (1 − F) I(T)) and ``normal``; the first three
add up to the image.
"""
from __future__ import annotations

from collections import namedtuple
from typing import Callable, Optional

import numpy as np
from numba import njit

from ..lights.dispatch import light_count, local_incidence
from ..lights.kinds import SPOT
from ..materials.bsdf import fresnel_dielectric, refract
from ..vecmath import FASTMATH, add, dot, max3, mul, neg, normalize, reflect, row3, scale, vec3
from .kernels import intersect_scene, occluded, offset_origin, surface_at
from .result import IntegratorResult
from .tiles import register_integrator, render_progressive, run_tile_worker

AOV_NAMES = ("local", "reflection", "refraction", "normal")
MAX_STACK = 256                          # pending rays of the explicit recursion
LOCAL_TERM, REFLECTION_TERM, REFRACTION_TERM = 0, 1, 2   # the first-hit term a pending ray belongs to
SHADOW_RAY_SHRINK_FACTOR = 1.0 - 1e-6    # shadow rays stop just short of a point light
MIN_COSINE = 1e-9                        # cosines below this count as grazing

WhittedSettings = namedtuple("WhittedSettings", ["max_depth", "background", "global_ambient", "two_sided"])
WhittedSettings.__doc__ = """Whitted's settings: ``max_depth`` mirror or refraction bounces, the ``background``
of rays that miss and L_glob (``global_ambient``), (3,) RGB arrays, and two-sided lighting."""
WhittedHit = namedtuple("WhittedHit", ["m", "p", "ng", "ns", "to_eye"])
WhittedHit.__doc__ = """A hit a Whitted ray spawns more rays from: material row (the back one when two-sided
lighting sees its back), position, geometric and shading normals, and V (toward the ray's origin)."""
PendingRays = namedtuple("PendingRays", ["origin", "direction", "weight", "depth", "term"])
PendingRays.__doc__ = """The stack of rays still to trace (MAX_STACK rows): origins, directions and the weights
(MAX_STACK, 3) their radiance enters I with, their depths and the first-hit term (LOCAL_TERM …) they add to."""


@njit(fastmath=FASTMATH, cache=True, _nrt=False)
def local_shading(scene, m, p, ng, n, to_eye, global_ambient, rays):
    """I_local at point ``p`` (normal ``n`` already chosen for the side, material row ``m``).

    Only the local model's lights (directional, point, spot) of the table shine here.
    """
    lights, mats = scene.lights, scene.materials
    K_amb = row3(mats.ambient, m)
    K_diff = row3(mats.diffuse, m)
    K_spec = row3(mats.specular, m)
    K_shi = mats.shininess[m]
    phong = mats.phong[m]
    total = add(mul(global_ambient, K_amb), row3(mats.emission, m))
    for k in range(light_count(lights)):
        if lights.kind[k] > SPOT:   # the local model's lights have the lowest kind codes
            continue
        to_light, distance, attenuation, C_spot = local_incidence(lights, k, p)
        # I_amb = K_amb ⊗ L_amb (never shadowed)
        total = add(total, scale(mul(K_amb, row3(lights.ambient, k)), C_spot))
        # I_diff = max(N·L, 0) K_diff ⊗ L_diff; I_spec = max(R·V or N·H, 0)^K_shi K_spec ⊗ L_spec
        I_diff = scale(mul(K_diff, row3(lights.diffuse, k)), max(dot(n, to_light), 0.0))
        if phong:
            cosine = dot(reflect(to_light, n), to_eye)
        else:
            cosine = dot(n, normalize(add(to_light, to_eye)))
        power = max(cosine, 0.0) ** K_shi if K_shi > 0.0 else 1.0   # 0^0 = 1, as the reference
        I_spec = scale(mul(K_spec, row3(lights.specular, k)), power)
        lit = scale(add(I_diff, I_spec), C_spot * attenuation)
        if max3(lit) <= 0.0:
            continue
        # Shadow ray: S = 0 if anything lies between p and the light
        origin = offset_origin(p, ng, to_light, scene.epsilon)
        t_max = distance * SHADOW_RAY_SHRINK_FACTOR if distance < np.inf else np.inf
        if not occluded(scene.tracer, lights, origin, to_light, t_max, rays[0], rays[1], rays[2]):
            total = add(total, lit)
    return total


@njit(fastmath=FASTMATH, cache=True, _nrt=False)
def _push(pending, top, o, d, weight, depth, term):
    """Put a ray on the stack of rays still to trace; returns the new stack height.

    Not ``inline="always"``: numba 0.68's IR inliner mis-bound this call inside the stack loop
    (the mirror-and-glass test then never finished), so it stays a plain call.
    """
    pending.origin[top, 0], pending.origin[top, 1], pending.origin[top, 2] = o
    pending.direction[top, 0], pending.direction[top, 1], pending.direction[top, 2] = d
    pending.weight[top, 0], pending.weight[top, 1], pending.weight[top, 2] = weight
    pending.depth[top] = depth
    pending.term[top] = term
    return top + 1


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _record(c, depth, term, first_local, first_reflection, first_refraction):
    """Add a contribution ``c`` to the first-hit term its ray belongs to (local at depth 0, else ``term``)."""
    if depth == 0:
        return add(first_local, c), first_reflection, first_refraction
    if term == REFLECTION_TERM:
        return first_local, add(first_reflection, c), first_refraction
    return first_local, first_reflection, add(first_refraction, c)


@njit(fastmath=FASTMATH, cache=True, _nrt=False)
def _push_secondary(scene, pending, top, hit, w, depth, term):
    """Push the mirror and refracted rays of a :data:`WhittedHit`; returns the new stack height.

    Glass splits by the Fresnel reflectance F: K_trans F joins the mirror weight, and
    K_trans (1 − F) goes to the refracted ray (none under total internal reflection).
    """
    mats = scene.materials
    m, p, ng, ns, to_eye = hit
    outside = dot(ng, to_eye) >= 0.0
    ng_side = ng if outside else neg(ng)
    ns_side = ns if outside else neg(ns)
    K_trans = row3(mats.transmission, m)
    reflect_weight = row3(mats.mirror, m)
    if max3(K_trans) > 0.0:
        # The outward normal tells the side: η = η_t / η_i
        eta = mats.ior[m] if outside else 1.0 / mats.ior[m]
        cos_o = max(dot(to_eye, ns_side), MIN_COSINE)
        F, cos_t = fresnel_dielectric(cos_o, eta)
        reflect_weight = add(reflect_weight, scale(K_trans, F))
        if F < 1.0:
            direction = refract(to_eye, ns_side, eta, cos_o, cos_t)
            weight = mul(w, scale(K_trans, 1.0 - F))
            if max3(weight) > 0.0:
                origin = offset_origin(p, ng_side, direction, scene.epsilon)
                top = _push(pending, top, origin, direction, weight, depth + 1,
                            REFRACTION_TERM if depth == 0 else term)
    weight = mul(w, reflect_weight)
    if max3(weight) > 0.0:
        direction = reflect(to_eye, ns_side)
        origin = offset_origin(p, ng_side, direction, scene.epsilon)
        top = _push(pending, top, origin, direction, weight, depth + 1, REFLECTION_TERM if depth == 0 else term)
    return top


@njit(fastmath=FASTMATH, cache=True, inline="always")
def trace_whitted(scene, settings, o, d, rays, pending):
    """I along one camera ray: ``(image, local, reflection, refraction, normal)`` 3-tuples.

    ``scene`` is the :class:`~inei.integrators.tiles.SceneArrays`, ``settings`` the
    :data:`WhittedSettings`, ``rays`` the scratch space of the ray queries and ``pending``
    the :data:`PendingRays` stack that replaces recursion.
    """
    zero = (0.0, 0.0, 0.0)
    image, first_local, first_reflection, first_refraction, first_normal = zero, zero, zero, zero, zero
    surfaces, mats = scene.surfaces, scene.materials
    top = _push(pending, 0, o, d, (1.0, 1.0, 1.0), 0, LOCAL_TERM)
    while top > 0:
        # The next pending ray
        top -= 1
        o, d, w = row3(pending.origin, top), row3(pending.direction, top), row3(pending.weight, top)
        depth, term = pending.depth[top], pending.term[top]
        t, tri, u, v, shape = intersect_scene(scene.tracer, scene.lights, o, d, np.inf, rays[0], rays[1], rays[2])

        # A miss sees the background
        if tri < 0:
            c = mul(w, vec3(settings.background))
            image = add(image, c)
            first_local, first_reflection, first_refraction = _record(c, depth, term, first_local, first_reflection,
                                                                      first_refraction)
            continue

        # The hit seen from its side: two-sided lighting flips the normal and takes the back material
        p, ng, ns = surface_at(scene.triangles, surfaces.geometric_normals, surfaces.normals, tri, u, v)
        m = surfaces.material[tri]
        to_eye = neg(d)
        n = ns
        if settings.two_sided and dot(ng, to_eye) < 0.0:
            n = neg(ns)
            m = mats.back[m]
        ng_side = ng if dot(ng, to_eye) >= 0.0 else neg(ng)
        if depth == 0:
            first_normal = n

        # I_local with shadow rays
        c = mul(w, local_shading(scene, m, p, ng_side, n, to_eye, vec3(settings.global_ambient), rays))
        image = add(image, c)
        first_local, first_reflection, first_refraction = _record(c, depth, term, first_local, first_reflection,
                                                                  first_refraction)

        # Mirror and refraction: more rays to trace
        if depth < settings.max_depth and top + 2 <= MAX_STACK:
            top = _push_secondary(scene, pending, top, WhittedHit(m, p, ng, ns, to_eye), w, depth, term)
    return image, first_local, first_reflection, first_refraction, first_normal


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _whitted_sample(settings, scene, o, d, state, rays, scratch):
    image, local, reflection, refraction, normal = trace_whitted(scene, settings, o, d, rays, scratch)
    return image, (local, reflection, refraction, normal)


def _pending_rays(settings, arrays) -> PendingRays:
    return PendingRays(np.empty((MAX_STACK, 3)), np.empty((MAX_STACK, 3)), np.empty((MAX_STACK, 3)),
                       np.empty(MAX_STACK, np.int64), np.empty(MAX_STACK, np.int64))


@njit(fastmath=FASTMATH, cache=True, nogil=True, _nrt=False)
def _whitted_worker(worker, worker_count, next_tile, tiles, samples, tracer, triangles, surfaces, materials,
                    textures, lights, view, settings, out, scratch):
    """A tile worker of Whitted ray tracing (:mod:`inei.integrators.tiles`)."""
    run_tile_worker(_whitted_sample, next_tile, tiles, samples, tracer, triangles, surfaces, materials, textures,
                    lights, view, settings, out, scratch)


register_integrator(WhittedSettings, _whitted_worker, _pending_rays)


def whitted_settings(settings) -> WhittedSettings:
    """The :data:`WhittedSettings` of a scene's render settings."""
    return WhittedSettings(int(settings.max_depth), np.asarray(settings.background, np.float64),
                           np.asarray(settings.global_ambient, np.float64), bool(settings.two_sided))


def render_whitted(scene, *, spp: Optional[int] = None, time_budget: Optional[float] = None,
                   seed: Optional[int] = None, progress: Optional[Callable[[int, Optional[int]], None]] = None,
                   aovs: bool = False, first_sample: int = 0) -> IntegratorResult:
    """Render ``scene`` with Whitted ray tracing; arguments as :func:`inei.integrators.path.render_path`."""
    return render_progressive(scene, whitted_settings(scene.settings), AOV_NAMES, spp=spp, time_budget=time_budget,
                              seed=seed, progress=progress, aovs=aovs, first_sample=first_sample)
