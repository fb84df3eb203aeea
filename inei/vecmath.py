"""Vector maths: 3-tuples for compiled code, and the coercion of Python values to them.

Compiled code keeps vectors and RGB colours as 3-tuples of floats ``(x, y, z)`` so that
they stay in registers; ``⊗`` (:func:`mul`) is the per-channel product. Every numba
module of inei compiles with :data:`FASTMATH` and imports its vector helpers from here.
:func:`as_rgb` and :func:`as_vector` turn what a user passes (a scalar, a list, an array)
into checked float triples at the Python boundary; a bad value raises
:class:`~inei.errors.InputError` naming the parameter (the file is named by whoever read it).

Small helpers here and in the kernels are :func:`~inei.inlined.inlined`: compiled once each,
inlined by LLVM into their callers, with no CPython wrapper to compile.
"""
from __future__ import annotations

import math

import numpy as np

from . import _numba_cache  # noqa: F401  (cache stamps cover the whole package: import before any @njit)
from .errors import InputError
from .inlined import inlined
from .limits import finite_rgb

# LLVM fast-math flags of every kernel: no signed zeros, reciprocals, contraction into FMA,
# approximate functions and reassociation; never "nnan"/"ninf": the BVH's slab test relies on
# IEEE infinities (1/0) and the integrators' isfinite checks on NaN staying NaN.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

INV_PI = 1.0 / math.pi
INV_TWO_PI = 0.5 / math.pi
INV_FOUR_PI = 0.25 / math.pi
TWO_PI = 2.0 * math.pi

# Mitsuba's / Rec. 709 luminance weights of linear RGB
LUMINANCE_WEIGHTS = (0.212671, 0.715160, 0.072169)

RGB = tuple[float, float, float]


def as_rgb(value, name: str = "colour", *, non_negative: bool = False) -> RGB:
    """Turn a scalar or a 3-sequence into a finite float RGB triple (>= 0 when ``non_negative``)."""
    return finite_rgb(value, name, minimum=0.0 if non_negative else -math.inf)


def as_vector(value, name: str, *, unit: bool = False) -> tuple[float, float, float]:
    """A finite 3-vector, normalised when ``unit`` (zero length is an error then)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.shape != (3,):
        raise InputError(None, name, f"must have 3 components, got {value!r}")
    if not np.all(np.isfinite(array)):
        raise InputError(None, name, f"must be finite, got {value!r}")
    if unit:
        length = float(np.linalg.norm(array))
        if length == 0.0:
            raise InputError(None, name, "must not have zero length")
        array = array / length
    return (float(array[0]), float(array[1]), float(array[2]))


# --- vectors ------------------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@inlined(fastmath=FASTMATH)
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@inlined(fastmath=FASTMATH)
def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@inlined(fastmath=FASTMATH)
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@inlined(fastmath=FASTMATH)
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@inlined(fastmath=FASTMATH)
def mul(a, b):
    """Per-channel product (⊗)."""
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


@inlined(fastmath=FASTMATH)
def neg(a):
    return (-a[0], -a[1], -a[2])


@inlined(fastmath=FASTMATH)
def length(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@inlined(fastmath=FASTMATH)
def normalize(a):
    """Unit vector along ``a``; the zero vector stays zero."""
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if n == 0.0:
        return (0.0, 0.0, 0.0)
    inv = 1.0 / n
    return (a[0] * inv, a[1] * inv, a[2] * inv)


@inlined(fastmath=FASTMATH)
def max3(a):
    return max(a[0], max(a[1], a[2]))


@inlined(fastmath=FASTMATH)
def luminance(a):
    return LUMINANCE_WEIGHTS[0] * a[0] + LUMINANCE_WEIGHTS[1] * a[1] + LUMINANCE_WEIGHTS[2] * a[2]


@inlined(fastmath=FASTMATH)
def reflect(w, n):
    """Mirror direction of ``w`` about ``n``: 2(w·n)n − w (both pointing away from the surface)."""
    return sub(scale(n, 2.0 * dot(w, n)), w)


@inlined(fastmath=FASTMATH)
def orthonormal_basis(n):
    """Tangents (s, t) with (s, t, n) right-handed and orthonormal (Duff et al. 2017)."""
    sign = 1.0 if n[2] >= 0.0 else -1.0
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    s = (1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0])
    t = (b, sign + n[1] * n[1] * a, -n[1])
    return s, t


@inlined(fastmath=FASTMATH)
def to_world(local, n):
    """A direction given in the frame (s, t, n) of :func:`orthonormal_basis`, in world space."""
    s, t = orthonormal_basis(n)
    return (s[0] * local[0] + t[0] * local[1] + n[0] * local[2],
            s[1] * local[0] + t[1] * local[1] + n[1] * local[2],
            s[2] * local[0] + t[2] * local[1] + n[2] * local[2])


@inlined(fastmath=FASTMATH)
def row3(array, i):
    """Row ``i`` of an (N, 3) array as a 3-tuple."""
    return (array[i, 0], array[i, 1], array[i, 2])


@inlined(fastmath=FASTMATH)
def vec3(array):
    """A (3,) array as a 3-tuple."""
    return (array[0], array[1], array[2])
