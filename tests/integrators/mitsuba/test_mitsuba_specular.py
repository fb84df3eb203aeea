"""Smooth dielectric (ior 1.5, exact Fresnel) and a coloured perfect mirror against Mitsuba 3.

Mitsuba: ``dielectric`` with ``int_ior = 1.5, ext_ior = 1`` and ``conductor`` with
``material = "none"`` scaled by the mirror colour. Under a uniform sky the caustic under
the glass sphere is found by BSDF sampling alone in both renderers, with little noise.
"""
import pytest

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=32)
MITSUBA = Budget(passes=16, spp=128)


def test_path_tracer_matches_mitsuba():
    scene = load("glass")
    assert_agree("glass", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA))
