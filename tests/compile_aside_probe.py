"""A small cached kernel for tests/test_compile_aside.py: compiled in one process, loaded in another."""
from numba import njit


@njit(cache=True)
def polynomial(x):
    """3x² + 2x + 1, in a loop so that it is not folded away."""
    total = 0.0
    for coefficient in (3.0, 2.0, 1.0):
        total = total * x + coefficient
    return total
