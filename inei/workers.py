"""Running a compiled kernel's workers in parallel, on threads.

A worker is an ``@njit(nogil=True)`` function whose first two arguments are its index w and
the worker count W; it does every W-th piece of the work from w. Called from Python
threads, such workers run in parallel, because they release the GIL. This replaces a
``prange`` over the workers, which costs compile time: numba compiles a parallel region's
callee again inside it, so a kernel called from a ``prange`` loop is optimised twice (a third
of the compile time of a first local render went there). Each worker's share is fixed, so
this suits pieces of about equal cost (the shading kernels' blocks of points). Where pieces
differ (the path tracer's tiles), the workers take them one at a time instead, each the next
of a shared counter (:func:`take_next`).
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Optional

import numpy as np
from numba import get_num_threads, njit, types
from numba.extending import intrinsic

from .compile_aside import finish_side_compile

_pools: dict[int, ThreadPoolExecutor] = {}     # by the number of extra threads


def worker_count(pieces: int) -> int:
    """How many workers share ``pieces`` pieces of work: numba's thread count, at most one per piece."""
    return max(1, min(get_num_threads(), pieces))


def run_workers(worker: Callable, pieces: int, *arguments,
                scratch: Optional[Callable[[], tuple]] = None) -> None:
    """Call ``worker(w, W, *arguments)`` for w = 0 … W − 1 at once (W = :func:`worker_count`).

    With ``scratch``, each worker gets ``scratch()`` as one more, last argument: its own
    scratch space, allocated here so that the compiled worker allocates nothing.
    Worker 0 runs on the calling thread (so that a first call compiles there), the others
    on a pool of threads kept for the next call; a worker being compiled by another process
    (:mod:`inei.compile_aside`) is waited for first, and then loaded from the cache. An exception in any worker is raised here
    once all of them have finished.
    """
    finish_side_compile(worker)
    count = worker_count(pieces)
    if count > 1 and count - 1 not in _pools:
        _pools[count - 1] = ThreadPoolExecutor(count - 1, thread_name_prefix="inei-worker")
    own = [(scratch(),) if scratch is not None else () for _ in range(count)]
    others = [_pools[count - 1].submit(worker, np.int64(w), count, *arguments, *own[w]) for w in range(1, count)]
    try:
        worker(np.int64(0), count, *arguments, *own[0])
    finally:
        for future in others:
            future.result()


@njit(cache=True, inline="always")
def share(worker, worker_count, count):
    """(start, stop): worker ``worker``'s contiguous share of ``count`` pieces of equal cost."""
    return worker * count // worker_count, (worker + 1) * count // worker_count


@intrinsic
def take_next(typingctx, counter):
    """The next piece of work for this worker: ``counter[0]``, incremented atomically, so that
    workers sharing the (1,) int64 ``counter`` each get a different piece."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64):
        return None

    def codegen(context, builder, signature, arguments):
        data = context.make_array(signature.args[0])(context, builder, value=arguments[0]).data
        return builder.atomic_rmw("add", data, context.get_constant(types.int64, 1), "monotonic")
    return types.int64(counter), codegen
