"""A sphere light of ``radius`` emitting ``radiance`` outward; sampled uniformly in the cone it subtends."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..inlined import inlined
from ..sampling import square_to_uniform_cone, uniform_cone_pdf
from ..vecmath import FASTMATH, dot, normalize, row3, scale, sub, to_world
from .area import positive_length, radiance_of
from .kinds import SPHERE


@dataclass(frozen=True)
class SphereLight:
    """A sphere of ``radius`` at ``position`` emitting ``radiance`` outward."""

    position: tuple
    radius: float = 0.5
    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "radiance", radiance_of(self.radiance))
        object.__setattr__(self, "radius", positive_length(self.radius, "radius"))

    @property
    def area(self) -> float:
        return 4.0 * math.pi * self.radius ** 2


def pack(light: SphereLight, rows, e: int) -> None:
    rows.kind[e] = SPHERE
    rows.position[e] = light.position
    rows.radius[e] = light.radius
    rows.area[e] = light.area
    rows.radiance[e] = light.radiance


@njit(fastmath=FASTMATH, cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def first_hit(centre, radius, o, d, t_min):
    """First t > t_min of the ray o + t d (d unit) on the sphere, inf if none."""
    oc = sub(o, centre)
    b = dot(oc, d)
    c = dot(oc, oc) - radius * radius
    disc = b * b - c
    if disc < 0.0:
        return np.inf
    root = math.sqrt(disc)
    t = -b - root
    if t > t_min:
        return t
    t = -b + root
    if t > t_min:
        return t
    return np.inf


@inlined(fastmath=FASTMATH)
def intersect(lights, e, o, d, t_min, t_max):
    """Distance along the ray to the sphere in (t_min, t_max), else inf."""
    t = first_hit(row3(lights.position, e), lights.radius[e], o, d, t_min)
    return t if t < t_max else np.inf


@inlined(fastmath=FASTMATH)
def emission(lights, e, x, d):
    """Radiance leaving the sphere at ``x`` back along the ray direction ``d`` (outward only)."""
    if -dot(d, normalize(sub(x, row3(lights.position, e)))) > 0.0:
        return row3(lights.radiance, e)
    return (0.0, 0.0, 0.0)


@inlined(fastmath=FASTMATH)
def pdf(lights, e, ref, x, d):
    """Solid-angle density of :func:`sample` from ``ref``: uniform in the subtended cone (0 inside)."""
    to_centre = sub(row3(lights.position, e), ref)
    dc2 = dot(to_centre, to_centre)
    r = lights.radius[e]
    if dc2 > r * r:
        return uniform_cone_pdf(math.sqrt(max(0.0, 1.0 - r * r / dc2)))
    return 0.0


@inlined(fastmath=FASTMATH)
def sample(lights, e, ref, u1, u2):
    """(ω_i, distance, L, pdf) of a uniform direction in the cone the sphere subtends at ``ref``."""
    c = row3(lights.position, e)
    r = lights.radius[e]
    to_centre = sub(c, ref)
    dc2 = dot(to_centre, to_centre)
    if dc2 <= r * r:
        # Inside the sphere: no light sampling (BSDF sampling finds the sphere, with MIS weight 1)
        return (0.0, 0.0, 1.0), 0.0, (0.0, 0.0, 0.0), 0.0
    cos_max = math.sqrt(max(0.0, 1.0 - r * r / dc2))
    axis = scale(to_centre, 1.0 / math.sqrt(dc2))
    wi = to_world(square_to_uniform_cone(u1, u2, cos_max), axis)
    t = first_hit(c, r, ref, wi, 0.0)
    if t == np.inf:  # grazing: numerically just outside
        t = math.sqrt(max(dc2 - r * r, 0.0))
    return wi, t, row3(lights.radiance, e), uniform_cone_pdf(cos_max)
