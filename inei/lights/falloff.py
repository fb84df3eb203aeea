"""The falloff factors, written once: distance attenuation d and the spot factor C_spot.

Two models of each, selected per light (``distance_falloff``, ``cone_falloff``):

    lecture    d = 1 / (s_c + s_l r + s_q r²)                       (``attenuation = (s_c, s_l, s_q)``)
    windowed   d = clamp(1 − (r/range)⁴, 0, 1) / r²                  (KHR_lights_punctual's range)

    lecture    C_spot = max(−L·L_dir, 0)^s_exp inside the cone of half-angle ``spot_cutoff``, 0 outside
    smooth     C_spot = t², t = clamp((−L·L_dir − cos θ_outer) / (cos θ_inner − cos θ_outer), 0, 1)
                                                                      (KHR_lights_punctual's spot cone)

The glTF pair is the extension's recommended implementation (its README, "Range Property"
and "Inner and Outer Cone Angles"); ``docs/gltf.md`` gives the conversions between models.

Each is one scalar Python function, compiled twice from the same source: with
:func:`numba.njit` for the kernels (Whitted, the path tracer's point and spot lights) and
with :func:`numba.vectorize` as a NumPy ufunc for the readable reference
(:mod:`inei.shading.reference`, which ``explain`` uses). The float32 kernels of the local
model (:mod:`inei.shading.kernels`) keep a vectorisable twin, held to these by a test.
"""
from __future__ import annotations

import math

from numba import njit, vectorize

from ..errors import InputError
from ..inlined import inlined
from ..vecmath import FASTMATH, as_vector

# Smallest attenuation denominator s_c + s_l r + s_q r²: keeps d finite at r = 0.
ATTENUATION_DENOMINATOR_FLOOR = 1e-12
# cos(cutoff) of a light without a cone (OpenGL's GL_SPOT_CUTOFF of 180°).
NO_CONE = -1.0

# Distance and cone models: the codes stored in the light table (``distance_model``, ``cone_model``).
LECTURE, WINDOWED = 0, 1
SMOOTH = 1
DISTANCE_MODELS = {"lecture": LECTURE, "windowed": WINDOWED}
CONE_MODELS = {"lecture": LECTURE, "smooth": SMOOTH}
# Smallest cos θ_inner − cos θ_outer of a smooth cone (the extension's 0.001): a hard edge, not a division by 0.
SMOOTH_CONE_MIN_WIDTH = 1e-3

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


def _windowed_attenuation(r, inverse_range):
    """d = clamp(1 − (r/range)⁴, 0, 1) / r², given 1/range (0: no range, the inverse-square law alone)."""
    ratio = r * inverse_range
    window = min(max(1.0 - ratio * ratio * ratio * ratio, 0.0), 1.0)
    return window / max(r * r, ATTENUATION_DENOMINATOR_FLOOR)


def _smooth_cone_factor(cos_to_axis, cos_outer, cos_inner):
    """C_spot = t², t = clamp((−L·L_dir − cos θ_outer) / (cos θ_inner − cos θ_outer), 0, 1)."""
    t = (cos_to_axis - cos_outer) / max(cos_inner - cos_outer, SMOOTH_CONE_MIN_WIDTH)
    t = min(max(t, 0.0), 1.0)
    return t * t


distance_attenuation = njit(fastmath=FASTMATH, cache=True)(_distance_attenuation)
spot_factor = njit(fastmath=FASTMATH, cache=True)(_spot_factor)
windowed_attenuation = njit(fastmath=FASTMATH, cache=True)(_windowed_attenuation)
smooth_cone_factor = njit(fastmath=FASTMATH, cache=True)(_smooth_cone_factor)


@inlined(fastmath=FASTMATH)
def attenuation_of(lights, e, r):
    """d of light ``e`` of a light table at distance r, by its ``distance_model``."""
    if lights.distance_model[e] == WINDOWED:
        return windowed_attenuation(r, lights.inverse_range[e])
    return distance_attenuation(lights.attenuation[e, 0], lights.attenuation[e, 1], lights.attenuation[e, 2], r)


@inlined(fastmath=FASTMATH)
def cone_factor_of(lights, e, cos_to_axis):
    """C_spot of spot light ``e`` of a light table at −L·L_dir = ``cos_to_axis``, by its ``cone_model``."""
    if lights.cone_model[e] == SMOOTH:
        return smooth_cone_factor(cos_to_axis, lights.cos_cutoff[e], lights.cos_inner[e])
    return spot_factor(cos_to_axis, lights.cos_cutoff[e], lights.spot_exponent[e])


# The same formulas over arrays, for the NumPy reference: ufuncs made at first use (by the
# module's __getattr__), so that importing inei, or rendering, builds none of them.
_ARRAY_VERSIONS = {
    "distance_attenuation_array": ("float64(float64, float64, float64, float64)", _distance_attenuation),
    "spot_factor_array": ("float64(float64, float64, float64)", _spot_factor),
    "windowed_attenuation_array": ("float64(float64, float64)", _windowed_attenuation),
    "smooth_cone_factor_array": ("float64(float64, float64, float64)", _smooth_cone_factor),
}


def __getattr__(name: str):
    if name not in _ARRAY_VERSIONS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    signature, formula = _ARRAY_VERSIONS[name]
    ufunc = globals()[name] = vectorize([signature], cache=True)(formula)
    return ufunc


def as_model(value: str, models: dict, field: str) -> str:
    """A falloff model's name, checked against ``models``."""
    if value not in models:
        raise InputError(None, field, f"must be one of {sorted(models)}, got {value!r}")
    return value


def as_range(value) -> float:
    """The window length of the windowed model: > 0, ∞ for none."""
    value = float(value)
    if not value > 0 or value != value:
        raise InputError(None, "range", f"must be > 0, got {value!r}")
    return value


def inverse_range(range_: float) -> float:
    """1/range as the table stores it (0 for an infinite range)."""
    return 0.0 if math.isinf(range_) else 1.0 / range_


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
