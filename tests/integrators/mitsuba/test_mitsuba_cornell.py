"""The Cornell box (McGuire's OBJ, its ceiling light) in inei and Mitsuba 3 agree within noise.

The first two tests check the harness on this very scene with Mitsuba alone: two independent
Mitsuba renders agree, and a light 3% brighter is caught, so a pass below means something.
"""
from dataclasses import replace

import pytest

from inei.scene.build import SceneObject

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes
from tests.oracles.mitsuba.stats import compare

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=64)
MITSUBA = Budget(passes=16, spp=128)
MITSUBA_CHECK = Budget(passes=16, spp=64)   # the harness checks: as noisy as inei's side


def scaled_emission(scene, factor):
    """The scene with every emissive material's emission multiplied by ``factor``."""
    objects = []
    for obj in scene.objects:
        materials = [m.with_(emission=tuple(factor * c for c in m.emission)) for m in obj.mesh.materials]
        objects.append(SceneObject(mesh=replace(obj.mesh, materials=materials), smooth=obj.smooth, name=obj.name))
    return replace(scene, objects=objects)


@pytest.fixture(scope="module")
def scene():
    return load("cornell")


@pytest.fixture(scope="module")
def reference(scene):
    return mitsuba_passes(scene, MITSUBA)


def test_harness_accepts_mitsuba_against_itself(scene, reference):
    other = mitsuba_passes(scene, MITSUBA_CHECK, first_seed=50_000)
    result = compare(other, reference)
    assert result.passed, result.report(("mitsuba", "mitsuba"))


def test_harness_catches_a_three_percent_brighter_light(scene, reference):
    brighter = mitsuba_passes(scaled_emission(scene, 1.03), MITSUBA_CHECK, first_seed=60_000)
    result = compare(brighter, reference)
    assert not result.mean_passed and not result.regions_passed, result.report(("brighter", "mitsuba"))


def test_path_tracer_matches_mitsuba(scene, reference):
    assert_agree("cornell", inei_passes(scene, INEI), reference)
