from .. import _numba_cache  # noqa: F401  (kernel cache stamps cover the whole package: before any @njit)
