"""Analytic area lights (rect, disk, sphere) in inei and Mitsuba 3 agree within noise.

``lights`` keeps a rect and a disk light well away from every surface; ``near_lights``
puts a rect, a disk and a sphere light 0.4 above a ground, where shadow rays toward them
are short: it caught shadow rays aimed from the unoffset point, which their own light
occluded (now aimed from the offset origin at the sampled point, as Mitsuba's spawn_ray_to).
"""
import pytest

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=32)
MITSUBA = Budget(passes=16, spp=128)

@pytest.mark.parametrize("name", ["lights", "near_lights"])
def test_path_tracer_matches_mitsuba(name):
    scene = load(name)
    assert_agree(name, inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA))
