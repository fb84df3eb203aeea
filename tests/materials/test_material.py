"""Material and Subsurface refuse what the scene file refuses (the same checks, inei.limits)."""
from __future__ import annotations

import math

import pytest

from inei.errors import InputError
from inei.limits import MAX_IOR, MIN_IOR
from inei.materials import Material, Subsurface
from inei.materials.table import pack_materials


@pytest.mark.parametrize("parameters, field", [
    (dict(diffuse=-1), "diffuse"), (dict(ambient=math.nan), "ambient"), (dict(specular=1e300), "specular"),
    (dict(emission=math.inf), "emission"), (dict(mirror=-0.1), "mirror"), (dict(transmission=(1, 1, -1)), "transmission"),
    (dict(shininess=-3), "shininess"), (dict(shininess=math.inf), "shininess"), (dict(ior=0), "ior"),
    (dict(ior=1e-300), "ior"), (dict(ior=1e300), "ior"), (dict(ior=math.nan), "ior"),
    (dict(specular_model="cook"), "specular_model"),
])
def test_material_refuses_like_the_scene_file(parameters, field):
    with pytest.raises(InputError) as error:
        Material(**parameters)
    assert error.value.field == field


@pytest.mark.parametrize("parameters, field", [
    (dict(albedo=1.5), "albedo"), (dict(mean_free_path=0), "mean_free_path"),
    (dict(mean_free_path=math.inf), "mean_free_path"), (dict(anisotropy=math.nan), "anisotropy"),
])
def test_subsurface_refuses_bad_parameters(parameters, field):
    with pytest.raises(InputError) as error:
        Subsurface(**parameters)
    assert error.value.field == field


@pytest.mark.parametrize("ior, packed", [(1e-300, MIN_IOR), (1e300, MAX_IOR), (math.nan, 1.0), (1.5, 1.5)])
def test_the_kernels_see_ior_within_its_range_whatever_a_material_holds(ior, packed):
    glass = Material(transmission=1.0, ior=1.5)
    object.__setattr__(glass, "ior", ior)          # bypassing the checks
    assert pack_materials([glass]).ior[0] == packed
