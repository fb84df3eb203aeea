"""A small cached kernel for tests/test_compile_aside.py: compiled in one process, loaded in another."""
from numba import njit

from inei.inlined import inlined


@njit(cache=True)
def polynomial(x):
    """3x² + 2x + 1, in a loop so that it is not folded away."""
    total = 0.0
    for coefficient in (3.0, 2.0, 1.0):
        total = total * x + coefficient
    return total


@njit(cache=True)
def second(x):
    """Another kernel, compiled after :func:`polynomial` by the same side process."""
    return x * x - 1.0


@inlined()
def doubled_plus_one(x):
    """An ``@inlined`` helper, compiled aside while a kernel that calls it is typed."""
    return 2.0 * x + 1.0
