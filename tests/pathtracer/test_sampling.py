"""Closed-form checks of the warps' building blocks in :mod:`inei.sampling`."""
from __future__ import annotations

import math

import numpy as np

from inei.sampling import sincos_quarter_turn, square_to_uniform_disk_concentric


def test_sincos_quarter_turn_matches_libm():
    for x in np.linspace(-math.pi / 4, math.pi / 4, 2001):
        cos, sin = sincos_quarter_turn(float(x))
        assert abs(cos - math.cos(x)) < 1e-12
        assert abs(sin - math.sin(x)) < 1e-12


def test_concentric_map_is_shirley_chiu():
    """The map without libm equals Shirley and Chiu's formula r (cos φ, sin φ) on a grid."""
    for u1 in np.linspace(0.0, 1.0, 41):
        for u2 in np.linspace(0.0, 1.0, 41):
            a, b = 2 * u1 - 1, 2 * u2 - 1
            if a == 0 and b == 0:
                expected = (0.0, 0.0)
            elif a * a > b * b:
                expected = (a * math.cos(math.pi / 4 * b / a), a * math.sin(math.pi / 4 * b / a))
            else:
                phi = math.pi / 2 - math.pi / 4 * a / b
                expected = (b * math.cos(phi), b * math.sin(phi))
            got = square_to_uniform_disk_concentric(float(u1), float(u2))
            assert np.allclose(got, expected, atol=1e-12), (u1, u2)
