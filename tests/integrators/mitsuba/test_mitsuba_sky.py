"""A diffuse sphere on a diffuse ground under a uniform sky: inei and Mitsuba 3 agree within noise.

The sky is Mitsuba's ``constant`` emitter; the sphere's shadow, its darkening toward the
ground and the light bounced between them all come from interreflection of the sky alone.
"""
import pytest

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=32)
MITSUBA = Budget(passes=16, spp=128)


def test_path_tracer_matches_mitsuba():
    scene = load("sky")
    assert_agree("sky", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA))
