"""A spot light: a point light whose light falls off away from its axis, C_spot = max(−L·L_dir, 0)^s_exp.

C_spot applies inside the cone of half-angle ``spot_cutoff`` degrees and is 0 outside;
``spot_cutoff = 180`` means no cone (OpenGL's ``GL_SPOT_CUTOFF``). The cutoff is given
in degrees and used as its cosine inside.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from ..errors import InputError
from ..limits import MAX_EXPONENT, bounded_number
from ..vecmath import RGB, FASTMATH, as_vector, dot, row3, scale
from . import point
from .colours import check_colours
from .falloff import ATTENUATION_PRESETS, NO_CONE, as_attenuation, spot_factor
from .kinds import SPOT

NO_CUTOFF_DEGREES = 180.0
MAX_CONE_DEGREES = 90.0


@dataclass(frozen=True)
class SpotLight:
    """A spot light at ``position`` shining along ``direction``.

    ``C_spot = max(-L·L_dir, 0)^spot_exponent`` inside the cone of half-angle
    ``spot_cutoff`` degrees, 0 outside; ``spot_cutoff = 180`` means no cone.
    """

    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    spot_exponent: float = 0.0
    spot_cutoff: float = NO_CUTOFF_DEGREES
    attenuation: tuple[float, float, float] = ATTENUATION_PRESETS["constant"]
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "position", as_vector(self.position, "position"))
        object.__setattr__(self, "direction", as_vector(self.direction, "direction", unit=True))
        object.__setattr__(self, "attenuation", as_attenuation(self.attenuation))
        exponent = bounded_number(self.spot_exponent, "spot_exponent", 0.0, MAX_EXPONENT)
        cutoff = float(self.spot_cutoff)
        if not (0.0 <= cutoff <= MAX_CONE_DEGREES or cutoff == NO_CUTOFF_DEGREES):
            raise InputError(None, "spot_cutoff", f"must lie in [0, 90] degrees or be 180, got {self.spot_cutoff!r}")
        object.__setattr__(self, "spot_exponent", exponent)
        object.__setattr__(self, "spot_cutoff", cutoff)
        check_colours(self)

    @property
    def cos_cutoff(self) -> float:
        """cos(spot_cutoff); −1 when there is no cone."""
        return NO_CONE if self.spot_cutoff == NO_CUTOFF_DEGREES else math.cos(math.radians(self.spot_cutoff))


def pack(light: SpotLight, rows, e: int) -> None:
    point.pack(light, rows, e)        # position, attenuation, colours and intensity as a point light's
    rows.kind[e] = SPOT
    rows.direction[e] = light.direction
    rows.spot_exponent[e] = light.spot_exponent
    rows.cos_cutoff[e] = light.cos_cutoff


@njit(fastmath=FASTMATH, cache=True, inline="always")
def incidence(lights, e, p):
    """(L, r, d, C_spot) at point ``p``: as a point light's, with C_spot = max(−L·L_dir, 0)^s_exp in the cone."""
    L, r, d, _ = point.incidence(lights, e, p)
    C_spot = spot_factor(-dot(L, row3(lights.direction, e)), lights.cos_cutoff[e], lights.spot_exponent[e])
    return L, r, d, C_spot


@njit(fastmath=FASTMATH, cache=True, inline="always")
def sample(lights, e, p):
    """(ω_i, r, I d C_spot): toward the light, its distance and the intensity (W/sr) after both factors."""
    L, r, d, C_spot = incidence(lights, e, p)
    if r == 0.0:
        return (0.0, 0.0, 1.0), 0.0, (0.0, 0.0, 0.0)
    return L, r, scale(row3(lights.intensity, e), d * C_spot)


