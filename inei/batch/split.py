"""One path trace split across a Dask cluster by sample ranges, merged into the image one process would render.

Every sample of a progressive integrator draws its random numbers from its own stream
(seed, pixel, sample index), so samples ``a … b − 1`` of a pixel are the same wherever they
are taken. The driver cuts 0 … spp − 1 into ranges; a worker renders its range with
:func:`inei.render` (``first_sample=a, spp=b − a``) and returns the sums, count × mean. The
merged image is Σ sums / spp: the single-process render up to float rounding (the part
means are float32, so a pixel may differ in its last bits).
"""
from __future__ import annotations

import time
from typing import Optional

import numpy as np

from .. import api
from ..errors import InputError
from ..result import RenderResult

RANGES_PER_WORKER = 2       # a little slack for workers of different speeds
PROGRESSIVE = ("path", "whitted", "ao")


def sample_ranges(spp: int, parts: int) -> list[tuple[int, int]]:
    """(first sample, count) of ``parts`` ranges covering 0 … spp − 1, as even as can be (empty ones left out)."""
    parts = max(1, min(parts, spp))
    bounds = [spp * k // parts for k in range(parts + 1)]
    return [(a, b - a) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def render_range(scene, first_sample: int, count: int, aovs: bool) -> tuple:
    """On a worker: (count × image as float64, {name: count × buffer}, seconds) of samples first … first + count − 1."""
    from .items import warm_kernels

    warm_kernels(scene, aovs=aovs)
    result = api.render(scene, spp=count, first_sample=first_sample, aovs=aovs)
    if result.interrupted:
        raise RuntimeError(f"samples {first_sample}…{first_sample + count - 1}: interrupted")
    sums = {name: np.asarray(buffer, np.float64) * count for name, buffer in result.aovs.items()}
    return np.asarray(result.image, np.float64) * count, sums, result.seconds


def merge_ranges(parts: list[tuple], spp: int) -> tuple[np.ndarray, dict]:
    """Σ sums / spp: the mean image and term buffers of every range together, float32."""
    image = np.sum([part[0] for part in parts], axis=0) / spp
    names = parts[0][1].keys()
    buffers = {name: (np.sum([part[1][name] for part in parts], axis=0) / spp).astype(np.float32) for name in names}
    return image.astype(np.float32), buffers


def render_split(scene, *, scheduler: Optional[str] = None, client=None, spp: Optional[int] = None,
                 parts: Optional[int] = None, aovs: bool = False, **overrides) -> RenderResult:
    """Render a path trace (or whitted, ao) as sample ranges on a Dask cluster and merge them.

    Parameters
    ----------
    scene : Scene or path
        The scene; it is sent to every worker once.
    scheduler : str, optional
        The Dask scheduler's address, ``tcp://HOST:PORT``; or give a ``distributed.Client``.
    spp : int, optional
        Samples per pixel in all (default: the scene's).
    parts : int, optional
        How many ranges (default: :data:`RANGES_PER_WORKER` per worker).
    aovs : bool
        Also merge the term buffers.
    **overrides
        Render settings, as for :func:`inei.render`.

    Returns
    -------
    RenderResult
        Equal to ``inei.render(scene, spp=spp, ...)`` to float rounding.
    """
    from .pools import DaskPool

    if not isinstance(scene, api.Scene):
        scene = api.load_scene(scene)
    scene = api.apply_overrides(scene, spp=spp, **overrides)
    settings = scene.settings
    if settings.integrator not in PROGRESSIVE:
        raise InputError(scene.path, "integrator", f"a split render needs one of {', '.join(PROGRESSIVE)}, "
                         f"not {settings.integrator}")
    if settings.sampling == "adaptive":
        raise InputError(scene.path, "sampling", "a split render takes sample ranges, which adaptive sampling "
                         "cannot share out: use sampling = \"uniform\"")
    started = time.perf_counter()
    pool = DaskPool(scheduler, client)
    try:
        ranges = sample_ranges(settings.spp, parts or RANGES_PER_WORKER * pool.workers)
        shared = pool.client.scatter(scene, broadcast=True)
        futures = [pool.client.submit(render_range, shared, first, count, aovs, pure=False) for first, count in ranges]
        results = pool.client.gather(futures)
    finally:
        pool.close()
    image, buffers = merge_ranges(results, settings.spp)
    return RenderResult(image=image, aovs=buffers, encoding=settings.png_encoding, spp=settings.spp,
                        seconds=time.perf_counter() - started)
