"""The uniform sky: the same radiance from every direction (Mitsuba's ``constant`` emitter).

Sampled by the cosine-weighted hemisphere about the shading normal.
"""
from __future__ import annotations

from dataclasses import dataclass


from ..inlined import inlined
from ..sampling import square_to_cosine_hemisphere
from ..vecmath import FASTMATH, INV_PI, dot, row3, to_world
from .area import radiance_of
from .kinds import UNIFORM_SKY


@dataclass(frozen=True)
class UniformSky:
    """Radiance ``radiance`` from every direction."""

    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "radiance", radiance_of(self.radiance))


def pack(light: UniformSky, rows, e: int) -> None:
    rows.kind[e] = UNIFORM_SKY
    rows.radiance[e] = light.radiance


@inlined(fastmath=FASTMATH)
def emission(lights, e, d, n):
    """(L toward ``d``, density of :func:`sample` for a point of normal ``n``)."""
    return row3(lights.radiance, e), max(dot(d, n), 0.0) * INV_PI


@inlined(fastmath=FASTMATH)
def sample(lights, e, n, u1, u2):
    """(ω_i, L, pdf): a cosine-distributed direction about ``n``."""
    wi = to_world(square_to_cosine_hemisphere(u1, u2), n)
    L, pdf = emission(lights, e, wi, n)
    return wi, L, pdf
