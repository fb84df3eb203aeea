"""The path tracer's BSDF: closed forms, symmetries, and the delta components."""
from __future__ import annotations

import math

import numpy as np
import pytest

from inei.materials.bsdf import (DIELECTRIC_REFLECTION, DIELECTRIC_TRANSMISSION, MIRROR_REFLECTION, blinn_phong_normalisation,
                       eval_bsdf, fresnel_dielectric, phong_normalisation, refract, sample_bsdf)
from inei.materials import Material, Subsurface, pack_materials

from tests.sampling.sampling_harness import eval_bsdf_batch

UP = (0.0, 0.0, 1.0)


def unit(v):
    v = np.asarray(v, float)
    return tuple(float(c) for c in v / np.linalg.norm(v))


def reference_fresnel(cos_i, eta):
    """The textbook unpolarised Fresnel reflectance (Hecht, Optics, eq. 4.34 and 4.40)."""
    sin_t = math.sqrt(max(0.0, 1 - cos_i ** 2)) / eta
    if sin_t >= 1:
        return 1.0
    cos_t = math.sqrt(1 - sin_t ** 2)
    r_s = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    r_p = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    return 0.5 * (r_s ** 2 + r_p ** 2)


# --- Fresnel and Snell ------------------------------------------------------------------------

@pytest.mark.parametrize("eta", [1.33, 1.5, 2.4])
def test_fresnel_at_normal_incidence(eta):
    assert fresnel_dielectric(1.0, eta)[0] == pytest.approx(((eta - 1) / (eta + 1)) ** 2, rel=1e-12)


@pytest.mark.parametrize("eta", [1.5, 1 / 1.5])
@pytest.mark.parametrize("cos_i", [0.05, 0.3, 0.7, 0.99])
def test_fresnel_matches_the_textbook_formula(cos_i, eta):
    assert fresnel_dielectric(cos_i, eta)[0] == pytest.approx(reference_fresnel(cos_i, eta), abs=1e-12)


def test_fresnel_is_the_same_from_both_sides():
    eta = 1.5
    for cos_i in (0.2, 0.5, 0.9):
        F, cos_t = fresnel_dielectric(cos_i, eta)
        assert fresnel_dielectric(cos_t, 1 / eta)[0] == pytest.approx(F, abs=1e-12)


def test_total_internal_reflection():
    critical = math.sqrt(1 - (1 / 1.5) ** 2)           # cos of the critical angle inside glass
    assert fresnel_dielectric(critical * 0.99, 1 / 1.5) == (1.0, 0.0)
    assert fresnel_dielectric(critical * 1.01, 1 / 1.5)[0] < 1.0


def test_refraction_obeys_snell():
    eta = 1.5
    wo = unit((0.6, 0.2, 0.77))
    cos_o = wo[2]
    F, cos_t = fresnel_dielectric(cos_o, eta)
    wt = np.array(refract(wo, UP, eta, cos_o, cos_t))
    assert np.linalg.norm(wt) == pytest.approx(1.0)
    sin_o = math.sqrt(1 - cos_o ** 2)
    sin_t = math.sqrt(1 - wt[2] ** 2)
    assert sin_o == pytest.approx(eta * sin_t, rel=1e-12)
    assert wt[2] < 0
    # in the plane of incidence, on the other side of the normal
    assert np.cross(wo, UP) @ wt == pytest.approx(0.0, abs=1e-12)
    assert wt[0] * wo[0] < 0


# --- lobes ------------------------------------------------------------------------------------

def test_lambert_is_kd_over_pi():
    mats = pack_materials([Material(diffuse=(0.2, 0.5, 0.8))])
    wo, wi = unit((0.1, 0.3, 0.9)), unit((-0.5, 0.2, 0.6))
    f, f_diffuse, pdf = eval_bsdf(mats, 0, UP, UP, wo, wi)
    np.testing.assert_allclose(f, np.array([0.2, 0.5, 0.8]) / math.pi, rtol=1e-12)
    assert f == f_diffuse
    assert pdf == pytest.approx(wi[2] / math.pi)


def test_no_reflection_through_the_surface():
    mats = pack_materials([Material(diffuse=0.8, specular=0.5, shininess=10)])
    f, _, pdf = eval_bsdf(mats, 0, UP, UP, unit((0.1, 0.2, 0.9)), unit((0.3, 0.1, -0.5)))
    assert f == (0.0, 0.0, 0.0) and pdf == 0.0


def test_opaque_surfaces_are_two_sided():
    mats = pack_materials([Material(diffuse=0.6, specular=0.3, shininess=8)])
    wo, wi = unit((0.3, 0.1, 0.8)), unit((-0.2, 0.4, 0.7))
    flip = lambda v: (v[0], v[1], -v[2])  # noqa: E731
    front = eval_bsdf(mats, 0, UP, UP, wo, wi)
    back = eval_bsdf(mats, 0, UP, UP, flip(wo), flip(wi))
    np.testing.assert_allclose(front[0], back[0])
    assert front[2] == pytest.approx(back[2])


@pytest.mark.parametrize("model", ["phong", "blinn"])
def test_glossy_lobes_are_reciprocal(model):
    mats = pack_materials([Material(diffuse=0.3, specular=0.6, shininess=25, specular_model=model)])
    rng = np.random.default_rng(0)
    for _ in range(50):
        wo = unit(rng.normal(size=3) * (1, 1, 0) + (0, 0, 1.2))
        wi = unit(rng.normal(size=3) * (1, 1, 0) + (0, 0, 1.2))
        f_ab = eval_bsdf(mats, 0, UP, UP, wo, wi)[0]
        f_ba = eval_bsdf(mats, 0, UP, UP, wi, wo)[0]
        np.testing.assert_allclose(f_ab, f_ba, rtol=1e-10, atol=1e-14)


def test_phong_peak_is_along_the_mirror_direction():
    n = 30
    mats = pack_materials([Material(diffuse=0.0, specular=1.0, shininess=n, specular_model="phong")])
    wo = unit((0.4, 0.0, 0.8))
    R = (-wo[0], -wo[1], wo[2])
    f = eval_bsdf(mats, 0, UP, UP, wo, R)[0][0]
    assert f == pytest.approx(phong_normalisation(n))


def test_normalisations():
    assert phong_normalisation(0) == pytest.approx(1 / math.pi)
    assert blinn_phong_normalisation(0) == pytest.approx(1 / math.pi)
    assert phong_normalisation(10) == pytest.approx(12 / (2 * math.pi))
    # Blinn-Phong's exact normal-incidence normalisation behaves as (n+6)/(8π), just below
    # the popular (n+8)/(8π)
    for n in (100.0, 1000.0):
        assert blinn_phong_normalisation(n) == pytest.approx((n + 6) / (8 * math.pi), rel=1e-3)
    for n in (1.0, 10.0, 100.0):
        assert blinn_phong_normalisation(n) < (n + 8) / (8 * math.pi)


def test_specular_override_picks_the_lobe():
    material = Material(diffuse=0.0, specular=1.0, shininess=10, specular_model="blinn")
    wo = unit((0.5, 0.0, 0.8))
    wi = unit((-0.2, 0.3, 0.9))
    blinn = eval_bsdf(pack_materials([material]), 0, UP, UP, wo, wi)[0]
    phong = eval_bsdf(pack_materials([material], specular="phong"), 0, UP, UP, wo, wi)[0]
    assert blinn != phong


# --- delta components -------------------------------------------------------------------------

def test_mirror_reflects_exactly():
    mats = pack_materials([Material(diffuse=0.0, mirror=(0.9, 0.8, 0.7))])
    wo = unit((0.3, -0.2, 0.9))
    wi, weight, weight_diffuse, pdf, delta, kind, eta = sample_bsdf(mats, 0, UP, UP, wo, 0.5, 0.3, 0.7)
    assert delta and kind == MIRROR_REFLECTION and eta == 1.0
    np.testing.assert_allclose(wi, (-wo[0], -wo[1], wo[2]), atol=1e-12)
    np.testing.assert_allclose(weight, (0.9, 0.8, 0.7))
    # and eval sees nothing of it (delta components are invisible to light sampling)
    assert eval_bsdf(mats, 0, UP, UP, wo, wi)[2] == 0.0


def test_dielectric_chooses_reflection_with_probability_fresnel():
    mats = pack_materials([Material(diffuse=0.0, transmission=1.0, ior=1.5)])
    wo = unit((0.5, 0.0, 0.6))
    F = fresnel_dielectric(wo[2], 1.5)[0]
    below = sample_bsdf(mats, 0, UP, UP, wo, 0.5, F * 0.99, 0.5)
    above = sample_bsdf(mats, 0, UP, UP, wo, 0.5, F * 1.01 + 0.001, 0.5)
    assert below[5] == DIELECTRIC_REFLECTION and below[3] == pytest.approx(F)
    assert above[5] == DIELECTRIC_TRANSMISSION and above[3] == pytest.approx(1 - F)
    # Entering glass: radiance is compressed by 1/η²; leaving it, expanded by η²
    np.testing.assert_allclose(above[1], 1 / 1.5 ** 2)
    assert above[6] == pytest.approx(1.5)
    inside = sample_bsdf(mats, 0, UP, UP, unit((0.1, 0.0, -0.9)), 0.5, 0.99, 0.5)
    assert inside[5] == DIELECTRIC_TRANSMISSION
    np.testing.assert_allclose(inside[1], 1.5 ** 2)
    assert inside[0][2] > 0   # leaves through the top


def test_subsurface_boundary_is_a_clear_dielectric():
    material = Material(diffuse=0.8, specular=0.5, ior=1.3, subsurface=Subsurface(albedo=0.9, mean_free_path=0.1))
    mats = pack_materials([material])
    wo = unit((0.2, 0.1, 0.9))
    f, _, pdf = eval_bsdf(mats, 0, UP, UP, wo, unit((0.1, 0.2, 0.9)))
    assert pdf == 0.0                                        # no diffuse or glossy lobe
    refracted = sample_bsdf(mats, 0, UP, UP, wo, 0.5, 0.999, 0.5)
    assert refracted[5] == DIELECTRIC_TRANSMISSION
    np.testing.assert_allclose(refracted[1], 1 / 1.3 ** 2)    # K_trans = 1


def test_components_are_chosen_by_albedo():
    material = Material(diffuse=(0.6, 0.6, 0.6), mirror=(0.2, 0.2, 0.2))
    mats = pack_materials([material])
    wo = unit((0.3, 0.0, 0.9))
    u = np.random.default_rng(5).random((20000, 3))
    kinds = [sample_bsdf(mats, 0, UP, UP, wo, *row)[5] for row in u[:4000]]
    mirror_share = np.mean(np.asarray(kinds) == MIRROR_REFLECTION)
    assert mirror_share == pytest.approx(0.25, abs=0.03)


def test_batch_eval_agrees_with_scalar_eval():
    mats = pack_materials([Material(diffuse=0.4, specular=0.4, shininess=7)])
    wo = unit((0.2, 0.5, 0.8))
    wi = np.array([unit((0.1, -0.3, 0.9)), unit((0.7, 0.1, 0.3))])
    f, pdf = eval_bsdf_batch(mats, 0, UP, UP, wo, wi)
    for k in range(2):
        value, _, p = eval_bsdf(mats, 0, UP, UP, wo, tuple(wi[k]))
        np.testing.assert_allclose(f[k], value)
        assert pdf[k] == pytest.approx(p)
