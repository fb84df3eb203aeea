"""The path tracer: next-event estimation, MIS, Russian roulette and subsurface random walks.

Each camera sample follows one path inside a single compiled loop (a "megakernel",
:func:`trace_path`); pixels are rendered in parallel over tiles by
:mod:`inei.integrators.progressive`. At every surface vertex:

1. Emission. A front-facing emissive triangle or an analytic light that the path hits adds
   throughput ⊗ L_e, weighted by the power heuristic w = p_bsdf² / (p_bsdf² + p_light²)
   against the light sampling that could have found it (w = 1 after a delta bounce and for
   camera rays).
2. Next-event estimation. One light is chosen uniformly (probability 1/E), a point or
   direction on it sampled (:func:`inei.lights.dispatch.sample_light`) and a shadow ray traced;
   the contribution throughput ⊗ f_r ⊗ L_i cos θ_i / (p_light / E) is weighted by the power
   heuristic against BSDF sampling (w = 1 for delta lights).
3. BSDF sampling (:func:`inei.materials.bsdf.sample_bsdf`) picks the next direction; throughput is
   multiplied by f_r cos θ_i / p.
4. Russian roulette from :data:`RR_DEPTH` bounces on: the path survives with probability
   q = min(max(throughput) η², 0.95) and is divided by q (Mitsuba 3's rule; η is the
   product of the relative indices of refraction crossed).

Rays that escape add the lights at infinity (skies, sun, environment map) with MIS; when
the scene has none, camera rays (and rays after only delta bounces) see
``settings.background``, which does not light the scene.

Maximum depth. ``max_depth`` counts path segments, exactly as Mitsuba 3's ``max_depth``:
1 shows only lights seen directly, 2 adds direct lighting, 3 one indirect bounce, and so
on; 0 renders black. A scattering event in a medium counts as a bounce, as in Mitsuba's
``volpath``.

Subsurface scattering. A material with ``subsurface`` is a smooth dielectric boundary of
index ``ior`` around a homogeneous medium with σ_t = 1 / mean free path and
σ_s = albedo σ_t (per RGB channel) and Henyey–Greenstein phase function of anisotropy g.
Inside, free-flight distances are sampled with a channel c chosen with probability w_c
proportional to the path's throughput in c, and t ∼ σ_t,c exp(−σ_t,c t) ("spectral MIS",
the one-sample MIS over channels of Wilkie et al. 2014: the weight uses the mixture density
p(t) = Σ_c w_c σ_t,c exp(−σ_t,c t)), so that the throughput changes by σ_s T(t) / p(t) at a
scattering event and by T(d) / P(t > d), P = Σ_c w_c T_c(d), when the boundary at distance
d is reached. Weighting by throughput keeps the weights bounded in strongly coloured media.
There is no next-event estimation inside a medium (the dielectric boundary would block
every shadow ray, as in Mitsuba's ``volpath``).

Term buffers (``aovs=True``), pixel means: ``emission`` (emitters and background seen
directly), ``direct`` (light after exactly one scattering event), ``indirect`` (after two
or more), ``diffuse`` and ``specular`` (what reached the camera through the diffuse lobe,
resp. the glossy or delta components, at the first vertex), ``albedo`` (reflectance at
the first hit, K_diff + K_spec + K_mirror + K_trans clipped to 1, or the medium's albedo)
and ``normal`` (shading normal at the first hit, facing the camera).
emission + direct + indirect = emission + diffuse + specular = the image.
"""
from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np
from numba import njit, prange

from ..materials.bsdf import ABSORBED, DIELECTRIC_TRANSMISSION, eval_bsdf, has_smooth_component, sample_bsdf
from ..lights.dispatch import (SHADOW_RAY_SHRINK, infinite_at, infinite_count, infinite_emission, light_count, mesh_pdf,
                               sample_light, shape_emission, shape_pdf)
from ..sampling import next_float, power_heuristic, qmc_1d, qmc_2d, sample_henyey_greenstein, seed_state
from ..unowned import unowned_fields
from ..vecmath import FASTMATH, add, dot, length, max3, mul, neg, row3, scale, sub, to_world
from .kernels import (camera_ray, flip_to, intersect_scene, keep_alive, new_tile_scratch, occluded, offset_origin,
                      surface_at, unowned, unowned_scratch, unowned_tracer)
from .packed import pack_scene
from .progressive import Progressive, resolve_budget
from .result import IntegratorResult

RR_DEPTH = 5                   # Russian roulette from this many bounces on (Mitsuba's rr_depth)
QMC_BOUNCES = 1                # the first bounce draws Owen-scrambled Sobol' numbers, later ones PCG32
DIMENSIONS_PER_BOUNCE = 4      # light choice, light point (2D), component choice, direction (2D)
RR_MAX_SURVIVAL = 0.95
AOV_NAMES = ("emission", "direct", "indirect", "diffuse", "specular", "albedo", "normal")
AOV_CHANNELS = 3 * len(AOV_NAMES)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _uniform_1d(state, depth, slot):
    """The ``slot``-th uniform number of bounce ``depth``: quasi-random early, pseudo-random later."""
    if depth < QMC_BOUNCES:
        return qmc_1d(state, 1 + DIMENSIONS_PER_BOUNCE * depth + slot)
    return next_float(state)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _uniform_2d(state, depth, slot):
    if depth < QMC_BOUNCES:
        return qmc_2d(state, 1 + DIMENSIONS_PER_BOUNCE * depth + slot)
    return next_float(state), next_float(state)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _channel_weights(throughput):
    """Probabilities of the RGB channels for distance sampling: ∝ throughput (uniform if it is 0)."""
    total = throughput[0] + throughput[1] + throughput[2]
    if total <= 0.0:
        return (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)
    return (throughput[0] / total, throughput[1] / total, throughput[2] / total)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _ratio(a, b):
    """Per-channel a / b (0 where b = 0)."""
    return (a[0] / b[0] if b[0] != 0.0 else 0.0, a[1] / b[1] if b[1] != 0.0 else 0.0,
            a[2] / b[2] if b[2] != 0.0 else 0.0)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _record(c, bounces, share, emitted, direct, diffuse):
    """Sort a contribution ``c`` that scattered ``bounces`` times into the term sums."""
    if bounces == 0:
        return add(emitted, c), direct, diffuse
    diffuse = add(diffuse, mul(c, share))
    if bounces == 1:
        return emitted, add(direct, c), diffuse
    return emitted, direct, diffuse


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _russian_roulette(throughput, eta_product, state):
    """(survives, throughput): survival with q = min(max(throughput) η², 0.95), survivors divided by q."""
    q = min(max3(throughput) * eta_product * eta_product, RR_MAX_SURVIVAL)
    if next_float(state) >= q:
        return False, throughput
    return True, scale(throughput, 1.0 / q)


@njit(fastmath=FASTMATH, cache=True)
def _first_hit_albedo(mats, m):
    if mats.has_medium[m]:
        return _ratio(row3(mats.sigma_s, m), row3(mats.sigma_t, m))
    # K_diff + K_spec + K_mirror + K_trans
    total = add(add(add(row3(mats.diffuse, m), row3(mats.specular, m)), row3(mats.mirror, m)), row3(mats.transmission, m))
    return (min(total[0], 1.0), min(total[1], 1.0), min(total[2], 1.0))


@njit(fastmath=FASTMATH, cache=True)
def trace_path(tracer, triangles, geometric_normals, normals, tri_material, tri_light, mats, lights, o, d, state, stack,
               words, floats, max_depth, background, epsilon):
    """Radiance arriving at ``o`` from direction −``d`` along one sampled path.

    ``tracer`` answers triangle queries (:mod:`inei.integrators.kernels`); ``triangles``,
    ``geometric_normals``, ``normals``, ``tri_material`` and ``tri_light`` are the per-triangle arrays of
    :class:`~inei.integrators.packed.SurfaceArrays`; ``state`` the random stream;
    ``stack``, ``words``, ``floats`` scratch space of the ray queries.

    Returns ``(L, emitted, direct, diffuse, albedo, normal)``: the estimate and its terms
    (see the module docstring), all 3-tuples.
    """
    zero = (0.0, 0.0, 0.0)
    L = zero
    emitted, direct, diffuse = zero, zero, zero
    albedo, normal = zero, zero
    if max_depth <= 0:
        return L, emitted, direct, diffuse, albedo, normal
    throughput = (1.0, 1.0, 1.0)
    share = (1.0, 1.0, 1.0)          # diffuse lobe's share of the throughput after the first vertex
    eta_product = 1.0
    prev_pdf, prev_delta = 0.0, True
    prev_p, prev_n = o, (0.0, 0.0, 1.0)
    specular_chain = True
    medium = -1
    depth = 0
    light_total = light_count(lights)
    selection = 1.0 / light_total if light_total > 0 else 0.0
    while True:
        t, tri, u, v, shape = intersect_scene(tracer, lights, o, d, np.inf, stack, words, floats)

        # Inside a medium: free flight to a scattering event or to the boundary
        if medium >= 0:
            if t == np.inf:
                break   # leaked out of a closed mesh (numerically): give up the path
            # A channel c with probability w_c ∝ throughput_c, then t ∼ σ_t,c exp(−σ_t,c t)
            weights = _channel_weights(throughput)
            u_channel = next_float(state)
            channel = 0 if u_channel < weights[0] else (1 if u_channel < weights[0] + weights[1] else 2)
            sigma_t = row3(mats.sigma_t, medium)
            t_scatter = -math.log(1.0 - next_float(state)) / sigma_t[channel]
            if t_scatter < t:
                # Scattering event: throughput ⊗= σ_s T(t) / p(t), p(t) = Σ_c w_c σ_t,c T_c(t)
                transmittance = (math.exp(-sigma_t[0] * t_scatter), math.exp(-sigma_t[1] * t_scatter),
                                 math.exp(-sigma_t[2] * t_scatter))
                pdf = dot(weights, mul(sigma_t, transmittance))
                sigma_s = row3(mats.sigma_s, medium)
                throughput = scale(mul(throughput, mul(sigma_s, transmittance)), 1.0 / pdf)
                if depth + 1 >= max_depth:
                    break
                # Henyey–Greenstein phase function, sampled exactly (weight 1)
                o = add(o, scale(d, t_scatter))
                d = to_world(sample_henyey_greenstein(next_float(state), next_float(state),
                                                      mats.anisotropy[medium]), d)
                prev_delta = True
                depth += 1
                if depth >= RR_DEPTH:
                    survives, throughput = _russian_roulette(throughput, eta_product, state)
                    if not survives:
                        break
                continue
            # Reached the boundary: throughput ⊗= T(d) / P(t > d), P = Σ_c w_c T_c(d)
            transmittance = (math.exp(-sigma_t[0] * t), math.exp(-sigma_t[1] * t), math.exp(-sigma_t[2] * t))
            throughput = scale(mul(throughput, transmittance), 1.0 / dot(weights, transmittance))

        # Escaped: the lights at infinity, or the background
        if t == np.inf:
            if infinite_count(lights) > 0:
                for k in range(infinite_count(lights)):
                    e = infinite_at(lights, k)
                    Le, pdf_light = infinite_emission(lights, e, d, prev_n)
                    w = 1.0 if prev_delta else power_heuristic(prev_pdf, selection * pdf_light)
                    c = scale(mul(throughput, Le), w)
                    L = add(L, c)
                    emitted, direct, diffuse = _record(c, depth, share, emitted, direct, diffuse)
            elif specular_chain:
                c = mul(throughput, background)
                L = add(L, c)
                emitted, direct, diffuse = _record(c, depth, share, emitted, direct, diffuse)
            break

        # An analytic area light: its emission, then the path ends (it does not reflect)
        if shape >= 0:
            x = add(o, scale(d, t))
            Le = shape_emission(lights, shape, x, d)
            w = 1.0 if prev_delta else power_heuristic(prev_pdf, selection * shape_pdf(lights, shape, prev_p, x, d))
            c = scale(mul(throughput, Le), w)
            L = add(L, c)
            emitted, direct, diffuse = _record(c, depth, share, emitted, direct, diffuse)
            break

        p, ng, ns = surface_at(triangles, geometric_normals, normals, tri, u, v)
        m = tri_material[tri]
        wo = neg(d)
        nf = flip_to(ns, wo)
        if depth == 0:
            albedo = _first_hit_albedo(mats, m)
            normal = nf

        # Emission of a front-facing emissive triangle
        e_tri = tri_light[tri]
        if e_tri >= 0 and dot(d, ng) < 0.0:
            Le = row3(mats.emission, m)
            w = 1.0 if prev_delta else power_heuristic(prev_pdf, selection * mesh_pdf(lights, e_tri, prev_p, p, d, ng))
            c = scale(mul(throughput, Le), w)
            L = add(L, c)
            emitted, direct, diffuse = _record(c, depth, share, emitted, direct, diffuse)

        if depth + 1 >= max_depth:
            break

        # Next-event estimation: one light, one shadow ray
        if light_total > 0 and has_smooth_component(mats, m):
            e = min(int(_uniform_1d(state, depth, 0) * light_total), light_total - 1)
            u1, u2 = _uniform_2d(state, depth, 1)
            wi, distance, Li, pdf_light, delta_light = sample_light(lights, triangles, geometric_normals, e, p, nf, u1, u2)
            if pdf_light > 0.0 and max3(Li) > 0.0:
                f, f_diffuse, pdf_bsdf = eval_bsdf(mats, m, ns, ng, wo, wi)
                if max3(f) > 0.0:
                    # Aim from the offset origin at the sampled light point itself
                    origin = offset_origin(p, ng, wi, epsilon)
                    shadow_direction, t_max = wi, np.inf
                    if distance < np.inf:
                        to_light_point = sub(add(p, scale(wi, distance)), origin)
                        span = length(to_light_point)
                        shadow_direction = scale(to_light_point, 1.0 / span)
                        t_max = span * (1.0 - SHADOW_RAY_SHRINK)
                    if not occluded(tracer, lights, origin, shadow_direction, t_max, stack, words, floats):
                        pdf_choice = selection * pdf_light
                        w = 1.0 if delta_light else power_heuristic(pdf_choice, pdf_bsdf)
                        k = abs(dot(nf, wi)) * w / pdf_choice
                        c = scale(mul(mul(throughput, f), Li), k)
                        L = add(L, c)
                        nee_share = _ratio(f_diffuse, f) if depth == 0 else share
                        emitted, direct, diffuse = _record(c, depth + 1, nee_share, emitted, direct, diffuse)

        # BSDF sampling: the next direction
        uc = _uniform_1d(state, depth, 2)
        u1, u2 = _uniform_2d(state, depth, 3)
        wi, weight, weight_diffuse, pdf, delta, kind, eta = sample_bsdf(mats, m, ns, ng, wo, uc, u1, u2)
        if kind == ABSORBED or max3(weight) <= 0.0:
            break
        if depth == 0:
            share = _ratio(weight_diffuse, weight)
        throughput = mul(throughput, weight)
        if kind == DIELECTRIC_TRANSMISSION and mats.has_medium[m]:
            medium = m if dot(wi, ng) < 0.0 else -1
        if not delta:
            specular_chain = False
        eta_product *= eta
        prev_pdf, prev_delta, prev_p, prev_n = pdf, delta, p, nf
        o = offset_origin(p, ng, wi, epsilon)
        d = wi
        depth += 1

        # Russian roulette
        if depth >= RR_DEPTH:
            survives, throughput = _russian_roulette(throughput, eta_product, state)
            if not survives:
                break
    return L, emitted, direct, diffuse, albedo, normal


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _finite(c):
    return math.isfinite(c[0]) and math.isfinite(c[1]) and math.isfinite(c[2])


@njit(fastmath=FASTMATH, cache=True, parallel=True)
def _render_tiles(tiles, sample_start, sample_count, seed, camera, width, height, tracer, triangles,
                  geometric_normals, normals, tri_material, tri_light, mats, lights, max_depth, background, epsilon,
                  accumulator, terms, want_terms):
    for k in prange(tiles.shape[0]):
        # Views without reference counts for the hot loop (see kernels.unowned), scratch included
        tile_tracer = unowned_tracer(tracer)
        tile_lights = unowned_fields(lights)
        tile_triangles, tile_normals = unowned(triangles), unowned(normals)
        tile_geometric = unowned(geometric_normals)
        tile_material, tile_light, tile_mats = unowned(tri_material), unowned(tri_light), unowned_fields(mats)
        scratch = new_tile_scratch()
        state, stack, words, floats = unowned_scratch(scratch)
        x0, y0, x1, y1 = tiles[k, 0], tiles[k, 1], tiles[k, 2], tiles[k, 3]
        for y in range(y0, y1):
            for x in range(x0, x1):
                pixel = y * width + x
                total = (0.0, 0.0, 0.0)
                s_emitted, s_direct, s_diffuse = total, total, total
                s_albedo, s_normal = total, total
                for s in range(sample_start, sample_start + sample_count):
                    seed_state(state, seed, pixel, s)
                    jitter_x, jitter_y = qmc_2d(state, 0)
                    o, d = camera_ray(camera, x, y, jitter_x, jitter_y, width, height)
                    L, emitted, direct, diffuse, albedo, normal = trace_path(
                        tile_tracer, tile_triangles, tile_geometric, tile_normals, tile_material, tile_light,
                        tile_mats, tile_lights,
                        o, d, state, stack, words, floats, max_depth, background, epsilon)
                    if not (_finite(L) and _finite(emitted) and _finite(direct) and _finite(diffuse)):
                        continue   # a numerically failed sample counts as black
                    total = add(total, L)
                    if want_terms:
                        s_emitted = add(s_emitted, emitted)
                        s_direct = add(s_direct, direct)
                        s_diffuse = add(s_diffuse, diffuse)
                        s_albedo = add(s_albedo, albedo)
                        s_normal = add(s_normal, normal)
                for c in range(3):
                    accumulator[y, x, c] += total[c]
                if want_terms:
                    for c in range(3):
                        terms[y, x, c] += s_emitted[c]
                        terms[y, x, 3 + c] += s_direct[c]
                        terms[y, x, 6 + c] += total[c] - s_emitted[c] - s_direct[c]
                        terms[y, x, 9 + c] += s_diffuse[c]
                        terms[y, x, 12 + c] += total[c] - s_emitted[c] - s_diffuse[c]
                        terms[y, x, 15 + c] += s_albedo[c]
                        terms[y, x, 18 + c] += s_normal[c]
        keep_alive(scratch)


def render_path(scene, *, spp: Optional[int] = None, time_budget: Optional[float] = None,
                seed: Optional[int] = None, progress: Optional[Callable[[int, Optional[int]], None]] = None,
                aovs: bool = False) -> IntegratorResult:
    """Render ``scene`` with the path tracer.

    Parameters
    ----------
    scene : Scene
        A built scene (:func:`inei.load_scene`); ``scene.settings`` gives ``max_depth``,
        ``background``, ``specular`` and the defaults for ``spp`` and ``seed``.
    spp : int, optional
        Samples per pixel (default: ``settings.spp`` unless a time budget is given).
    time_budget : float, optional
        Stop after about this many seconds (at a pass boundary, at least 1 spp).
    seed : int, optional
        Random seed (default ``settings.seed``); the image is a function of seed and spp.
    progress : callable, optional
        ``progress(samples_per_pixel_done, total_spp_or_None)`` after every pass.
    aovs : bool
        Also return the term buffers (see the module docstring).

    Returns
    -------
    IntegratorResult
        ``image`` (H, W, 3) float32 radiance; ``interrupted`` after Ctrl-C.
    """
    settings = scene.settings
    spp, time_budget = resolve_budget(settings.spp, spp, time_budget)
    seed = settings.seed if seed is None else int(seed)
    packed = pack_scene(scene)
    width, height = scene.camera.width, scene.camera.height
    background = tuple(float(c) for c in settings.background)

    def kernel(tiles, start, count, accumulator, terms):
        _render_tiles(tiles, start, count, seed, packed.camera, width, height, packed.tracer, packed.triangles,
                      packed.surfaces.geometric_normals, packed.surfaces.normals, packed.surfaces.material, packed.surfaces.light, packed.materials, packed.lights, int(settings.max_depth), background,
                      packed.scene_scale, accumulator, terms, aovs)

    renderer = Progressive(kernel, width, height, AOV_CHANNELS if aovs else 0)
    interrupted = renderer.run(spp, time_budget, progress)
    terms = {}
    if aovs:
        terms = {name: renderer.term(3 * k, 3) for k, name in enumerate(AOV_NAMES)}
    return IntegratorResult(image=renderer.image(), aovs=terms, spp=renderer.samples_per_pixel,
                            interrupted=interrupted)
