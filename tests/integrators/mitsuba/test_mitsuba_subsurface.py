"""Subsurface scattering: a random walk in a homogeneous medium inside a dielectric sphere.

Mitsuba renders it as a ``dielectric`` boundary (ext_ior 1) around an interior
``homogeneous`` medium (albedo, σ_t = 1 / mean free path, HG phase with g = anisotropy).
The medium is chromatic (σ_t differs fourfold between red and blue), where Mitsuba's plain
``volpath`` samples distances by one channel and weights the others without MIS: its
per-pixel noise has outliers a hundred times the mean. ``volpathmis``, the same estimator
of the same integral with spectral MIS, is used as the reference for that scene; a grey
medium (one σ_t) is checked against plain ``volpath``.
"""
from dataclasses import replace

import pytest

from inei.materials import Subsurface
from inei.scene.build import SceneObject

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=32)
MITSUBA = Budget(passes=16, spp=128)
GREY_MEAN_FREE_PATH = 0.15


def grey(scene):
    """The scene with every subsurface medium made grey (one σ_t, the same albedo per channel)."""
    objects = []
    for obj in scene.objects:
        materials = []
        for m in obj.mesh.materials:
            if m.subsurface is not None:
                albedo = sum(m.subsurface.albedo) / 3
                m = m.with_(subsurface=Subsurface(albedo=albedo, mean_free_path=GREY_MEAN_FREE_PATH,
                                                  anisotropy=m.subsurface.anisotropy))
            materials.append(m)
        objects.append(SceneObject(mesh=replace(obj.mesh, materials=materials), smooth=obj.smooth, name=obj.name))
    return replace(scene, objects=objects)


@pytest.fixture(scope="module")
def scene():
    return load("subsurface")


def test_chromatic_medium_matches_mitsuba_volpathmis(scene):
    assert_agree("subsurface", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA, integrator="volpathmis"))


def test_grey_medium_matches_mitsuba_volpath(scene):
    scene = grey(scene)
    assert_agree("subsurface_grey", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA, integrator="volpath"))
