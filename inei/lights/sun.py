"""The sun: a disk of radiance ``radiance`` in a cone of ``angular_diameter``, sampled uniformly in the cone.

``direction`` is the way sunlight travels (−direction points at the sun). A surface facing
the sun receives the irradiance E = π L sin²(angular_diameter / 2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..inlined import inlined
from ..limits import MIN_SUN_DIAMETER
from ..sampling import square_to_uniform_cone, uniform_cone_pdf
from ..vecmath import FASTMATH, dot, neg, row3, to_world
from .area import radiance_of, unit_normal
from .kinds import SUN


def _disk_factor(angular_diameter: float) -> float:
    """π sin²θ_s: the irradiance of a unit-radiance sun of this angular diameter (degrees)."""
    return math.pi * math.sin(math.radians(angular_diameter) / 2) ** 2


@dataclass(frozen=True)
class SunLight:
    """The sun: radiance ``radiance`` inside a cone of ``angular_diameter`` degrees."""

    direction: tuple = (0.0, -1.0, 0.0)
    angular_diameter: float = 0.53
    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "direction", unit_normal(self.direction, "direction"))
        object.__setattr__(self, "radiance", radiance_of(self.radiance))
        if not MIN_SUN_DIAMETER <= self.angular_diameter < 180:
            raise InputError(None, "angular_diameter",
                             f"must lie in [{MIN_SUN_DIAMETER:g}, 180) degrees, got {self.angular_diameter!r}")

    @property
    def cos_half_angle(self) -> float:
        return math.cos(math.radians(self.angular_diameter) / 2)

    @property
    def irradiance(self) -> tuple:
        """E = π L sin²θ_s on a surface facing the sun (W/m²)."""
        factor = _disk_factor(self.angular_diameter)
        return tuple(c * factor for c in self.radiance)

    @staticmethod
    def radiance_for_irradiance(irradiance, angular_diameter: float) -> tuple:
        """The disk radiance L = E / (π sin²θ_s) that gives irradiance E."""
        factor = _disk_factor(angular_diameter)
        return tuple(float(c) / factor for c in np.broadcast_to(np.asarray(irradiance, float), (3,)))


def pack(light: SunLight, rows, e: int) -> None:
    rows.kind[e] = SUN
    rows.direction[e] = light.direction
    rows.cos_half_angle[e] = light.cos_half_angle
    rows.radiance[e] = light.radiance


@inlined(fastmath=FASTMATH)
def emission(lights, e, d, n):
    """(L toward ``d``, density of :func:`sample`): the disk's radiance inside its cone, else 0."""
    cos_max = lights.cos_half_angle[e]
    if dot(d, neg(row3(lights.direction, e))) >= cos_max:
        return row3(lights.radiance, e), uniform_cone_pdf(cos_max)
    return (0.0, 0.0, 0.0), 0.0


@inlined(fastmath=FASTMATH)
def sample(lights, e, n, u1, u2):
    """(ω_i, L, pdf): a uniform direction in the sun's cone."""
    cos_max = lights.cos_half_angle[e]
    wi = to_world(square_to_uniform_cone(u1, u2, cos_max), neg(row3(lights.direction, e)))
    return wi, row3(lights.radiance, e), uniform_cone_pdf(cos_max)
