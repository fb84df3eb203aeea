"""A rect light: a rectangle of ``size`` emitting ``radiance`` from its front side (both with ``two_sided``).

Sampled uniformly on its area. Its edges run along :func:`rect_axes` of its normal.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..inlined import inlined
from ..vecmath import FASTMATH, add, dot, row3, scale
from .area import area_pdf, area_sample, plane_hit, positive_length, radiance_of, unit_normal
from .kinds import RECT


def rect_axes(normal) -> tuple[np.ndarray, np.ndarray]:
    """The edge directions (u, v) of a rectangle facing ``normal``: u ⟂ n, v = n × u.

    u = normalize(n × z), or n × x when n is (anti)parallel to z: a ceiling light facing
    −y gets edges along −x and −z, a light facing z edges along y and −x.
    """
    n = np.asarray(normal, dtype=float)
    reference = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    u = np.cross(n, reference)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


@dataclass(frozen=True)
class RectLight:
    """A rectangle of ``size`` = (width along u, height along v), centred at ``position``."""

    position: tuple
    normal: tuple = (0.0, -1.0, 0.0)
    size: tuple = (1.0, 1.0)
    radiance: tuple = (1.0, 1.0, 1.0)
    two_sided: bool = False

    def __post_init__(self):
        object.__setattr__(self, "normal", unit_normal(self.normal))
        object.__setattr__(self, "radiance", radiance_of(self.radiance))
        if len(self.size) != 2:
            raise InputError(None, "size", f"must be two positive lengths, got {self.size!r}")
        object.__setattr__(self, "size", tuple(positive_length(s, "size") for s in self.size))

    @property
    def area(self) -> float:
        return float(self.size[0] * self.size[1])

    def corners(self) -> np.ndarray:
        """(4, 3) corners, counter-clockwise seen from the front."""
        u, v = rect_axes(self.normal)
        hu, hv = u * self.size[0] / 2, v * self.size[1] / 2
        c = np.asarray(self.position, float)
        return np.array([c - hu - hv, c + hu - hv, c + hu + hv, c - hu + hv])


def pack(light: RectLight, rows, e: int) -> None:
    u, v = rect_axes(light.normal)
    rows.kind[e] = RECT
    rows.position[e] = light.position
    rows.direction[e] = light.normal
    rows.half_u[e] = u * light.size[0] / 2
    rows.half_v[e] = v * light.size[1] / 2
    rows.area[e] = light.area
    rows.two_sided[e] = light.two_sided
    rows.radiance[e] = light.radiance


@inlined(fastmath=FASTMATH)
def intersect(lights, e, o, d, t_min, t_max):
    """Distance along the ray to the rectangle in (t_min, t_max), else inf."""
    t, q = plane_hit(row3(lights.position, e), row3(lights.direction, e), o, d, t_min, t_max)
    if t == np.inf:
        return t
    hu = row3(lights.half_u, e)
    hv = row3(lights.half_v, e)
    if abs(dot(q, hu)) <= dot(hu, hu) and abs(dot(q, hv)) <= dot(hv, hv):
        return t
    return np.inf


@inlined(fastmath=FASTMATH)
def emission(lights, e, x, d):
    """Radiance leaving the rectangle at ``x`` back along the ray direction ``d``."""
    cos_light = -dot(d, row3(lights.direction, e))
    if cos_light > 0.0 or (lights.two_sided[e] and cos_light < 0.0):
        return row3(lights.radiance, e)
    return (0.0, 0.0, 0.0)


@inlined(fastmath=FASTMATH)
def pdf(lights, e, ref, x, d):
    """Solid-angle density of :func:`sample` for the point ``x`` hit from ``ref`` along ``d``."""
    return area_pdf(ref, x, d, row3(lights.direction, e), lights.area[e])


@inlined(fastmath=FASTMATH)
def sample(lights, e, ref, u1, u2):
    """(ω_i, distance, L, pdf) of a uniform point on the rectangle, seen from ``ref``."""
    y = add(row3(lights.position, e), add(scale(row3(lights.half_u, e), 2.0 * u1 - 1.0),
                                          scale(row3(lights.half_v, e), 2.0 * u2 - 1.0)))
    return area_sample(y, row3(lights.direction, e), ref, lights.two_sided[e], row3(lights.radiance, e),
                       lights.area[e])
