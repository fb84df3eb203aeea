"""What the lecture's three lights share: the colours L_amb, L_diff, L_spec and the unit bridge.

Every local light has ``ambient``, ``diffuse`` and ``specular`` colours (L_amb, L_diff,
L_spec in the lecture), linear RGB, each in [0, ``inei.limits.MAX_LIGHT_COLOUR``].

The unit bridge. The local model's diffuse term of a point light is
I_diff = K_diff L_diff cos θ · d(r); the path tracer's is f_r I cos θ d(r) with the
Lambert f_r = K_diff / π. They agree when the point light's intensity is I = π L_diff:
a local light of diffuse colour L_diff has intensity π L_diff W/sr in the path tracer (a
directional light: irradiance π L_diff W/m²). The distance attenuation d is kept as given;
the ``physical`` preset (0, 0, 1) is the inverse-square law. The lights' ambient and
specular colours are not used by the path tracer.
"""
from __future__ import annotations

import math

import numpy as np

from ..limits import MAX_LIGHT_COLOUR, bounded_rgb

UNIT_BRIDGE_FACTOR = math.pi
"""A local light of diffuse colour L_diff has intensity (irradiance) π L_diff in the path tracer."""

COLOUR_NAMES = ("ambient", "diffuse", "specular")


def check_colours(light) -> None:
    """Replace a frozen light's ambient, diffuse and specular by checked RGB triples in [0, MAX_LIGHT_COLOUR]."""
    for name in COLOUR_NAMES:
        object.__setattr__(light, name, bounded_rgb(getattr(light, name), name, MAX_LIGHT_COLOUR))


def pack_colours(light, rows, e: int) -> None:
    """Write L_amb, L_diff, L_spec into row ``e``."""
    rows.ambient[e] = light.ambient
    rows.diffuse[e] = light.diffuse
    rows.specular[e] = light.specular


def bridged(diffuse) -> np.ndarray:
    """π L_diff: the path tracer's intensity (point, spot) or irradiance (directional) of L_diff."""
    return UNIT_BRIDGE_FACTOR * np.asarray(diffuse, float)
