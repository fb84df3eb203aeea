"""A disk light of ``radius`` emitting ``radiance`` from its front side; sampled by the concentric map."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..inlined import inlined
from ..sampling import square_to_uniform_disk_concentric
from ..vecmath import FASTMATH, add, dot, row3, to_world
from .area import area_pdf, area_sample, plane_hit, positive_length, radiance_of, unit_normal
from .kinds import DISK


@dataclass(frozen=True)
class DiskLight:
    """A disk of ``radius`` centred at ``position``, emitting toward ``normal``."""

    position: tuple
    normal: tuple = (0.0, -1.0, 0.0)
    radius: float = 0.5
    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "normal", unit_normal(self.normal))
        object.__setattr__(self, "radiance", radiance_of(self.radiance))
        object.__setattr__(self, "radius", positive_length(self.radius, "radius"))

    @property
    def area(self) -> float:
        return math.pi * self.radius ** 2


def pack(light: DiskLight, rows, e: int) -> None:
    rows.kind[e] = DISK
    rows.position[e] = light.position
    rows.direction[e] = light.normal
    rows.radius[e] = light.radius
    rows.area[e] = light.area
    rows.radiance[e] = light.radiance


@inlined(fastmath=FASTMATH)
def intersect(lights, e, o, d, t_min, t_max):
    """Distance along the ray to the disk in (t_min, t_max), else inf."""
    t, q = plane_hit(row3(lights.position, e), row3(lights.direction, e), o, d, t_min, t_max)
    if t < np.inf and dot(q, q) <= lights.radius[e] * lights.radius[e]:
        return t
    return np.inf


@inlined(fastmath=FASTMATH)
def emission(lights, e, x, d):
    """Radiance leaving the disk at ``x`` back along the ray direction ``d`` (front side only)."""
    if -dot(d, row3(lights.direction, e)) > 0.0:
        return row3(lights.radiance, e)
    return (0.0, 0.0, 0.0)


@inlined(fastmath=FASTMATH)
def pdf(lights, e, ref, x, d):
    """Solid-angle density of :func:`sample` for the point ``x`` hit from ``ref`` along ``d``."""
    return area_pdf(ref, x, d, row3(lights.direction, e), lights.area[e])


@inlined(fastmath=FASTMATH)
def sample(lights, e, ref, u1, u2):
    """(ω_i, distance, L, pdf) of a uniform point on the disk, seen from ``ref``."""
    n_light = row3(lights.direction, e)
    dx, dy = square_to_uniform_disk_concentric(u1, u2)
    r = lights.radius[e]
    y = add(row3(lights.position, e), to_world((dx * r, dy * r, 0.0), n_light))
    return area_sample(y, n_light, ref, False, row3(lights.radiance, e), lights.area[e])
