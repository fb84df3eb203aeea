"""The stated ranges of every number a scene, an override or a constructor may give.

Each bound is named once here and used both by the scene schema (:mod:`inei.scene.schema`)
and by the classes built from Python (``Material``, the lights), so a value the file
refuses is refused from Python too. ``docs/scene_format.md`` lists them.

The colour bounds are chosen so that no product the renderers form can overflow: a light's
colour (at most ``MAX_COLOUR × MAX_INTENSITY``) times a material colour (``MAX_COLOUR``)
times the largest distance attenuation (``1 / ATTENUATION_DENOMINATOR_FLOOR`` = 1e12)
times ``MAX_LIGHTS`` stays far below float32's 3.4e38; ``mirror`` and ``transmission`` are
fractions (``MAX_REFLECTANCE``), so a chain of mirrors does not amplify. What a path's
throughput can still grow to (a closed box of diffuse reflectance 1e6, bounce after bounce)
is caught by the last guard, :func:`finite_image`: NaN → 0, every value clamped to
``MAX_PIXEL_VALUE``.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import InputError

MAX_COLOUR = 1e6
"""Largest component of a colour: reflectances, emission, light colours, radiance."""
MAX_REFLECTANCE = 1.0
"""Largest ``mirror`` and ``transmission``: fractions of the light that goes on, so that a chain of
mirror bounces (Whitted's weight, the path tracer's throughput) can never grow without bound."""
MAX_INTENSITY = 1e6
"""Largest ``intensity`` multiplier of a light."""
MAX_LIGHT_COLOUR = MAX_COLOUR * MAX_INTENSITY
"""Largest component of a light's colour after ``intensity`` (the lights' constructors)."""
MAX_EXPONENT = 1e4
"""Largest ``shininess`` (K_shi) and ``spot_exponent`` (OpenGL stops at 128; the lecture at none)."""
MIN_IOR, MAX_IOR = 0.01, 100.0
"""Range of the index of refraction: η² never underflows in Fresnel's and Snell's divisions."""
MIN_SUN_DIAMETER = 0.01
"""Smallest sun ``angular_diameter`` in degrees (the real sun: 0.53)."""
MAX_COORDINATE = 1e15
"""Largest magnitude of a position, size, radius or rotation in the scene file."""

MAX_SPP = 2**20
"""Samples per pixel: a converged path-traced image needs thousands, not millions."""
MAX_DEPTH = 1024
"""``max_depth`` bounces (Russian roulette ends most paths long before)."""
MAX_SEED = 2**63 - 1
"""Largest seed: numba types every accepted seed as int64 (one compiled kernel)."""
MAX_RESOLUTION = 2**16
"""Largest width or height in pixels (the memory budget decides their product)."""
MAX_LIGHTS = 4096
"""Most ``[[lights]]`` entries in one scene."""
MAX_SUBDIVISIONS = 46340
"""Largest primitive ``subdivisions``, ``segments`` and ``rings``: (n + 1)² vertices fit int32 indices
(the memory budget usually refuses far earlier)."""

MAX_PIXEL_VALUE = 1e30
"""Every pixel of a rendered image lies in [-MAX_PIXEL_VALUE, MAX_PIXEL_VALUE]; NaN becomes 0."""


def finite_rgb(value, name: str, minimum: float = -math.inf, maximum: float = math.inf) -> tuple[float, float, float]:
    """A finite RGB triple in [``minimum``, ``maximum``] from a scalar or a 3-sequence.

    Raises
    ------
    InputError
        ``(None, name, problem)`` for anything else.
    """
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (3,))
    except (TypeError, ValueError):
        raise InputError(None, name, f"must be a number or 3 numbers, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise InputError(None, name, f"must be finite, got {value!r}")
    if np.any(array < minimum):
        raise InputError(None, name, f"must be >= {minimum:g}, got {value!r}")
    if np.any(array > maximum):
        raise InputError(None, name, f"must be <= {maximum:g}, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


def bounded_rgb(value, name: str, maximum: float = MAX_COLOUR) -> tuple[float, float, float]:
    """A finite RGB triple in [0, ``maximum``] from a scalar or a 3-sequence (see :func:`finite_rgb`)."""
    return finite_rgb(value, name, 0.0, maximum)


def bounded_number(value, name: str, low: float, high: float, *, open_low: bool = False) -> float:
    """A finite float in [``low``, ``high``] (``(low, high]`` when ``open_low``)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(None, name, f"must be a number, got {value!r}") from None
    inside = (low < number if open_low else low <= number) and number <= high
    if not (math.isfinite(number) and inside):
        bracket = "(" if open_low else "["
        raise InputError(None, name, f"must lie in {bracket}{low:g}, {high:g}], got {value!r}")
    return number


def finite_image(image: np.ndarray) -> np.ndarray:
    """The last guard of every render: NaN → 0 and every value clamped to ±MAX_PIXEL_VALUE, in place."""
    if not np.all(np.isfinite(image)) or np.any(np.abs(image) > MAX_PIXEL_VALUE):
        np.nan_to_num(image, copy=False, nan=0.0, posinf=MAX_PIXEL_VALUE, neginf=-MAX_PIXEL_VALUE)
        np.clip(image, -MAX_PIXEL_VALUE, MAX_PIXEL_VALUE, out=image)
    return image
