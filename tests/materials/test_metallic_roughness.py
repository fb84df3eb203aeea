"""The documented rule from metallic-roughness to the classic material."""
import numpy as np
import pytest

from inei.materials import MetallicRoughness, classic_from_metallic_roughness, material_from_metallic_roughness
from inei.materials.metallic_roughness import MIN_ALPHA


@pytest.mark.parametrize("metallic", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("roughness", [0.05, 0.5, 1.0])
def test_the_rule(metallic, roughness):
    c = np.array([0.9, 0.5, 0.1])
    terms = classic_from_metallic_roughness(MetallicRoughness(base_color=tuple(c), metallic=metallic,
                                                              roughness=roughness, emissive=(0.0, 2.0, 0.0)))
    assert np.allclose(terms.diffuse, (1 - metallic) * c)
    assert np.allclose(terms.specular, 0.04 * (1 - metallic) + metallic * c)
    alpha = max(roughness ** 2, MIN_ALPHA)
    assert terms.shininess == pytest.approx(2 / alpha ** 2 - 2)
    assert terms.emission == (0.0, 2.0, 0.0)


def test_a_dielectric_keeps_its_colour_in_the_diffuse_term_and_a_metal_in_the_specular():
    dielectric = material_from_metallic_roughness(MetallicRoughness(base_color=(1, 0, 0), metallic=0.0))
    metal = material_from_metallic_roughness(MetallicRoughness(base_color=(1, 0, 0), metallic=1.0))
    assert dielectric.diffuse == (1, 0, 0) and dielectric.specular == pytest.approx((0.04,) * 3)
    assert metal.diffuse == (0, 0, 0) and metal.specular == (1, 0, 0)
    assert metal.specular_model == "blinn" and metal.metallic_roughness.metallic == 1.0


def test_factors_outside_0_1_are_refused():
    with pytest.raises(ValueError, match="metallic"):
        MetallicRoughness(metallic=1.5)
