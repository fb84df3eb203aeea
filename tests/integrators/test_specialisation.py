"""Only what a scene has is compiled: the path tracer of a scene with one emissive mesh and classic
materials holds no code of textures, media, metallic-roughness rows, or analytic, local or infinite lights.

:mod:`tests.integrators.specialisation_probe` compiles the path tracer for the Cornell box's tables
in a fresh process with numba's cache turned off, and reports which helpers it reached with those
table types: the emissive mesh's sampler and the classic BSDF must be among them (the probe sees
what is compiled), the helpers of the families the scene lacks must not.
"""
import json
import subprocess
import sys

import pytest

from tests.paths import ROOT


@pytest.fixture(scope="module")
def probe():
    done = subprocess.run([sys.executable, "-m", "tests.integrators.specialisation_probe"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_the_tables_have_none_of_the_missing_families(probe):
    assert probe["finite"]
    assert probe["textures"] and all(probe["families"])


@pytest.mark.parametrize("helper", ["inei.lights.mesh.sample", "inei.materials.bsdf.eval_bsdf",
                                    "inei.materials.bsdf.sample_bsdf", "inei.integrators.hit_textures.shadow_blocked"])
def test_the_probe_sees_what_the_kernel_compiles(probe, helper):
    assert probe["reached"][helper]


@pytest.mark.parametrize("helper", ["dispatch.intersect_shape", "dispatch.shape_emission", "dispatch.shape_pdf",
                                    "dispatch._sample_shape", "rect.sample", "dispatch._sample_delta", "point.sample",
                                    "spot.sample", "dispatch._sample_infinite", "dispatch._infinite_emission",
                                    "envmap.sample", "sun.sample", "uniform_sky.sample", "gradient_sky.sample"])
def test_no_light_family_the_scene_lacks_is_compiled(probe, helper):
    assert not probe["reached"][f"inei.lights.{helper}"]


@pytest.mark.parametrize("helper", ["materials.bsdf.eval_metallic_roughness", "materials.bsdf.sample_metallic_roughness",
                                    "integrators.hit_textures.occluded_through_cut_outs"])
def test_no_material_feature_the_scene_lacks_is_compiled(probe, helper):
    assert not probe["reached"][f"inei.{helper}"]
