"""glTF metals (the path tracer's GGX BRDF) against Mitsuba 3's ``principled`` BSDF.

Two spheres, a rough gold (ρ = 0.5) and a smoother steel (ρ = 0.2), on a diffuse ground
under a uniform sky and a rect light: the sky tests the visible-normal sampling, the rect
light next-event estimation with the BRDF's value and MIS with its density. With
``metallic = 1`` Mitsuba's ``principled`` is the same BRDF (GGX, separable Smith, Schlick
Fresnel with F0 = base colour); a dielectric base is not (tests/oracles/mitsuba).
"""
from dataclasses import replace

import pytest

from inei.materials import MetallicRoughness, material_from_metallic_roughness

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=32)
MITSUBA = Budget(passes=16, spp=128)

METALS = {
    "gold": MetallicRoughness(base_color=(1.0, 0.78, 0.34), metallic=1.0, roughness=0.5),
    "steel": MetallicRoughness(base_color=(0.56, 0.57, 0.58), metallic=1.0, roughness=0.2),
}


def with_metals(scene):
    """The scene with its placeholder materials ``gold`` and ``steel`` replaced by glTF metals."""
    def convert(material):
        if material.name in METALS:
            return material_from_metallic_roughness(METALS[material.name], name=material.name)
        return material

    scene.objects = [replace(o, mesh=replace(o.mesh, materials=[convert(m) for m in o.mesh.materials]))
                     for o in scene.objects]
    return scene


def test_path_tracer_matches_mitsuba():
    scene = with_metals(load("gltf_metal"))
    assert sum(m.metallic_roughness is not None for o in scene.objects for m in o.mesh.materials) == 2
    assert_agree("gltf_metal", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA))
