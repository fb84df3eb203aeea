"""A directional light: parallel light travelling along ``direction`` (L = −direction everywhere)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..inlined import inlined
from ..vecmath import RGB, FASTMATH, as_vector, neg, row3
from .colours import bridged, check_colours, pack_colours
from .kinds import DIRECTIONAL


@dataclass(frozen=True)
class DirectionalLight:
    """A parallel light; ``direction`` is the way the light travels (L = −direction)."""

    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "direction", as_vector(self.direction, "direction", unit=True))
        check_colours(self)


def pack(light: DirectionalLight, rows, e: int) -> None:
    rows.kind[e] = DIRECTIONAL
    rows.direction[e] = light.direction
    pack_colours(light, rows, e)
    rows.irradiance[e] = bridged(light.diffuse)


@inlined(fastmath=FASTMATH)
def incidence(lights, e, p):
    """(L, r, d, C_spot) at point ``p``: L = −direction, r = ∞, d = C_spot = 1."""
    return neg(row3(lights.direction, e)), np.inf, 1.0, 1.0


@inlined(fastmath=FASTMATH)
def sample(lights, e, p):
    """(ω_i, distance, E): toward the light, at infinity, with irradiance E = π L_diff (W/m²)."""
    return neg(row3(lights.direction, e)), np.inf, row3(lights.irradiance, e)
