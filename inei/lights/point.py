"""A point light at ``position`` with distance attenuation d: the lecture's 1/(s_c + s_l r + s_q r²)
or KHR_lights_punctual's windowed inverse square (``distance_falloff``, :mod:`.falloff`)."""
from __future__ import annotations

import math
from dataclasses import dataclass


from ..inlined import inlined
from ..vecmath import RGB, FASTMATH, as_vector, length, normalize, row3, scale, sub
from .colours import bridged, check_colours, pack_colours
from .falloff import (ATTENUATION_PRESETS, DISTANCE_MODELS, as_attenuation, as_model, as_range, attenuation_of,
                      inverse_range)
from .kinds import POINT


@dataclass(frozen=True)
class PointLight:
    """A point light at ``position``.

    ``distance_falloff = "lecture"``: d = 1/(s_c + s_l r + s_q r²) with ``attenuation``
    (s_c, s_l, s_q); ``"windowed"``: d = clamp(1 − (r/range)⁴, 0, 1)/r² (``range`` = ∞: 1/r²).
    """

    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    attenuation: tuple[float, float, float] = ATTENUATION_PRESETS["constant"]
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)
    distance_falloff: str = "lecture"
    range: float = math.inf

    def __post_init__(self):
        object.__setattr__(self, "position", as_vector(self.position, "position"))
        object.__setattr__(self, "attenuation", as_attenuation(self.attenuation))
        object.__setattr__(self, "distance_falloff", as_model(self.distance_falloff, DISTANCE_MODELS,
                                                              "distance_falloff"))
        object.__setattr__(self, "range", as_range(self.range))
        check_colours(self)


def pack(light: PointLight, rows, e: int) -> None:
    rows.kind[e] = POINT
    rows.position[e] = light.position
    rows.attenuation[e] = light.attenuation
    rows.distance_model[e] = DISTANCE_MODELS[light.distance_falloff]
    rows.inverse_range[e] = inverse_range(light.range)
    pack_colours(light, rows, e)
    rows.intensity[e] = bridged(light.diffuse)


@inlined(fastmath=FASTMATH)
def incidence(lights, e, p):
    """(L, r, d, C_spot) at point ``p``: unit L toward the light (zero at r = 0), its distance, d, and C_spot = 1."""
    offset = sub(row3(lights.position, e), p)
    r = length(offset)
    d = attenuation_of(lights, e, r)
    return normalize(offset), r, d, 1.0


@inlined(fastmath=FASTMATH)
def sample(lights, e, p):
    """(ω_i, r, I d): toward the light, its distance and the intensity (W/sr) after attenuation."""
    L, r, d, C_spot = incidence(lights, e, p)
    if r == 0.0:
        return (0.0, 0.0, 1.0), 0.0, (0.0, 0.0, 0.0)
    return L, r, scale(row3(lights.intensity, e), d * C_spot)
