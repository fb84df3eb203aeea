"""``@inlined``: the compiled helpers that LLVM inlines into the kernels calling them.

A helper is compiled once per signature and cached; the kernels that call it get its code
inlined by LLVM (``forceinline``). Numba's own inlining (``inline="always"``) would copy
and type the helper again at every call site, which made a first path-traced render
compile for a minute and more.

Helpers carry no CPython wrapper: unboxing the tables they take (a light table is some
thirty arrays) costs more to compile than most helpers do, and compiled callers never use
it. A helper can still be called from Python, in a test or at the prompt: the first such
call compiles a callable copy of it (not cached), so the call is slower the first time
but never unsafe.

    @inlined(fastmath=FASTMATH)
    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
"""
from __future__ import annotations

from numba import njit
from numba.core.registry import CPUDispatcher

from . import _numba_cache  # noqa: F401  (cache stamps cover the whole package: import before any @njit)
from .compile_aside import finish_side_compile

_HELPER_OPTIONS = dict(forceinline=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)


class InlinedDispatcher(CPUDispatcher):
    """A dispatcher compiled without CPython wrapper; a call from Python runs a callable copy.

    Before it compiles, it waits for another process that may be compiling it into the cache
    (:mod:`inei.compile_aside`), so that the kernel being typed here loads it instead.
    """

    def compile(self, sig):
        finish_side_compile(self)
        return super().compile(sig)

    def __call__(self, *args, **kwargs):
        copy = self.__dict__.get("_callable_copy")
        if copy is None:
            options = {key: value for key, value in self.targetoptions.items() if key not in _HELPER_OPTIONS}
            copy = self.__dict__["_callable_copy"] = njit(**options)(self.py_func)
        return copy(*args, **kwargs)


def inlined(**options):
    """Decorate a helper for compiled code: cached, inlined by LLVM into its callers, no CPython
    wrapper (a call from Python compiles a callable copy). ``options`` are numba's (``fastmath``…)."""
    targetoptions = dict(options, **_HELPER_OPTIONS)

    def decorate(function):
        dispatcher = InlinedDispatcher(py_func=function, locals={}, targetoptions=targetoptions)
        dispatcher.enable_caching()
        return dispatcher
    return decorate
