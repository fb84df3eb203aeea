"""What the area lights share: radiance validation, plane hits, and a sampled point seen from a reference point.

Analytic area lights (rect, disk, sphere) are black where they do not emit: they absorb
and occlude but do not reflect.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..inlined import inlined
from ..limits import MAX_COORDINATE, MAX_LIGHT_COLOUR, bounded_rgb
from ..vecmath import FASTMATH, add, as_vector, dot, scale, sub


def radiance_of(value, name: str = "radiance") -> tuple[float, float, float]:
    """An RGB radiance (W/(m² sr)) in [0, MAX_LIGHT_COLOUR] from a scalar or a triple."""
    return bounded_rgb(value, name, MAX_LIGHT_COLOUR)


def unit_normal(value, name: str = "normal") -> tuple[float, float, float]:
    return as_vector(np.reshape(np.asarray(value, dtype=float), 3), name, unit=True)


def positive_length(value, name: str) -> float:
    if not (math.isfinite(value) and 0 < value <= MAX_COORDINATE):
        raise InputError(None, name, f"must lie in (0, {MAX_COORDINATE:g}] (zero area otherwise), got {value!r}")
    return float(value)


@inlined(fastmath=FASTMATH)
def plane_hit(centre, normal, o, d, t_min, t_max):
    """(t, q): where the ray o + t d meets the plane through ``centre``, t in (t_min, t_max) or inf,
    and the hit point relative to the centre."""
    denominator = dot(d, normal)
    if denominator == 0.0:
        return np.inf, (0.0, 0.0, 0.0)
    t = dot(sub(centre, o), normal) / denominator
    if not (t_min < t < t_max):
        return np.inf, (0.0, 0.0, 0.0)
    return t, sub(add(o, scale(d, t)), centre)


@inlined(fastmath=FASTMATH)
def seen_from(y, n_light, ref, two_sided):
    """(ω_i, distance, solid-angle factor d²/|cos θ_l|, front-facing) of a point ``y`` sampled on a surface."""
    to_light = sub(y, ref)
    dist2 = dot(to_light, to_light)
    dist = math.sqrt(dist2)
    if dist == 0.0:
        return (0.0, 0.0, 1.0), 0.0, 0.0, False
    wi = scale(to_light, 1.0 / dist)
    cos_light = -dot(wi, n_light)
    visible = cos_light > 0.0 or (two_sided and cos_light < 0.0)
    if cos_light == 0.0:
        return wi, dist, 0.0, False
    return wi, dist, dist2 / abs(cos_light), visible


@inlined(fastmath=FASTMATH)
def area_pdf(ref, x, d, normal, area):
    """Solid-angle density of a point sampled uniformly on an area: |x − ref|² / (|cos θ_l| A)."""
    to_x = sub(x, ref)
    cos_light = abs(dot(d, normal))
    if cos_light == 0.0:
        return 0.0
    return dot(to_x, to_x) / (cos_light * area)


@inlined(fastmath=FASTMATH)
def area_sample(y, n_light, ref, two_sided, radiance, area):
    """(ω_i, distance, L, pdf) of a point ``y`` sampled uniformly on an emitting ``area`` of normal ``n_light``."""
    wi, dist, factor, visible = seen_from(y, n_light, ref, two_sided)
    if not visible:
        return wi, dist, (0.0, 0.0, 0.0), 0.0
    return wi, dist, radiance, factor / area
