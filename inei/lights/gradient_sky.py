"""A gradient sky: L(ω) = horizon + (zenith − horizon)(ω·up) above the horizon, ``ground`` below.

Sampled by the cosine-weighted hemisphere about the shading normal.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..inlined import inlined
from ..sampling import square_to_cosine_hemisphere
from ..vecmath import FASTMATH, INV_PI, add, dot, row3, scale, sub, to_world
from .area import radiance_of, unit_normal
from .kinds import GRADIENT_SKY


@dataclass(frozen=True)
class GradientSky:
    """L(ω) = horizon + (zenith − horizon) (ω·up) above the horizon, ``ground`` below."""

    zenith: tuple = (0.3, 0.5, 1.0)
    horizon: tuple = (1.0, 1.0, 1.0)
    ground: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)

    def __post_init__(self):
        for name in ("zenith", "horizon", "ground"):
            object.__setattr__(self, name, radiance_of(getattr(self, name), name))
        object.__setattr__(self, "up", unit_normal(self.up, "up"))

    def radiance_at(self, directions) -> np.ndarray:
        """(…, 3) radiance toward unit ``directions`` (…, 3) (NumPy reference)."""
        s = np.asarray(directions) @ np.asarray(self.up)
        blend = np.asarray(self.horizon) + (np.asarray(self.zenith) - np.asarray(self.horizon)) * np.maximum(s, 0)[..., None]
        return np.where((s >= 0)[..., None], blend, np.asarray(self.ground))


def pack(light: GradientSky, rows, e: int) -> None:
    rows.kind[e] = GRADIENT_SKY
    rows.up[e] = light.up
    rows.zenith[e] = light.zenith
    rows.horizon[e] = light.horizon
    rows.ground[e] = light.ground


@njit(fastmath=FASTMATH, cache=True, _nrt=False)
def radiance(lights, e, d):
    """L toward world direction ``d``."""
    s = dot(d, row3(lights.up, e))
    if s < 0.0:
        return row3(lights.ground, e)
    zenith = row3(lights.zenith, e)
    horizon = row3(lights.horizon, e)
    return add(horizon, scale(sub(zenith, horizon), s))


@inlined(fastmath=FASTMATH)
def emission(lights, e, d, n):
    """(L toward ``d``, density of :func:`sample` for a point of normal ``n``)."""
    return radiance(lights, e, d), max(dot(d, n), 0.0) * INV_PI


@inlined(fastmath=FASTMATH)
def sample(lights, e, n, u1, u2):
    """(ω_i, L, pdf): a cosine-distributed direction about ``n``."""
    wi = to_world(square_to_cosine_hemisphere(u1, u2), n)
    L, pdf = emission(lights, e, wi, n)
    return wi, L, pdf
