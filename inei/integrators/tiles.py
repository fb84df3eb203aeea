"""The one tile driver of the ray-tracing integrators: camera samples over tiles, in parallel.

Whitted, the path tracer and ambient occlusion each supply a tile worker: a compiled
function whose body is :func:`run_tile_worker` given their function

- ``trace(settings, scene, o, d, state, rays, scratch)`` → ``(L, terms)``: the radiance
  along one camera ray and a tuple of 3-tuple term buffers (the integrator's channel
  layout, named by its ``AOV_NAMES``),

and register it for their settings type (a NamedTuple) with :func:`register_integrator`,
together with ``new_scratch(settings, arrays)``, a Python function that allocates what the
trace needs per thread (a tuple of arrays; ``arrays`` the :class:`SceneArrays`):

    @njit(fastmath=FASTMATH, cache=True, nogil=True, _nrt=False)
    def _path_worker(worker, worker_count, next_tile, tiles, samples, tracer, triangles, surfaces,
                     materials, textures, lights, view, settings, out, scratch):
        run_tile_worker(trace_path, next_tile, tiles, samples, tracer, triangles, surfaces,
                        materials, textures, lights, view, settings, out, scratch)

    register_integrator(PathSettings, _path_worker, new_path_scratch)

:func:`run_tile_worker` is inlined into the worker by numba, so the trace is compiled
once, into the worker, with nothing in between for LLVM to optimise it again; the
workers' scratch space is allocated in Python, so that no allocation is compiled either.
:func:`render_tiles` runs the workers over a batch of tiles for
:class:`~.progressive.Progressive`, and :func:`render_progressive` is what each ``render_*``
function calls.
"""
from __future__ import annotations

import math
from collections import namedtuple
from typing import Callable, Optional

import numpy as np
from numba import njit

from ..compile_aside import compile_aside, needs_compiling
from ..errors import InputError
from ..geometry.bvh import TRAVERSAL_STACK_SIZE
from ..geometry.embree import QUERY_COUNT, new_ray_record
from ..sampling import SAMPLER_STATE, qmc_2d, seed_state
from ..unowned import unowned, unowned_fields
from ..vecmath import FASTMATH, add
from ..workers import run_workers, take_next
from .kernels import camera_ray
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
textures : HitTextures or None
    The materials' textures (:mod:`inei.integrators.hit_textures`); None without any.
"""

NO_STATISTICS = np.zeros((1, 1, 2))   # the pixel statistics of a render that does not want them (never written)
PIXEL_JITTER = np.int64(0)   # the sampler dimension of the pixel jitter (int64: no Literal[int] compile)
_WORKERS: dict = {}     # settings NamedTuple class → (tile worker, new_scratch, helpers to compile aside)


def register_integrator(settings_class, worker, new_scratch, helpers_to_compile_aside=None) -> None:
    """Make :func:`render_tiles` run ``worker`` (a tile worker, module docstring), each thread with
    its own ``new_scratch(settings, arrays)``, for settings of the NamedTuple type ``settings_class``.

    ``helpers_to_compile_aside(settings, arrays, scratch)``, if given, names some of the trace's
    helpers as ``(dispatcher, arguments)`` pairs with arguments of the types the trace calls
    them with; before the worker's first compile they are compiled by another process
    (:mod:`inei.compile_aside`) while this one compiles the rest of the worker.
    """
    _WORKERS[settings_class] = (worker, new_scratch, helpers_to_compile_aside)


def new_tile_scratch(term_channels: int) -> tuple:
    """A tile worker's own scratch: (random state, BVH stack, Embree ray words, floats, pixel terms)."""
    words, floats = new_ray_record.py_func()     # the compiled allocator's own code, run by numpy
    return (np.zeros(SAMPLER_STATE, np.uint64), np.empty(TRAVERSAL_STACK_SIZE, np.int32), words, floats,
            np.zeros(term_channels))


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _all_finite(L, terms):
    if not (math.isfinite(L[0]) and math.isfinite(L[1]) and math.isfinite(L[2])):
        return False
    for term in terms:
        if not (math.isfinite(term[0]) and math.isfinite(term[1]) and math.isfinite(term[2])):
            return False
    return True


@njit(fastmath=FASTMATH, cache=True, inline="always")
def run_tile_worker(trace, next_tile, tiles, samples, tracer, triangles, surfaces, materials, textures, lights, view,
                    settings, out, scratch):
    """The body of a tile worker of :func:`render_tiles`: it renders the next tile not yet taken until
    none is left, every sample of every pixel of the tile, with ``trace`` (module docstring).
    ``scratch`` is the thread's (tile scratch, the integrator's scratch)."""
    camera, width, height, epsilon = view[0], view[1], view[2], view[3]
    sample_start, sample_counts, seed = samples
    accumulator, terms, want_terms, statistics, want_statistics = out
    per_pixel_counts = sample_counts.shape[0] > 1
    # Views without reference counts for the hot loop (see inei.unowned)
    scene = SceneArrays(unowned_fields(tracer), unowned(triangles), unowned_fields(surfaces),
                        unowned_fields(materials), unowned_fields(lights), unowned(camera), epsilon,
                        unowned_fields(textures))
    tile_scratch, trace_scratch = scratch
    state, stack, words, floats = (unowned(tile_scratch[0]), unowned(tile_scratch[1]), unowned(tile_scratch[2]),
                                   unowned(tile_scratch[3]))
    pixel_terms = unowned(tile_scratch[4])
    tile = take_next(next_tile)
    while tile < tiles.shape[0]:
        x0, y0, x1, y1 = tiles[tile, 0], tiles[tile, 1], tiles[tile, 2], tiles[tile, 3]
        for y in range(y0, y1):
            for x in range(x0, x1):
                pixel = y * width + x
                total, square_sum = (0.0, 0.0, 0.0), 0.0
                pixel_terms[:] = 0.0
                sample_count = sample_counts[pixel] if per_pixel_counts else sample_counts[0]
                words[QUERY_COUNT] = 0
                for s in range(sample_start, sample_start + sample_count):
                    seed_state(state, seed, pixel, s)
                    jitter_x, jitter_y = qmc_2d(state, PIXEL_JITTER)
                    o, d = camera_ray(scene.camera, x, y, jitter_x, jitter_y, width, height)
                    L, sample_terms = trace(settings, scene, o, d, state, (stack, words, floats), trace_scratch)
                    if not _all_finite(L, sample_terms):
                        continue
                    total = add(total, L)
                    square_sum += L[0] * L[0] + L[1] * L[1] + L[2] * L[2]
                    if want_terms:
                        for j in range(len(sample_terms)):
                            for c in range(3):
                                pixel_terms[3 * j + c] += sample_terms[j][c]
                for c in range(3):
                    accumulator[y, x, c] += total[c]
                if want_statistics:
                    statistics[y, x, 0] += square_sum
                    statistics[y, x, 1] += words[QUERY_COUNT]
                if want_terms:
                    for c in range(terms.shape[2]):
                        terms[y, x, c] += pixel_terms[c]
        tile = take_next(next_tile)


def render_tiles(tiles, samples, tracer, triangles, surfaces, materials, textures, lights, view, settings,
                 out) -> None:
    """Add samples ``start`` … ``start + count − 1`` of every pixel of ``tiles`` into ``out``, tiles in parallel.

    ``samples`` is (start, count, seed): ``count`` is one number for every pixel, or an (H·W,)
    int64 array of each pixel's count (row-major). ``view`` is (camera, width, height, epsilon)
    and ``out`` (accumulator, terms, want_terms[, statistics]): with ``statistics``, an (H, W, 2)
    float64 array, each pixel's sum of |L|² over its samples and the number of ray queries they
    made are added to it too (what adaptive sampling reads). Worker threads (:mod:`inei.workers`) take the tiles
    one at a time, because their costs differ across the image; a ``prange`` would compile
    the whole path tracer a second time inside its parallel region.

    The workers compile with ``_nrt=False``, their trace inlined: numba otherwise increments
    and decrements the reference count of every array of a table each time the table is
    passed on (about 60 arrays in a scene), which made a path 3.5× slower. They allocate
    nothing (their scratch comes from :func:`new_tile_scratch` and the integrator's
    ``new_scratch``), and every array is kept alive by this call. A sample that fails
    numerically (a non-finite value anywhere) counts as black.
    """
    worker, new_scratch, helpers_to_compile_aside = _WORKERS[type(settings)]
    arrays = SceneArrays(tracer, triangles, surfaces, materials, lights, view[0], view[3], textures)
    start, count, seed = samples
    samples = (start, np.atleast_1d(np.asarray(count, np.int64)), seed)
    accumulator, terms, want_terms, *statistics = out
    out = (accumulator, terms, want_terms, statistics[0] if statistics else NO_STATISTICS, bool(statistics))
    term_channels = terms.shape[2]
    arguments = (np.zeros(1, np.int64), tiles, samples, tracer, triangles, surfaces, materials, textures, lights,
                 view, settings, out)
    scratch = lambda: (new_tile_scratch(term_channels), new_scratch(settings, arrays))  # noqa: E731
    if helpers_to_compile_aside is not None and not worker.overloads:   # this process's first render
        own = scratch()
        if needs_compiling(worker, (np.int64(0), 1, *arguments, own)):
            compile_aside(*helpers_to_compile_aside(settings, arrays, own))
    run_workers(worker, len(tiles), *arguments, scratch=scratch)


def scene_arrays(packed) -> SceneArrays:
    """The :class:`SceneArrays` of a :class:`~inei.integrators.packed.PackedScene`; ``textures`` is None
    when no material has a texture, so that the integrators compile no texture code for it."""
    textures = packed.textures if packed.textures.textured.any() else None
    return SceneArrays(packed.tracer, packed.triangles, packed.surfaces, packed.materials, packed.lights,
                       packed.camera, packed.scene_scale, textures)


def _adaptive_budget(spp: Optional[int], time_budget: Optional[float], first_sample: int) -> int:
    """The spp of an adaptive render, which shares out one whole sample budget."""
    if time_budget is not None:
        raise InputError(None, "sampling", "adaptive sampling shares out a number of samples (spp), not a time budget")
    if first_sample != 0:
        raise InputError(None, "sampling", "adaptive sampling renders a whole sample budget, not a range of samples")
    return spp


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

    def kernel(tiles, start, count, accumulator, terms, *statistics):
        render_tiles(tiles, (start, count, seed), arrays.tracer, arrays.triangles, arrays.surfaces, arrays.materials,
                     arrays.textures, arrays.lights, view, settings, (accumulator, terms, aovs, *statistics))

    renderer = Progressive(kernel, width, height, 3 * len(aov_names) if aovs else 0)
    if scene.settings.sampling == "adaptive":
        interrupted = renderer.run_adaptive(_adaptive_budget(spp, time_budget, first_sample), progress)
    else:
        interrupted = renderer.run(spp, time_budget, progress, first_sample)
    buffers = {name: renderer.term(3 * k, 3) for k, name in enumerate(aov_names)} if aovs else {}
    return IntegratorResult(image=renderer.image(), aovs=buffers, spp=renderer.samples_per_pixel,
                            interrupted=interrupted)
