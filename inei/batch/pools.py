"""Where items run: in this process, in a local process pool, or on a Dask distributed cluster.

Each pool has the same three operations: ``submit(function, argument)`` returns a future,
``wait(futures, timeout)`` returns those that are done, and ``close()``. A future's
``result()`` gives the value or raises what the function raised.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Optional

THREADS_VARIABLE = "NUMBA_NUM_THREADS"   # the kernels' thread count, read when a worker starts


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class InlinePool:
    """Runs each item at once, in this process (one worker: no start-up, and easy to debug)."""

    workers = 1

    def submit(self, function: Callable, argument) -> concurrent.futures.Future:
        future = concurrent.futures.Future()
        try:
            future.set_result(function(argument))
        except KeyboardInterrupt:
            raise
        except BaseException as error:  # the item failed; the driver retries or reports it
            future.set_exception(error)
        return future

    def wait(self, futures, timeout: Optional[float]) -> set:
        return {future for future in futures if future.done()}

    def close(self) -> None:
        pass


def _ignore_interrupts() -> None:
    """In a worker process: Ctrl-C is the driver's to handle (it stops handing out items)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalPool:
    """A pool of ``workers`` processes on this machine, the cores shared among them."""

    def __init__(self, workers: Optional[int] = None):
        cores = available_cores()
        self.workers = max(1, workers or cores)
        threads = max(1, cores // self.workers)
        # Spawned workers inherit the environment as it is when they start (see submit).
        self._environment = {THREADS_VARIABLE: str(threads)}
        self._executor = self._new_executor()

    def _new_executor(self):
        return concurrent.futures.ProcessPoolExecutor(
            self.workers, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_interrupts)

    def submit(self, function: Callable, argument):
        saved = {name: os.environ.get(name) for name in self._environment}
        os.environ.update(self._environment)
        try:
            try:
                return self._executor.submit(function, argument)
            except BrokenProcessPool:   # a worker died: its items fail (and are retried) on a fresh pool
                self._executor.shutdown(wait=False, cancel_futures=True)
                self._executor = self._new_executor()
                return self._executor.submit(function, argument)
        finally:
            for name, value in saved.items():
                if value is None:
                    os.environ.pop(name, None)
                else:
                    os.environ[name] = value

    def wait(self, futures, timeout: Optional[float]) -> set:
        done, _ = concurrent.futures.wait(futures, timeout, return_when=concurrent.futures.FIRST_COMPLETED)
        return done

    def close(self) -> None:
        self._executor.shutdown(wait=True, cancel_futures=True)


class DaskPool:
    """Items as tasks on a Dask distributed cluster: ``scheduler`` is its address, or give a ``client``."""

    def __init__(self, scheduler: Optional[str] = None, client=None):
        try:
            import distributed
        except ImportError:
            raise RuntimeError("a Dask scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
        self._distributed = distributed
        self._own_client = client is None
        self.client = client if client is not None else distributed.Client(scheduler)
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def submit(self, function: Callable, argument):
        # pure=False: a retried item runs again rather than returning the failed result
        return self.client.submit(function, argument, pure=False)

    def wait(self, futures, timeout: Optional[float]) -> set:
        try:
            done, _ = self._distributed.wait(list(futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except self._distributed.TimeoutError:  # pragma: no cover - older versions raise on a timeout
            return set()
        except TimeoutError:
            return set()
        return set(done)

    def close(self) -> None:
        if self._own_client:
            self.client.close()


def make_pool(workers: Optional[int] = None, scheduler: Optional[str] = None, client=None):
    """The pool a job runs on: Dask when given a scheduler or client, else ``workers`` local processes (1: this process)."""
    if scheduler is not None or client is not None:
        return DaskPool(scheduler, client)
    if workers == 1:
        return InlinePool()
    return LocalPool(workers)
