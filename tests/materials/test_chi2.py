"""Chi-square tests of every BSDF sampling routine against its own pdf.

Each case draws directions with a sampling routine and compares their histogram over a
(cos θ, φ) grid with the routine's pdf integrated over each cell (see
:mod:`tests.sampling.sampling_harness`). A routine that samples one density but reports
another (a wrong Jacobian, a missing sin θ, a lobe about the wrong axis) fails. The lights'
sampling routines get the same test in ``tests/lights/test_chi2.py``.
"""
from __future__ import annotations


import numpy as np
import pytest

from inei.materials import pack_materials
from inei.materials import Material, MetallicRoughness, material_from_metallic_roughness

from tests.sampling.sampling_harness import chi_square, eval_bsdf_batch, sample_bsdf_batch

SAMPLES = 400_000
UP = (0.0, 0.0, 1.0)


def _unit(v):
    v = np.asarray(v, float)
    return tuple(float(c) for c in v / np.linalg.norm(v))


def gltf(**factors):
    """A glTF metallic-roughness material (the path tracer's GGX BRDF)."""
    return material_from_metallic_roughness(MetallicRoughness(**factors))


BSDF_CASES = {
    "lambert": (Material(diffuse=0.7), _unit((0.3, 0.2, 0.9))),
    "phong n=20": (Material(diffuse=0.0, specular=0.8, shininess=20, specular_model="phong"), _unit((0.5, 0.1, 0.8))),
    "phong n=2 grazing": (Material(diffuse=0.0, specular=0.8, shininess=2, specular_model="phong"),
                          _unit((0.95, 0.0, 0.15))),
    "blinn n=30": (Material(diffuse=0.0, specular=0.8, shininess=30, specular_model="blinn"), _unit((-0.4, 0.3, 0.8))),
    "blinn n=4 grazing": (Material(diffuse=0.0, specular=0.8, shininess=4, specular_model="blinn"),
                          _unit((0.9, 0.3, 0.1))),
    "diffuse + phong": (Material(diffuse=0.5, specular=0.3, shininess=15, specular_model="phong"), _unit((0.2, 0.6, 0.7))),
    "diffuse + blinn": (Material(diffuse=0.4, specular=0.5, shininess=40, specular_model="blinn"), _unit((0.6, -0.2, 0.7))),
    "back side": (Material(diffuse=0.6, specular=0.4, shininess=10, specular_model="blinn"), _unit((0.2, 0.3, -0.9))),
    "ggx metal rho=0.5": (gltf(base_color=(0.9, 0.6, 0.3), metallic=1.0, roughness=0.5), _unit((0.3, 0.2, 0.9))),
    "ggx metal rho=0.3 grazing": (gltf(base_color=0.8, metallic=1.0, roughness=0.3), _unit((0.9, 0.2, 0.12))),
    "ggx metal rho=1": (gltf(base_color=0.8, metallic=1.0, roughness=1.0), _unit((-0.5, 0.4, 0.7))),
    "ggx dielectric rho=0.6": (gltf(base_color=(0.2, 0.5, 0.8), metallic=0.0, roughness=0.6), _unit((0.4, -0.3, 0.8))),
    "ggx half metal back side": (gltf(base_color=0.7, metallic=0.5, roughness=0.4), _unit((0.2, 0.5, -0.8))),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(BSDF_CASES))
def test_bsdf_sampling_matches_its_pdf(name):
    material, wo = BSDF_CASES[name]
    mats = pack_materials([material])
    u = np.random.default_rng(1).random((SAMPLES, 3))
    directions, weight, pdf, delta = sample_bsdf_batch(mats, 0, UP, UP, wo, u)
    assert not delta.any()

    def density(wi):
        return eval_bsdf_batch(mats, 0, UP, UP, wo, wi)[1]

    result = chi_square(directions, density)
    assert result.passed, f"{name}: {result}"
    # The density integrates to the fraction of samples that were kept
    assert result.integral == pytest.approx(result.accepted_fraction, abs=5e-3), str(result)


def test_bsdf_weight_is_f_cos_over_pdf():
    material = Material(diffuse=(0.5, 0.4, 0.3), specular=0.3, shininess=12, specular_model="phong")
    mats = pack_materials([material])
    wo = _unit((0.3, -0.4, 0.8))
    u = np.random.default_rng(2).random((2000, 3))
    directions, weight, pdf, _ = sample_bsdf_batch(mats, 0, UP, UP, wo, u)
    ok = np.all(np.isfinite(directions), axis=1)
    f, pdf_eval = eval_bsdf_batch(mats, 0, UP, UP, wo, np.ascontiguousarray(directions[ok]))
    np.testing.assert_allclose(pdf[ok], pdf_eval, rtol=1e-9)
    np.testing.assert_allclose(weight[ok], f * directions[ok, 2:3] / pdf_eval[:, None], rtol=1e-9)
