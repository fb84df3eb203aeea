"""The lecture's falloff factors, written once: distance attenuation d and the spot factor C_spot.

    d = 1 / (s_c + s_l r + s_q r²)                      (``attenuation = (s_c, s_l, s_q)``)
    C_spot = max(−L·L_dir, 0)^s_exp inside the cone of half-angle ``spot_cutoff``, 0 outside

Each is one scalar Python function, compiled twice from the same source: with
:func:`numba.njit` for the kernels (Whitted, the path tracer's point and spot lights) and
with :func:`numba.vectorize` as a NumPy ufunc for the readable reference
(:mod:`inei.shading.reference`, which ``explain`` uses). The float32 kernels of the local
model (:mod:`inei.shading.kernels`) keep a vectorisable twin, held to these by a test.
"""
from __future__ import annotations

from numba import njit, vectorize

from ..errors import InputError
from ..vecmath import FASTMATH, as_vector

# Smallest attenuation denominator s_c + s_l r + s_q r²: keeps d finite at r = 0.
ATTENUATION_DENOMINATOR_FLOOR = 1e-12
# cos(cutoff) of a light without a cone (OpenGL's GL_SPOT_CUTOFF of 180°).
NO_CONE = -1.0

ATTENUATION_PRESETS: dict[str, tuple[float, float, float]] = {
    "constant": (1.0, 0.0, 0.0),
    "inverse": (0.0, 1.0, 0.0),
    "physical": (0.0, 0.0, 1.0),
}


def _distance_attenuation(s_c, s_l, s_q, r):
    """d = 1 / (s_c + s_l r + s_q r²) at distance r."""
    return 1.0 / max(s_c + s_l * r + s_q * r * r, ATTENUATION_DENOMINATOR_FLOOR)


def _spot_factor(cos_to_axis, cos_cutoff, exponent):
    """C_spot = max(−L·L_dir, 0)^s_exp for ``cos_to_axis`` = −L·L_dir, 0 outside the cone.

    A point is inside when −L·L_dir >= cos(cutoff); ``cos_cutoff`` = NO_CONE (−1) is no cone.
    """
    if cos_cutoff > NO_CONE and cos_to_axis < cos_cutoff:
        return 0.0
    return max(cos_to_axis, 0.0) ** exponent


distance_attenuation = njit(fastmath=FASTMATH, cache=True)(_distance_attenuation)
spot_factor = njit(fastmath=FASTMATH, cache=True)(_spot_factor)
# The same formulas over arrays, for the NumPy reference.
distance_attenuation_array = vectorize(["float64(float64, float64, float64, float64)"], cache=True)(
    _distance_attenuation)
spot_factor_array = vectorize(["float64(float64, float64, float64)"], cache=True)(_spot_factor)


def as_attenuation(value) -> tuple[float, float, float]:
    """(s_c, s_l, s_q) from a preset name or a triple; all >= 0 and not all zero."""
    if isinstance(value, str):
        if value not in ATTENUATION_PRESETS:
            raise InputError(None, "attenuation", f"preset must be one of {sorted(ATTENUATION_PRESETS)}, got {value!r}")
        return ATTENUATION_PRESETS[value]
    coefficients = as_vector(value, "attenuation")
    if any(c < 0 for c in coefficients):
        raise InputError(None, "attenuation", f"coefficients must be >= 0, got {value!r}")
    if not any(coefficients):
        raise InputError(None, "attenuation", "coefficients must not all be zero")
    return coefficients
