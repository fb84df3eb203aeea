"""A spot light: a point light whose light falls off away from its axis, C_spot = max(−L·L_dir, 0)^s_exp.

C_spot applies inside the cone of half-angle ``spot_cutoff`` degrees and is 0 outside;
``spot_cutoff = 180`` means no cone (OpenGL's ``GL_SPOT_CUTOFF``). The cutoff is given
in degrees and used as its cosine inside. ``cone_falloff = "smooth"`` replaces the power by
KHR_lights_punctual's smooth cone from ``inner_cone`` to ``spot_cutoff`` (the outer cone).
"""
from __future__ import annotations

import math
from dataclasses import dataclass


from ..errors import InputError
from ..inlined import inlined
from ..limits import MAX_EXPONENT, bounded_number
from ..vecmath import RGB, FASTMATH, as_vector, dot, row3, scale
from . import point
from .falloff import ATTENUATION_PRESETS, CONE_MODELS, NO_CONE, as_model, cone_factor_of
from .kinds import SPOT

NO_CUTOFF_DEGREES = 180.0
MAX_CONE_DEGREES = 90.0


@dataclass(frozen=True)
class SpotLight:
    """A spot light at ``position`` shining along ``direction``.

    ``C_spot = max(-L·L_dir, 0)^spot_exponent`` inside the cone of half-angle
    ``spot_cutoff`` degrees, 0 outside; ``spot_cutoff = 180`` means no cone. With
    ``cone_falloff = "smooth"``, C_spot rises smoothly from 0 at ``spot_cutoff`` (the outer
    cone) to 1 at ``inner_cone`` degrees (:func:`~.falloff.smooth_cone_factor`). The distance
    falloff is a point light's (``distance_falloff``, ``range``).
    """

    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    spot_exponent: float = 0.0
    spot_cutoff: float = NO_CUTOFF_DEGREES
    attenuation: tuple[float, float, float] = ATTENUATION_PRESETS["constant"]
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)
    distance_falloff: str = "lecture"
    range: float = math.inf
    cone_falloff: str = "lecture"
    inner_cone: float = 0.0

    def __post_init__(self):
        point.PointLight.__post_init__(self)    # position, attenuation, distance falloff and colours
        object.__setattr__(self, "direction", as_vector(self.direction, "direction", unit=True))
        object.__setattr__(self, "cone_falloff", as_model(self.cone_falloff, CONE_MODELS, "cone_falloff"))
        exponent = bounded_number(self.spot_exponent, "spot_exponent", 0.0, MAX_EXPONENT)
        cutoff = float(self.spot_cutoff)
        if not (0.0 <= cutoff <= MAX_CONE_DEGREES or cutoff == NO_CUTOFF_DEGREES):
            raise InputError(None, "spot_cutoff", f"must lie in [0, 90] degrees or be 180, got {self.spot_cutoff!r}")
        object.__setattr__(self, "spot_exponent", exponent)
        object.__setattr__(self, "spot_cutoff", cutoff)
        inner = float(self.inner_cone)
        if self.cone_falloff == "smooth":
            if cutoff > MAX_CONE_DEGREES:
                raise InputError(None, "spot_cutoff", "a smooth cone needs an outer cone of at most 90 degrees")
            if not 0.0 <= inner < cutoff:
                raise InputError(None, "inner_cone", f"must lie in [0, spot_cutoff) degrees, got {self.inner_cone!r}")
        object.__setattr__(self, "inner_cone", inner)

    @property
    def cos_inner(self) -> float:
        """cos(inner_cone): where the smooth cone reaches 1."""
        return math.cos(math.radians(self.inner_cone))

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
    rows.cone_model[e] = CONE_MODELS[light.cone_falloff]
    rows.cos_inner[e] = light.cos_inner


@inlined(fastmath=FASTMATH)
def incidence(lights, e, p):
    """(L, r, d, C_spot) at point ``p``: as a point light's, with C_spot of its cone model."""
    L, r, d, _ = point.incidence(lights, e, p)
    C_spot = cone_factor_of(lights, e, -dot(L, row3(lights.direction, e)))
    return L, r, d, C_spot


@inlined(fastmath=FASTMATH)
def sample(lights, e, p):
    """(ω_i, r, I d C_spot): toward the light, its distance and the intensity (W/sr) after both factors."""
    L, r, d, C_spot = incidence(lights, e, p)
    if r == 0.0:
        return (0.0, 0.0, 1.0), 0.0, (0.0, 0.0, 0.0)
    return L, r, scale(row3(lights.intensity, e), d * C_spot)


