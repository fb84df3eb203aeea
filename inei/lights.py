"""Light types of the local model: directional, point and spot.

Every light has ``ambient``, ``diffuse`` and ``specular`` colours (L_amb, L_diff, L_spec in
the lecture), linear RGB. Positional lights carry the distance attenuation coefficients
``attenuation = (constant, linear, quadratic)`` = (s_c, s_l, s_q), giving
``d = 1 / (s_c + s_l r + s_q r²)``. The spot cutoff is given in degrees (OpenGL's
``GL_SPOT_CUTOFF``; 180 means no cutoff) and used as its cosine inside.

Area and sky lights of the path tracer live in :mod:`inei.emitters`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union


from .vecmath import RGB, as_rgb, as_vector

ATTENUATION_PRESETS: dict[str, tuple[float, float, float]] = {
    "constant": (1.0, 0.0, 0.0),
    "inverse": (0.0, 1.0, 0.0),
    "physical": (0.0, 0.0, 1.0),
}

NO_CUTOFF_DEGREES = 180.0


def as_attenuation(value) -> tuple[float, float, float]:
    """(s_c, s_l, s_q) from a preset name or a triple; all >= 0 and not all zero."""
    if isinstance(value, str):
        if value not in ATTENUATION_PRESETS:
            raise ValueError(f"attenuation preset must be one of {sorted(ATTENUATION_PRESETS)}, got {value!r}")
        return ATTENUATION_PRESETS[value]
    coefficients = as_vector(value, "attenuation")
    if any(c < 0 for c in coefficients):
        raise ValueError(f"attenuation coefficients must be >= 0, got {value!r}")
    if not any(coefficients):
        raise ValueError("attenuation coefficients must not all be zero")
    return coefficients


def _colours(light) -> None:
    for colour in ("ambient", "diffuse", "specular"):
        rgb = as_rgb(getattr(light, colour), colour)
        if any(c < 0 for c in rgb):
            raise ValueError(f"{colour} must be >= 0, got {rgb!r}")
        object.__setattr__(light, colour, rgb)


@dataclass(frozen=True)
class DirectionalLight:
    """A parallel light; ``direction`` is the way the light travels (L = -direction)."""

    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "direction", as_vector(self.direction, "direction", unit=True))
        _colours(self)


@dataclass(frozen=True)
class PointLight:
    """A point light at ``position`` with distance attenuation (s_c, s_l, s_q)."""

    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    attenuation: tuple[float, float, float] = ATTENUATION_PRESETS["constant"]
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "position", as_vector(self.position, "position"))
        object.__setattr__(self, "attenuation", as_attenuation(self.attenuation))
        _colours(self)


@dataclass(frozen=True)
class SpotLight:
    """A spot light: a point light whose intensity falls off away from ``direction``.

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
        if not math.isfinite(self.spot_exponent) or self.spot_exponent < 0:
            raise ValueError(f"spot_exponent must be >= 0, got {self.spot_exponent!r}")
        cutoff = float(self.spot_cutoff)
        if not (0.0 <= cutoff <= 90.0 or cutoff == NO_CUTOFF_DEGREES):
            raise ValueError(f"spot_cutoff must lie in [0, 90] degrees or be 180, got {self.spot_cutoff!r}")
        object.__setattr__(self, "spot_exponent", float(self.spot_exponent))
        object.__setattr__(self, "spot_cutoff", cutoff)
        _colours(self)

    @property
    def cos_cutoff(self) -> float:
        """cos(spot_cutoff); -1 when there is no cone."""
        return -1.0 if self.spot_cutoff == NO_CUTOFF_DEGREES else math.cos(math.radians(self.spot_cutoff))


LocalLight = Union[DirectionalLight, PointLight, SpotLight]
