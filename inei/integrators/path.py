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
   heuristic against BSDF sampling (w = 1 for delta lights). Skipped where it would only
   repeat BSDF sampling: on a Lambertian surface when every light is a uniform sky, whose
   samples are cosine-weighted about the normal just as the BSDF's are (the BSDF's sample
   then finds the sky with weight 1).
3. BSDF sampling (:func:`inei.materials.bsdf.sample_bsdf`) picks the next direction; throughput is
   multiplied by f_r cos θ_i / p.
4. Russian roulette from :data:`RR_DEPTH` bounces on: the path survives with probability
   q = min(max(throughput) η², 0.95) and is divided by q (Mitsuba 3's rule; η is the
   product of the relative indices of refraction crossed).

Textures (:mod:`inei.integrators.hit_textures`). At a hit on a textured material the BSDF
reads the material's row with its texels at the hit's UVs applied, and the shading normal
is normal-mapped; where the alpha texel is below the cutoff the surface is a cut-out, and
the path goes on along the same ray (so do shadow rays). A textured emitter is found by
BSDF sampling only (it is no mesh light).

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
from collections import namedtuple
from typing import Callable, Optional

import numpy as np
from numba import njit

from ..inlined import inlined
from ..materials.bsdf import (ABSORBED, DIELECTRIC_TRANSMISSION, eval_bsdf, has_smooth_component, lambert_alone,
                              sample_bsdf)
from ..lights.dispatch import (SHADOW_RAY_SHRINK, infinite_emission, light_count, mesh_pdf, sample_light,
                               shape_emission, shape_pdf)
from ..lights.kinds import UNIFORM_SKY
from ..sampling import next_float, power_heuristic, qmc_1d, qmc_2d, sample_henyey_greenstein
from ..vecmath import FASTMATH, add, dot, length, max3, mul, neg, row3, scale, sub, to_world, vec3
from .hit_textures import MAX_CUT_OUTS, new_material_row, shadow_blocked, textured_hit
from .kernels import flip_to, intersect_scene, offset_origin, surface_at
from .result import IntegratorResult
from .tiles import register_integrator, render_progressive, run_tile_worker

RR_DEPTH = 5                   # Russian roulette from this many bounces on (Mitsuba's rr_depth)
QMC_BOUNCES = 3                # bounces that draw Owen-scrambled Sobol' numbers, deeper ones PCG32
DIMENSIONS_PER_BOUNCE = 4      # light choice, light point (2D), component choice, direction (2D)
# Their slots, int64 rather than int: numba would compile the samplers once for each Literal[int]
LIGHT_CHOICE, LIGHT_POINT, COMPONENT_CHOICE, DIRECTION = (np.int64(slot) for slot in range(4))
RR_MAX_SURVIVAL = 0.95
AOV_NAMES = ("emission", "direct", "indirect", "diffuse", "specular", "albedo", "normal")
# What free flight in a medium ends with
SCATTERED, REACHED_BOUNDARY, PATH_ENDS = 0, 1, 2

PathSettings = namedtuple("PathSettings", ["max_depth", "background"])
PathSettings.__doc__ = """The path tracer's settings: ``max_depth`` path segments; ``background``, a (3,) RGB
array, seen by camera rays (and rays after only delta bounces) that escape a scene without lights at infinity.
(Fields are scalars or arrays: a tuple inside a NamedTuple cannot cross into a parallel region.)"""
ShadingPoint = namedtuple("ShadingPoint", ["p", "ng", "ns", "nf", "wo", "m"])
ShadingPoint.__doc__ = """The surface point a path scatters at: position, geometric normal, shading normal, shading
normal turned toward ω_o, ω_o (toward where the path came from) and the material row (of the table the BSDF reads
there: the scene's, or the textured row)."""
PathVertex = namedtuple("PathVertex", ["p", "n", "pdf", "alone"])
PathVertex.__doc__ = """The previous scattering vertex, for the MIS weight of emission found by BSDF sampling:
its point, normal, the density with which it sampled the ray, and whether that sample was alone (a delta
lobe, a medium's scattering, or a vertex without next-event estimation): then the weight is 1."""


@inlined(fastmath=FASTMATH)
def _uniform_1d(state, depth, slot):
    """The ``slot``-th uniform number of bounce ``depth``: quasi-random early, pseudo-random later."""
    if depth < QMC_BOUNCES:
        return qmc_1d(state, 1 + DIMENSIONS_PER_BOUNCE * depth + slot)
    return next_float(state)


@inlined(fastmath=FASTMATH)
def _uniform_2d(state, depth, slot):
    if depth < QMC_BOUNCES:
        return qmc_2d(state, 1 + DIMENSIONS_PER_BOUNCE * depth + slot)
    return next_float(state), next_float(state)


@inlined(fastmath=FASTMATH)
def _channel_weights(throughput):
    """Probabilities of the RGB channels for distance sampling: ∝ throughput (uniform if it is 0)."""
    total = throughput[0] + throughput[1] + throughput[2]
    if total <= 0.0:
        return (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)
    return (throughput[0] / total, throughput[1] / total, throughput[2] / total)


@inlined(fastmath=FASTMATH)
def _ratio(a, b):
    """Per-channel a / b (0 where b = 0)."""
    return (a[0] / b[0] if b[0] != 0.0 else 0.0, a[1] / b[1] if b[1] != 0.0 else 0.0,
            a[2] / b[2] if b[2] != 0.0 else 0.0)


@inlined(fastmath=FASTMATH)
def _record(c, bounces, share, emitted, direct, diffuse):
    """Sort a contribution ``c`` that scattered ``bounces`` times into the term sums."""
    if bounces == 0:
        return add(emitted, c), direct, diffuse
    diffuse = add(diffuse, mul(c, share))
    if bounces == 1:
        return emitted, add(direct, c), diffuse
    return emitted, direct, diffuse


@inlined(fastmath=FASTMATH)
def _russian_roulette(depth, throughput, eta_product, state):
    """(survives, throughput): from RR_DEPTH bounces on, survival with q = min(max(throughput) η², 0.95),
    survivors divided by q."""
    if depth < RR_DEPTH:
        return True, throughput
    q = min(max3(throughput) * eta_product * eta_product, RR_MAX_SURVIVAL)
    if next_float(state) >= q:
        return False, throughput
    return True, scale(throughput, 1.0 / q)


@inlined(fastmath=FASTMATH)
def _first_hit_albedo(mats, m):
    if mats.has_medium[m]:
        return _ratio(row3(mats.sigma_s, m), row3(mats.sigma_t, m))
    # K_diff + K_spec + K_mirror + K_trans
    total = add(add(add(row3(mats.diffuse, m), row3(mats.specular, m)), row3(mats.mirror, m)), row3(mats.transmission, m))
    return (min(total[0], 1.0), min(total[1], 1.0), min(total[2], 1.0))


@inlined(fastmath=FASTMATH)
def _add(sums, c, bounces, share):
    """(L, emitted, direct, diffuse) with contribution ``c``, which scattered ``bounces`` times, added."""
    L, emitted, direct, diffuse = sums
    emitted, direct, diffuse = _record(c, bounces, share, emitted, direct, diffuse)
    return add(L, c), emitted, direct, diffuse


@inlined(fastmath=FASTMATH)
def _free_flight(any_medium, mats, medium, o, d, t, throughput, depth, max_depth, state):
    """Through a medium to a scattering event or to the boundary at distance ``t``.

    A channel c is chosen with probability w_c ∝ throughput_c, then t ∼ σ_t,c exp(−σ_t,c t).
    Returns ``(event, o, d, throughput)``: SCATTERED (o, d the scattered ray), REACHED_BOUNDARY
    or PATH_ENDS (leaked out of the mesh numerically, or no segments left). ``any_medium`` is the
    table's flag: None (no medium in the scene, none of this compiled) ends the path.
    """
    if any_medium is None:
        return PATH_ENDS, o, d, throughput
    if t == np.inf:
        return PATH_ENDS, o, d, throughput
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
        throughput = scale(mul(throughput, mul(row3(mats.sigma_s, medium), transmittance)), 1.0 / pdf)
        if depth + 1 >= max_depth:
            return PATH_ENDS, o, d, throughput
        # Henyey–Greenstein phase function, sampled exactly (weight 1)
        o = add(o, scale(d, t_scatter))
        d = to_world(sample_henyey_greenstein(next_float(state), next_float(state), mats.anisotropy[medium]), d)
        return SCATTERED, o, d, throughput
    # Reached the boundary: throughput ⊗= T(d) / P(t > d), P = Σ_c w_c T_c(d)
    transmittance = (math.exp(-sigma_t[0] * t), math.exp(-sigma_t[1] * t), math.exp(-sigma_t[2] * t))
    return REACHED_BOUNDARY, o, d, scale(mul(throughput, transmittance), 1.0 / dot(weights, transmittance))


@inlined(fastmath=FASTMATH)
def _escaped(infinite, lights, d, throughput, previous, selection, specular_chain, background, depth, share, sums):
    """The lights at infinity (``infinite``: their rows, None without any) seen along the escaping
    ray ``d`` (MIS-weighted), or the background."""
    if infinite is None:
        if specular_chain:
            sums = _add(sums, mul(throughput, background), depth, share)
        return sums
    for e in infinite:
        Le, pdf_light = infinite_emission(lights, e, d, previous.n)
        sums = _found_emission(Le, selection * pdf_light, throughput, previous, depth, share, sums)
    return sums


@inlined(fastmath=FASTMATH)
def _found_shape_light(shapes, lights, e, x, d, throughput, previous, selection, depth, share, sums):
    """The emission of analytic light ``e`` that the path hit at ``x`` (``shapes``: None when the scene
    has no such light, and then this is never called)."""
    if shapes is None:
        return sums
    pdf_light = selection * shape_pdf(lights, e, previous.p, x, d)
    return _found_emission(shape_emission(lights, e, x, d), pdf_light, throughput, previous, depth, share, sums)


@inlined(fastmath=FASTMATH)
def _found_emission(Le, pdf_light, throughput, previous, depth, share, sums):
    """Emission ``Le`` that BSDF sampling found, MIS-weighted against light sampling's density ``pdf_light``."""
    w = 1.0 if previous.alone else power_heuristic(previous.pdf, pdf_light)
    return _add(sums, scale(mul(throughput, Le), w), depth, share)


@inlined()
def _sky_alone(lights):
    """Whether every light is a uniform sky (and there is one)."""
    for e in range(light_count(lights)):
        if lights.kind[e] != UNIFORM_SKY:
            return False
    return light_count(lights) > 0


@inlined(fastmath=FASTMATH)
def _next_event(scene, mats, here, throughput, share, depth, selection, state, rays):
    """Next-event estimation at ``here`` (a :data:`ShadingPoint` of material table ``mats``): one light
    chosen uniformly, one point on it, one shadow ray. Returns the MIS-weighted contribution and the
    diffuse lobe's share of it.
    """
    lights = scene.lights
    light_total = light_count(lights)
    zero = (0.0, 0.0, 0.0)
    e = min(int(_uniform_1d(state, depth, LIGHT_CHOICE) * light_total), light_total - 1)
    u1, u2 = _uniform_2d(state, depth, LIGHT_POINT)
    wi, distance, Li, pdf_light, delta_light = sample_light(lights, scene.triangles,
                                                            scene.surfaces.geometric_normals, e, here.p, here.nf,
                                                            u1, u2)
    if pdf_light <= 0.0 or max3(Li) <= 0.0:
        return zero, share
    f, f_diffuse, pdf_bsdf = eval_bsdf(mats, here.m, here.ns, here.ng, here.wo, wi)
    if max3(f) <= 0.0:
        return zero, share
    # Aim from the offset origin at the sampled light point itself
    origin = offset_origin(here.p, here.ng, wi, scene.epsilon)
    shadow_direction, t_max = wi, np.inf
    if distance < np.inf:
        to_light_point = sub(add(here.p, scale(wi, distance)), origin)
        span = length(to_light_point)
        shadow_direction = scale(to_light_point, 1.0 / span)
        t_max = span * (1.0 - SHADOW_RAY_SHRINK)
    if shadow_blocked(scene.textures, scene, origin, shadow_direction, t_max, rays[0], rays[1], rays[2]):
        return zero, share
    pdf_choice = selection * pdf_light
    w = 1.0 if delta_light else power_heuristic(pdf_choice, pdf_bsdf)
    c = scale(mul(mul(throughput, f), Li), abs(dot(here.nf, wi)) * w / pdf_choice)
    return c, (_ratio(f_diffuse, f) if depth == 0 else share)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def trace_path(settings, scene, o, d, state, rays, scratch):
    """Radiance arriving at ``o`` from −``d`` along one sampled path, and the term buffers:
    ``(L, (emission, direct, indirect, diffuse, specular, albedo, normal))``.

    ``scene`` is the SceneArrays, ``state`` the random stream, ``rays`` the ray-query scratch
    and ``scratch`` the thread's :func:`new_path_scratch`.
    """
    textured_row = scratch[0]
    zero, one = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)
    textures, cut_outs = scene.textures, 0   # cut_outs: surfaces passed through on this segment
    sums, albedo, normal = (zero, zero, zero, zero), zero, zero     # sums: L, emitted, direct, diffuse
    mats, lights, surfaces, max_depth = scene.materials, scene.lights, scene.surfaces, settings.max_depth
    throughput, share, eta_product = one, one, 1.0   # share: the diffuse lobe's part after the first vertex
    previous = PathVertex(o, (0.0, 0.0, 1.0), 0.0, True)   # a camera ray: emission it finds has MIS weight 1
    # Typed, not literal: numba would compile every callee once more for Literal[int](0)
    specular_chain, medium, depth = bool(True), np.int64(-1), np.int64(0)
    selection = 1.0 / light_count(lights) if light_count(lights) > 0 else 0.0
    sky_alone = _sky_alone(lights)   # then NEE on a Lambertian surface would repeat its BSDF sample
    while depth < max_depth:
        t, tri, u, v, shape = intersect_scene(scene.tracer, lights, o, d, np.inf, rays[0], rays[1], rays[2])

        # Inside a medium: free flight to a scattering event or to the boundary
        if medium >= 0:
            event, o, d, throughput = _free_flight(mats.any_medium, mats, medium, o, d, t, throughput, depth,
                                                   max_depth, state)
            if event == PATH_ENDS:
                break
            if event == SCATTERED:
                previous = PathVertex(previous.p, previous.n, previous.pdf, True)
                depth += 1
                survives, throughput = _russian_roulette(depth, throughput, eta_product, state)
                if not survives:
                    break
                continue

        # Escaped: the lights at infinity, or the background
        if t == np.inf:
            sums = _escaped(lights.infinite, lights, d, throughput, previous, selection, specular_chain,
                            vec3(settings.background), depth, share, sums)
            break

        # An analytic area light: its emission, then the path ends (it does not reflect)
        if shape >= 0:
            sums = _found_shape_light(lights.shapes, lights, shape, add(o, scale(d, t)), d, throughput, previous,
                                      selection, depth, share, sums)
            break

        p, ng, ns = surface_at(scene.triangles, surfaces.geometric_normals, surfaces.normals, tri, u, v)
        m, wo = surfaces.material[tri], neg(d)

        # Textures: a cut-out lets the ray through; otherwise the BSDF reads the textured row
        cut_out, shading, row, ns = textured_hit(textures, mats, m, surfaces, tri, u, v, ns, textured_row)
        if cut_out:
            cut_outs += 1
            if cut_outs > MAX_CUT_OUTS:
                break
            o = offset_origin(p, ng, d, scene.epsilon)
            continue
        cut_outs = 0
        nf = flip_to(ns, wo)
        if depth == 0:
            albedo, normal = _first_hit_albedo(shading, row), nf

        # Emission of a front-facing emissive triangle (a textured one is no mesh light: found here only)
        e_tri = surfaces.light[tri]
        Le = row3(shading.emission, row)
        if dot(d, ng) < 0.0 and (e_tri >= 0 or max3(Le) > 0.0):
            pdf_light = selection * mesh_pdf(lights, e_tri, previous.p, p, d, ng) if e_tri >= 0 else 0.0
            sums = _found_emission(Le, pdf_light, throughput, previous, depth, share, sums)
        if depth + 1 >= max_depth:
            break

        # Next-event estimation: one light, one shadow ray (not where it would repeat the BSDF's sample)
        repeats_bsdf = sky_alone and lambert_alone(shading, row)
        nee = selection > 0.0 and has_smooth_component(shading, row) and not repeats_bsdf
        if nee:
            here = ShadingPoint(p, ng, ns, nf, wo, row)
            c, nee_share = _next_event(scene, shading, here, throughput, share, depth, selection, state, rays)
            sums = _add(sums, c, depth + 1, nee_share)

        # BSDF sampling: the next direction
        uc, (u1, u2) = _uniform_1d(state, depth, COMPONENT_CHOICE), _uniform_2d(state, depth, DIRECTION)
        wi, weight, weight_diffuse, pdf, delta, kind, eta = sample_bsdf(shading, row, ns, ng, wo, uc, u1, u2)
        if kind == ABSORBED or max3(weight) <= 0.0:
            break
        share = _ratio(weight_diffuse, weight) if depth == 0 else share
        throughput = mul(throughput, weight)
        if kind == DIELECTRIC_TRANSMISSION and mats.has_medium[m]:
            medium = m if dot(wi, ng) < 0.0 else -1
        specular_chain = specular_chain and delta
        eta_product *= eta
        previous = PathVertex(p, nf, pdf, delta or not nee)
        o, d = offset_origin(p, ng, wi, scene.epsilon), wi
        depth += 1

        # Russian roulette
        survives, throughput = _russian_roulette(depth, throughput, eta_product, state)
        if not survives:
            break
    L, emitted, direct, diffuse = sums
    indirect, specular = sub(sub(L, emitted), direct), sub(sub(L, emitted), diffuse)
    return L, (emitted, direct, indirect, diffuse, specular, albedo, normal)


def new_path_scratch(settings, arrays) -> tuple:
    """What :func:`trace_path` needs per thread: the one-row material table of textured hits."""
    return (new_material_row(arrays.materials),)


@njit(fastmath=FASTMATH, cache=True, nogil=True, _nrt=False)
def _path_worker(worker, worker_count, next_tile, tiles, samples, tracer, triangles, surfaces, materials, textures,
                 lights, view, settings, out, scratch):
    """A tile worker of the path tracer (:mod:`inei.integrators.tiles`)."""
    run_tile_worker(trace_path, next_tile, tiles, samples, tracer, triangles, surfaces, materials, textures, lights,
                    view, settings, out, scratch)


def helpers_to_compile_aside(settings, arrays, scratch) -> list:
    """The trace's next-event estimation and BSDF sampling, each with arguments of the types the
    trace gives them (:func:`register_integrator`): about a third of the path tracer's compile time."""
    (state, stack, words, floats, _), _ = scratch
    materials = arrays.materials
    # textured_hit's material row: the hit's int32 id, or with textures also 0 (its one-row table)
    row = np.int32(0) if arrays.textures is None else np.int64(0)
    vector, geometric_normal = (0.0, 0.0, 1.0), (np.float32(0.0), np.float32(0.0), np.float32(1.0))
    here = ShadingPoint(vector, geometric_normal, vector, vector, vector, row)
    return [(_next_event, (arrays, materials, here, vector, vector, np.int64(0), 1.0, state, (stack, words, floats))),
            (sample_bsdf, (materials, row, vector, geometric_normal, vector, 0.5, 0.5, 0.5))]


register_integrator(PathSettings, _path_worker, new_path_scratch, helpers_to_compile_aside)


def path_settings(settings) -> PathSettings:
    """The :data:`PathSettings` of a scene's render settings."""
    return PathSettings(int(settings.max_depth), np.asarray(settings.background, np.float64))


def render_path(scene, *, spp: Optional[int] = None, time_budget: Optional[float] = None,
                seed: Optional[int] = None, progress: Optional[Callable[[int, Optional[int]], None]] = None,
                aovs: bool = False, first_sample: int = 0) -> IntegratorResult:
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
    first_sample : int
        Index of the first sample of every pixel: samples ``first_sample`` …
        ``first_sample + spp − 1`` are taken, so renders of disjoint ranges merge into one
        (:mod:`inei.batch.split`).

    Returns
    -------
    IntegratorResult
        ``image`` (H, W, 3) float32 radiance; ``interrupted`` after Ctrl-C.
    """
    return render_progressive(scene, path_settings(scene.settings), AOV_NAMES, spp=spp, time_budget=time_budget,
                              seed=seed, progress=progress, aovs=aovs, first_sample=first_sample)
