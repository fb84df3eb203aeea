"""The one tile driver of the ray-tracing integrators: camera samples over tiles, in parallel.

Whitted, the path tracer and ambient occlusion each supply only two things, registered for
their settings type (a NamedTuple) by :func:`register_integrator`:

- ``sample(settings, scene, o, d, state, rays, scratch)`` → ``(L, terms)``: the radiance
  along one camera ray and a tuple of 3-tuple term buffers (the integrator's channel
  layout, named by its ``AOV_NAMES``);
- ``new_scratch(settings)``: what its trace needs per thread (a tuple of arrays).

:func:`render_tiles` runs them over a batch of tiles for :class:`~.progressive.Progressive`,
and :func:`render_progressive` is what each ``render_*`` function calls.
"""
from __future__ import annotations

import math
from collections import namedtuple
from typing import Callable, Optional

import numpy as np
from numba import njit, types
from numba.extending import overload

from ..sampling import qmc_2d, seed_state
from ..unowned import keep_alive, unowned, unowned_fields
from ..vecmath import FASTMATH, add
from ..workers import run_workers, take_next
from .kernels import camera_ray, new_tile_scratch, unowned_scratch
from .packed import pack_scene
from .progressive import Progressive, resolve_budget
from .result import IntegratorResult

SceneArrays = namedtuple("SceneArrays", ["tracer", "triangles", "surfaces", "materials", "lights", "camera",
                                         "epsilon", "textures"], defaults=(None,))
SceneArrays.__doc__ = """A packed scene as the compiled integrators read it.

tracer : EmbreeTracer or BVHTracer
    Answers triangle queries (:mod:`inei.integrators.kernels`).
triangles : (T, 3, 3) float
    v0, e1, e2 of each triangle, in the tracer's order.
surfaces : SurfaceArrays
    Per triangle: material row, mesh light, corner and geometric normals.
materials : MaterialTable
lights : LightTable
camera : (12,) float64
    :func:`inei.integrators.packed.camera_array`.
epsilon : float
    How far ray origins leave surfaces.
textures : HitTextures
    The materials' textures (:mod:`inei.integrators.hit_textures`).
"""


def trace_sample(settings, scene, o, d, state, rays, scratch):
    """``(L, terms)`` along one camera ray; each integrator overloads it for its settings type."""


def new_sample_scratch(settings):
    """Per-thread scratch of an integrator's trace; each integrator overloads it for its settings type."""


def register_integrator(settings_class, sample, new_scratch) -> None:
    """Make :func:`render_tiles` call ``sample`` and ``new_scratch`` (plain functions that numba
    compiles inline) for settings of the NamedTuple type ``settings_class``."""

    def of_this_integrator(settings) -> bool:
        return isinstance(settings, types.BaseNamedTuple) and settings.instance_class is settings_class

    @overload(trace_sample, inline="always")
    def _trace_sample(settings, scene, o, d, state, rays, scratch):
        return sample if of_this_integrator(settings) else None

    @overload(new_sample_scratch, inline="always")
    def _new_sample_scratch(settings):
        return new_scratch if of_this_integrator(settings) else None


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _all_finite(L, terms):
    if not (math.isfinite(L[0]) and math.isfinite(L[1]) and math.isfinite(L[2])):
        return False
    for term in terms:
        if not (math.isfinite(term[0]) and math.isfinite(term[1]) and math.isfinite(term[2])):
            return False
    return True


@njit(fastmath=FASTMATH, cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _render_tile(tile, samples, scene, settings, size, out):
    """Every sample of every pixel of one ``tile`` (x0, y0, x1, y1) into ``out``, on one thread.

    ``size`` is (width, height).
    """
    sample_start, sample_count, seed = samples
    width, height = size
    accumulator, terms, want_terms = out
    scratch = new_tile_scratch()
    state, stack, words, floats = unowned_scratch(scratch)
    sample_scratch = new_sample_scratch(settings)
    pixel_terms = np.zeros(terms.shape[2])
    for y in range(tile[1], tile[3]):
        for x in range(tile[0], tile[2]):
            pixel = y * width + x
            total = (0.0, 0.0, 0.0)
            pixel_terms[:] = 0.0
            for s in range(sample_start, sample_start + sample_count):
                seed_state(state, seed, pixel, s)
                jitter_x, jitter_y = qmc_2d(state, 0)
                o, d = camera_ray(scene.camera, x, y, jitter_x, jitter_y, width, height)
                L, sample_terms = trace_sample(settings, scene, o, d, state, (stack, words, floats), sample_scratch)
                if not _all_finite(L, sample_terms):
                    continue
                total = add(total, L)
                if want_terms:
                    for j in range(len(sample_terms)):
                        for c in range(3):
                            pixel_terms[3 * j + c] += sample_terms[j][c]
            for c in range(3):
                accumulator[y, x, c] += total[c]
            if want_terms:
                for c in range(terms.shape[2]):
                    terms[y, x, c] += pixel_terms[c]
    keep_alive(scratch, sample_scratch)


@njit(fastmath=FASTMATH, cache=True, nogil=True)
def _render_tiles_worker(worker, worker_count, next_tile, tiles, samples, tracer, triangles, surfaces, materials,
                         textures, lights, view, settings, out):
    """One worker of :func:`render_tiles`: it renders the next tile not yet taken until none is left."""
    camera, width, height, epsilon = view[0], view[1], view[2], view[3]
    # Views without reference counts for the hot loop (see inei.unowned)
    scene = SceneArrays(unowned_fields(tracer), unowned(triangles), unowned_fields(surfaces),
                        unowned_fields(materials), unowned_fields(lights), unowned(camera), epsilon,
                        unowned_fields(textures))
    tile = take_next(next_tile)
    while tile < tiles.shape[0]:
        _render_tile(tiles[tile], samples, scene, settings, (width, height), out)
        tile = take_next(next_tile)


def render_tiles(tiles, samples, tracer, triangles, surfaces, materials, textures, lights, view, settings,
                 out) -> None:
    """Add samples ``start`` … ``start + count − 1`` of every pixel of ``tiles`` into ``out``, tiles in parallel.

    ``samples`` is (start, count, seed), ``view`` (camera, width, height, epsilon) and ``out``
    (accumulator, terms, want_terms). Worker threads (:mod:`inei.workers`) take the tiles
    one at a time, because their costs differ across the image; a ``prange`` would compile
    the whole path tracer a second time inside its parallel region.

    The trace functions compile with ``_nrt=False``: numba otherwise increments and
    decrements the reference count of every array of a table each time the table is passed
    on (about 60 arrays in a scene), which made a path 3.5× slower; they allocate nothing,
    and the arrays are kept alive by the caller. A sample that fails
    numerically (a non-finite value anywhere) counts as black.
    """
    run_workers(_render_tiles_worker, len(tiles), np.zeros(1, np.int64), tiles, samples, tracer, triangles,
                surfaces, materials, textures, lights, view, settings, out)


def scene_arrays(packed) -> SceneArrays:
    """The :class:`SceneArrays` of a :class:`~inei.integrators.packed.PackedScene`."""
    return SceneArrays(packed.tracer, packed.triangles, packed.surfaces, packed.materials, packed.lights,
                       packed.camera, packed.scene_scale, packed.textures)


def render_progressive(scene, settings, aov_names, *, spp: Optional[int] = None,
                       time_budget: Optional[float] = None, seed: Optional[int] = None,
                       progress: Optional[Callable[[int, Optional[int]], None]] = None,
                       aovs: bool = False, first_sample: int = 0) -> IntegratorResult:
    """Render ``scene`` progressively with the integrator whose settings NamedTuple is ``settings``.

    ``aov_names`` name the integrator's 3-channel term buffers, in the order of its ``terms``.
    The other arguments are those of :func:`inei.integrators.path.render_path`.
    """
    spp, time_budget = resolve_budget(scene.settings.spp, spp, time_budget)
    seed = scene.settings.seed if seed is None else int(seed)
    arrays = scene_arrays(pack_scene(scene))
    width, height = scene.camera.width, scene.camera.height
    view = (arrays.camera, width, height, arrays.epsilon)

    def kernel(tiles, start, count, accumulator, terms):
        render_tiles(tiles, (start, count, seed), arrays.tracer, arrays.triangles, arrays.surfaces, arrays.materials,
                     arrays.textures, arrays.lights, view, settings, (accumulator, terms, aovs))

    renderer = Progressive(kernel, width, height, 3 * len(aov_names) if aovs else 0)
    interrupted = renderer.run(spp, time_budget, progress, first_sample)
    buffers = {name: renderer.term(3 * k, 3) for k, name in enumerate(aov_names)} if aovs else {}
    return IntegratorResult(image=renderer.image(), aovs=buffers, spp=renderer.samples_per_pixel,
                            interrupted=interrupted)
