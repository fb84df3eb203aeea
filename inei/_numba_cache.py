"""Numba's on-disk cache, invalidated by any change to inei's sources.

Numba caches a compiled function under a stamp of *its own* source file, yet the machine
code it stores also holds every function it called and inlined from other files. After
editing :mod:`inei.materials.bsdf`, the cached path-tracer kernel in :mod:`inei.integrators.path`
would still run the old BSDF. This module registers a cache locator (first in numba's
list) for functions defined inside the ``inei`` package whose stamp is a digest of all of
the package's ``.py`` files, so any edit anywhere recompiles every inei kernel once.

Importing this module is enough; it must happen before the first ``@njit(cache=True)``
of the package is decorated (inei/__init__.py and inei/geometry/bvh.py import it).

:func:`watching_compiles` tells a caller (the CLI's progress display) when numba compiles,
that is when a kernel was not found in the cache.
"""
from __future__ import annotations

import hashlib
import os
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterator

from numba.core import caching, event

PACKAGE_ROOT = Path(__file__).resolve().parent


@lru_cache(maxsize=1)
def package_digest() -> str:
    """SHA-256 of the package's numba modules (paths and contents), computed once per process.

    A numba module is a .py file that mentions ``numba``; editing the CLI or the docs
    therefore keeps the compiled kernels.
    """
    digest = hashlib.sha256()
    for path in sorted(PACKAGE_ROOT.rglob("*.py")):
        source = path.read_bytes()
        if b"numba" in source:
            digest.update(str(path.relative_to(PACKAGE_ROOT)).encode())
            digest.update(source)
    return digest.hexdigest()


DIGEST_LENGTH = 12   # hex digits of the package digest in a cache file's name


@lru_cache(maxsize=1)
def remove_stale_cache_files() -> None:
    """Delete cache files of other package versions (once per process): they are never read again."""
    current = f"-{package_digest()[:DIGEST_LENGTH]}."
    for folder in PACKAGE_ROOT.rglob("__pycache__"):
        for path in folder.glob("*.nb[ic]"):
            if current not in path.name:
                try:
                    path.unlink()
                except OSError:
                    pass     # another process removed it first, or a read-only install


class PackageStampedLocator(caching.InTreeCacheLocator):
    """numba's in-tree ``__pycache__`` locator, with the whole package's digest as the stamp.

    The digest is also part of every cache file's name: numba unpickles an index before it
    compares stamps, and an index written by another version may name classes that no
    longer exist.
    """

    def get_source_stamp(self):
        return (super().get_source_stamp(), package_digest())

    def get_disambiguator(self):
        remove_stale_cache_files()
        return f"{super().get_disambiguator()}-{package_digest()[:DIGEST_LENGTH]}"

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            inside = Path(py_file).resolve().is_relative_to(PACKAGE_ROOT)
        except (OSError, ValueError):
            inside = False
        if not inside or os.environ.get("NUMBA_CACHE_DIR"):
            return None      # not ours, or the user chose a cache folder: numba's own locators
        return super().from_function(py_func, py_file)


class CompileWatch(event.Listener):
    """A listener of numba's ``numba:compile`` event, which fires on a cache miss only.

    ``started()`` is called when the outermost compile begins and ``finished(seconds)``
    when it ends (a kernel's callees compile inside it and are not reported apart).
    """

    def __init__(self, started: Callable[[], None], finished: Callable[[float], None]):
        self.started, self.finished = started, finished
        self.depth, self.began = 0, 0.0

    def on_start(self, event):
        self.depth += 1
        if self.depth == 1:
            self.began = time.perf_counter()
            self.started()

    def on_end(self, event):
        self.depth -= 1
        if self.depth == 0:
            self.finished(time.perf_counter() - self.began)


@contextmanager
def watching_compiles(started: Callable[[], None], finished: Callable[[float], None]) -> Iterator[CompileWatch]:
    """Within the block, call ``started()`` and ``finished(seconds)`` around each numba compile."""
    with event.install_listener("numba:compile", CompileWatch(started, finished)) as watch:
        yield watch


def install() -> None:
    """Put :class:`PackageStampedLocator` first in numba's locator list (idempotent)."""
    locators = caching.CacheImpl._locator_classes
    if PackageStampedLocator not in locators:
        locators.insert(0, PackageStampedLocator)


install()
