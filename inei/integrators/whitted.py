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

from typing import Callable, Optional

import numpy as np
from numba import njit, prange

from ..materials.bsdf import fresnel_dielectric, refract
from ..lights.dispatch import light_count, local_incidence
from ..lights.kinds import SPOT
from ..sampling import qmc_2d, seed_state
from ..unowned import unowned_fields
from ..vecmath import FASTMATH, add, dot, max3, mul, neg, normalize, reflect, row3, scale
from .kernels import (camera_ray, intersect_scene, keep_alive, new_tile_scratch, occluded, offset_origin, surface_at,
                      unowned, unowned_scratch, unowned_tracer)
from .packed import pack_scene
from .progressive import Progressive, resolve_budget
from .result import IntegratorResult

AOV_NAMES = ("local", "reflection", "refraction", "normal")
MAX_STACK = 256                          # pending rays of the explicit recursion
LOCAL_TERM, REFLECTION_TERM, REFRACTION_TERM = 0, 1, 2   # the first-hit term a pending ray belongs to
SHADOW_RAY_SHRINK_FACTOR = 1.0 - 1e-6    # shadow rays stop just short of a point light


@njit(fastmath=FASTMATH, cache=True)
def local_shading(tracer, lights, mats, m, p, ng, n, to_eye, global_ambient, epsilon, stack, words, floats):
    """I_local at point ``p`` (normal ``n`` already chosen for the side, material row ``m``).

    Only the local model's lights (directional, point, spot) of the table shine here.
    """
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
        origin = offset_origin(p, ng, to_light, epsilon)
        t_max = distance * SHADOW_RAY_SHRINK_FACTOR if distance < np.inf else np.inf
        if not occluded(tracer, lights, origin, to_light, t_max, stack, words, floats):
            total = add(total, lit)
    return total


@njit(fastmath=FASTMATH, cache=True)
def _push(pending_o, pending_d, pending_w, pending_depth, branch, top, o, d, weight, depth, term):
    """Put a ray on the stack of rays still to trace; returns the new stack height.

    Not ``inline="always"``: numba 0.68's IR inliner mis-bound this call inside the stack loop
    (the mirror-and-glass test then never finished), so it stays a plain call.
    """
    pending_o[top, 0], pending_o[top, 1], pending_o[top, 2] = o
    pending_d[top, 0], pending_d[top, 1], pending_d[top, 2] = d
    pending_w[top, 0], pending_w[top, 1], pending_w[top, 2] = weight
    pending_depth[top] = depth
    branch[top] = term
    return top + 1


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _record(c, depth, term, first_local, first_reflection, first_refraction):
    """Add a contribution ``c`` to the first-hit term its ray belongs to (local at depth 0, else ``term``)."""
    if depth == 0:
        return add(first_local, c), first_reflection, first_refraction
    if term == REFLECTION_TERM:
        return first_local, add(first_reflection, c), first_refraction
    return first_local, first_reflection, add(first_refraction, c)


@njit(fastmath=FASTMATH, cache=True)
def trace_whitted(tracer, triangles, geometric_normals, normals, tri_material, mats, lights, o, d, max_depth,
                  background, global_ambient, two_sided, epsilon, stack, words, floats, pending_o, pending_d,
                  pending_w, pending_depth, branch):
    """I along one camera ray: ``(image, local, reflection, refraction, normal)`` 3-tuples."""
    zero = (0.0, 0.0, 0.0)
    image, first_local, first_reflection, first_refraction, first_normal = zero, zero, zero, zero, zero
    # Explicit recursion: rays still to trace, with the weight their radiance enters I with
    # (branch: the first-hit term a ray's radiance belongs to)
    top = _push(pending_o, pending_d, pending_w, pending_depth, branch, 0, o, d, (1.0, 1.0, 1.0), 0, LOCAL_TERM)
    while top > 0:
        top -= 1
        o = (pending_o[top, 0], pending_o[top, 1], pending_o[top, 2])
        d = (pending_d[top, 0], pending_d[top, 1], pending_d[top, 2])
        w = (pending_w[top, 0], pending_w[top, 1], pending_w[top, 2])
        depth = pending_depth[top]
        term = branch[top]
        t, tri, u, v, shape = intersect_scene(tracer, lights, o, d, np.inf, stack, words, floats)
        if tri < 0:
            c = mul(w, background)
            image = add(image, c)
            first_local, first_reflection, first_refraction = _record(c, depth, term, first_local, first_reflection,
                                                                      first_refraction)
            continue
        p, ng, ns = surface_at(triangles, geometric_normals, normals, tri, u, v)
        m = tri_material[tri]
        to_eye = neg(d)
        n = ns
        if two_sided and dot(ng, to_eye) < 0.0:
            n = neg(ns)
            m = mats.back[m]
        ng_side = ng if dot(ng, to_eye) >= 0.0 else neg(ng)
        if depth == 0:
            first_normal = n
        c = mul(w, local_shading(tracer, lights, mats, m, p, ng_side, n, to_eye, global_ambient, epsilon,
                                 stack, words, floats))
        image = add(image, c)
        first_local, first_reflection, first_refraction = _record(c, depth, term, first_local, first_reflection,
                                                                  first_refraction)
        if depth >= max_depth or top + 2 > MAX_STACK:
            continue
        K_mirror = row3(mats.mirror, m)
        K_trans = row3(mats.transmission, m)
        reflect_weight = K_mirror
        ns_side = ns if dot(ng, to_eye) >= 0.0 else neg(ns)
        if max3(K_trans) > 0.0:
            # Glass: Fresnel between reflection and refraction; the outward normal tells the side
            if dot(ng, to_eye) >= 0.0:
                eta = mats.ior[m]
            else:
                eta = 1.0 / mats.ior[m]
            cos_o = max(dot(to_eye, ns_side), 1e-9)
            F, cos_t = fresnel_dielectric(cos_o, eta)
            reflect_weight = add(reflect_weight, scale(K_trans, F))
            if F < 1.0:
                direction = refract(to_eye, ns_side, eta, cos_o, cos_t)
                weight = mul(w, scale(K_trans, 1.0 - F))
                if max3(weight) > 0.0:
                    origin = offset_origin(p, ng_side, direction, epsilon)
                    top = _push(pending_o, pending_d, pending_w, pending_depth, branch, top, origin, direction, weight,
                                depth + 1, REFRACTION_TERM if depth == 0 else term)
        weight = mul(w, reflect_weight)
        if max3(weight) > 0.0:
            direction = reflect(to_eye, ns_side)
            origin = offset_origin(p, ng_side, direction, epsilon)
            top = _push(pending_o, pending_d, pending_w, pending_depth, branch, top, origin, direction, weight,
                        depth + 1, REFLECTION_TERM if depth == 0 else term)
    return image, first_local, first_reflection, first_refraction, first_normal


@njit(fastmath=FASTMATH, cache=True, parallel=True)
def _render_tiles(tiles, sample_start, sample_count, seed, camera, width, height, tracer, triangles,
                  geometric_normals, normals, tri_material, mats, lights, max_depth, background, global_ambient, two_sided, epsilon,
                  accumulator, terms, want_terms):
    for k in prange(tiles.shape[0]):
        tile_tracer = unowned_tracer(tracer)
        tile_lights = unowned_fields(lights)
        tile_triangles, tile_normals = unowned(triangles), unowned(normals)
        tile_geometric = unowned(geometric_normals)
        tile_material, tile_mats = unowned(tri_material), unowned_fields(mats)
        scratch = new_tile_scratch()
        state, stack, words, floats = unowned_scratch(scratch)
        pending_o = np.empty((MAX_STACK, 3))
        pending_d = np.empty((MAX_STACK, 3))
        pending_w = np.empty((MAX_STACK, 3))
        pending_depth = np.empty(MAX_STACK, np.int64)
        branch = np.empty(MAX_STACK, np.int64)
        sums = np.zeros(15)
        x0, y0, x1, y1 = tiles[k, 0], tiles[k, 1], tiles[k, 2], tiles[k, 3]
        for y in range(y0, y1):
            for x in range(x0, x1):
                pixel = y * width + x
                sums[:] = 0.0
                for s in range(sample_start, sample_start + sample_count):
                    seed_state(state, seed, pixel, s)
                    jitter_x, jitter_y = qmc_2d(state, 0)
                    o, d = camera_ray(camera, x, y, jitter_x, jitter_y, width, height)
                    result = trace_whitted(tile_tracer, tile_triangles, tile_geometric, tile_normals, tile_material,
                                           tile_mats, tile_lights, o, d, max_depth, background,
                                           global_ambient, two_sided, epsilon, stack, words, floats, pending_o,
                                           pending_d, pending_w, pending_depth, branch)
                    for j in range(5):
                        for c in range(3):
                            sums[3 * j + c] += result[j][c]
                for c in range(3):
                    accumulator[y, x, c] += sums[c]
                if want_terms:
                    for c in range(12):
                        terms[y, x, c] += sums[3 + c]
        keep_alive(scratch)


def render_whitted(scene, *, spp: Optional[int] = None, time_budget: Optional[float] = None,
                   seed: Optional[int] = None, progress: Optional[Callable[[int, Optional[int]], None]] = None,
                   aovs: bool = False) -> IntegratorResult:
    """Render ``scene`` with Whitted ray tracing; arguments as :func:`inei.integrators.path.render_path`."""
    settings = scene.settings
    spp, time_budget = resolve_budget(settings.spp, spp, time_budget)
    seed = settings.seed if seed is None else int(seed)
    packed = pack_scene(scene)
    width, height = scene.camera.width, scene.camera.height
    background = tuple(float(c) for c in settings.background)
    global_ambient = tuple(float(c) for c in settings.global_ambient)

    def kernel(tiles, start, count, accumulator, terms):
        _render_tiles(tiles, start, count, seed, packed.camera, width, height, packed.tracer, packed.triangles,
                      packed.surfaces.geometric_normals, packed.surfaces.normals, packed.surfaces.material, packed.materials, packed.lights,
                      int(settings.max_depth), background, global_ambient, bool(settings.two_sided),
                      packed.scene_scale, accumulator, terms, aovs)

    renderer = Progressive(kernel, width, height, 12 if aovs else 0)
    interrupted = renderer.run(spp, time_budget, progress)
    terms = {name: renderer.term(3 * k, 3) for k, name in enumerate(AOV_NAMES)} if aovs else {}
    return IntegratorResult(image=renderer.image(), aovs=terms, spp=renderer.samples_per_pixel,
                            interrupted=interrupted)
