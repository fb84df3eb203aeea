"""The glTF metallic-roughness BRDF of the path tracer: a NumPy twin, closed forms and energy.

The twin below is written from glTF 2.0's appendix B and Walter et al. 2007 (GGX with the
separable Smith term), independently of :mod:`inei.materials.bsdf`; the kernel must agree
with it everywhere. The sampling routine's density is tested in ``test_chi2.py``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from inei.materials import Material, MetallicRoughness, material_from_metallic_roughness, pack_materials
from inei.materials.bsdf import ggx_distribution, sample_visible_normal, smith_masking
from inei.materials.metallic_roughness import MIN_GGX_ALPHA
from inei.materials.table import MIN_GGX_PROBABILITY

from tests.sampling.sampling_harness import eval_bsdf_batch, sample_bsdf_batch

UP = (0.0, 0.0, 1.0)


def gltf(**factors) -> Material:
    return material_from_metallic_roughness(MetallicRoughness(**factors))


def reference_brdf(c, metallic, roughness, wo, wi):
    """f_r (N, 3) of glTF's BRDF for ω_o (3,) and ω_i (N, 3) about n = +z (NumPy, the spec's own form)."""
    c, wo = np.asarray(c, float) * np.ones(3), np.asarray(wo, float)
    wi = np.atleast_2d(np.asarray(wi, float))
    alpha = max(roughness ** 2, MIN_GGX_ALPHA)
    h = (wo + wi) / np.linalg.norm(wo + wi, axis=1, keepdims=True)
    V_dot_H = (h @ wo)[:, None]

    def G1(cos):   # 1 / (1 + Λ), Λ = (√(1 + α² tan²θ) − 1) / 2
        tan2 = (1 - cos ** 2) / cos ** 2
        return 1 / (1 + (np.sqrt(1 + alpha ** 2 * tan2) - 1) / 2)

    D = alpha ** 2 / (math.pi * (h[:, 2] ** 2 * (alpha ** 2 - 1) + 1) ** 2)
    specular = (D * G1(wo[2]) * G1(wi[:, 2]) / (4 * wo[2] * wi[:, 2]))[:, None]
    schlick = lambda F0: F0 + (1 - F0) * (1 - V_dot_H) ** 5     # noqa: E731
    dielectric = (1 - schlick(0.04)) * c / math.pi + schlick(0.04) * specular
    metal = schlick(c) * specular
    f = (1 - metallic) * dielectric + metallic * metal          # glTF: mix(dielectric, metal, metallic)
    return np.where((wi[:, 2:3] > 0) & (wo[2] > 0), f, 0.0)


def reference_albedo(c, metallic, roughness, wo, theta_steps=1200, phi_steps=480):
    """∫ f_r cos θ_i dω_i by the midpoint rule in (θ_i, φ_i)."""
    theta = (np.arange(theta_steps) + 0.5) * (math.pi / 2) / theta_steps
    phi = (np.arange(phi_steps) + 0.5) * 2 * math.pi / phi_steps
    T, P = np.meshgrid(theta, phi, indexing="ij")
    wi = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], axis=-1).reshape(-1, 3)
    weight = (np.cos(T) * np.sin(T)).reshape(-1, 1) * (math.pi / 2 / theta_steps) * (2 * math.pi / phi_steps)
    return (reference_brdf(c, metallic, roughness, wo, wi) * weight).sum(axis=0)


def random_directions(rng, count):
    v = rng.normal(size=(count, 3))
    v[:, 2] = np.abs(v[:, 2])
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize("metallic, roughness", [(1.0, 0.5), (0.0, 0.3), (0.4, 0.8), (1.0, 0.05), (0.0, 1.0)])
def test_kernel_matches_the_reference(metallic, roughness):
    c = (0.9, 0.5, 0.2)
    mats = pack_materials([gltf(base_color=c, metallic=metallic, roughness=roughness)])
    rng = np.random.default_rng(4)
    wo_all, wi_all = random_directions(rng, 40), random_directions(rng, 40)
    for wo, wi in zip(wo_all, wi_all):
        f, _ = eval_bsdf_batch(mats, 0, UP, UP, tuple(wo), wi[None, :])
        np.testing.assert_allclose(f[0], reference_brdf(c, metallic, roughness, wo, wi)[0], rtol=1e-9, atol=1e-12)


def test_brdf_is_reciprocal_and_two_sided():
    mats = pack_materials([gltf(base_color=(0.3, 0.6, 0.9), metallic=0.3, roughness=0.45)])
    wo, wi = (0.3, -0.2, 0.93), (-0.6, 0.1, 0.79)
    wo, wi = (tuple(np.array(v) / np.linalg.norm(v)) for v in (wo, wi))
    f_oi = eval_bsdf_batch(mats, 0, UP, UP, wo, np.array([wi]))[0]
    f_io = eval_bsdf_batch(mats, 0, UP, UP, wi, np.array([wo]))[0]
    np.testing.assert_allclose(f_oi, f_io, rtol=1e-12)
    down = (0.0, 0.0, -1.0)
    flipped = lambda v: (v[0], v[1], -v[2])      # noqa: E731
    f_back = eval_bsdf_batch(mats, 0, UP, UP, flipped(wo), np.array([flipped(wi)]))[0]
    np.testing.assert_allclose(f_back, f_oi, rtol=1e-12)
    assert eval_bsdf_batch(mats, 0, down, down, wo, np.array([flipped(wi)]))[0].max() == 0.0   # through the surface


def test_ggx_distribution_is_normalised():
    # ∫ D(h) cos θ_h dω_h = 1: the projected microfacet area is the macro surface's
    theta = np.linspace(0, math.pi / 2, 8001)
    for alpha in (0.05, 0.3, 1.0):
        D = np.array([ggx_distribution(math.cos(t), alpha) for t in theta])
        integral = np.trapezoid(D * np.cos(theta) * np.sin(theta), theta) * 2 * math.pi
        assert integral == pytest.approx(1.0, rel=1e-3)


def test_smith_masking_closed_forms():
    assert smith_masking(1.0, 0.7) == pytest.approx(1.0)        # seen from above, nothing is hidden
    assert smith_masking(0.5, 1e-6) == pytest.approx(1.0)       # a flat surface hides nothing
    assert smith_masking(1e-6, 0.5) < 1e-3                      # at grazing everything is hidden
    cos, alpha = 0.6, 0.4
    tan2 = (1 - cos ** 2) / cos ** 2
    assert smith_masking(cos, alpha) == pytest.approx(2 / (1 + math.sqrt(1 + alpha ** 2 * tan2)))


def test_visible_normals_are_seen_from_the_viewer():
    rng = np.random.default_rng(5)
    wo = (0.8, 0.0, 0.6)
    for u1, u2 in rng.random((2000, 2)):
        h = sample_visible_normal(wo, 0.5, u1, u2)
        assert abs(np.linalg.norm(h) - 1) < 1e-9
        assert h[2] >= 0 and np.dot(h, wo) >= -1e-9


def albedo(material, cos_theta_o, samples=200_000, seed=3):
    """Mean weight f cos / pdf of sampled directions: the directional albedo, with its error."""
    mats = pack_materials([material])
    wo = (math.sqrt(1 - cos_theta_o ** 2), 0.0, cos_theta_o)
    u = np.random.default_rng(seed).random((samples, 3))
    _, weight, _, _ = sample_bsdf_batch(mats, 0, UP, UP, wo, u)
    return weight.mean(axis=0), weight.std(axis=0) / math.sqrt(samples)


@pytest.mark.parametrize("cos_theta_o", [1.0, 0.5])
def test_smooth_white_metal_reflects_everything(cos_theta_o):
    # ρ = 0.1: F = 1 (c = 1) and G ≈ 1 for a narrow lobe; the sampling weight is F G_1(ω_i) ≈ 1
    value, _ = albedo(gltf(base_color=1.0, metallic=1.0, roughness=0.1), cos_theta_o)
    assert value[0] == pytest.approx(1.0, abs=5e-3)


@pytest.mark.parametrize("roughness", [0.3, 0.6, 1.0])
@pytest.mark.parametrize("cos_theta_o", [1.0, 0.5, 0.1])
def test_white_metals_never_create_energy(roughness, cos_theta_o):
    value, error = albedo(gltf(base_color=1.0, metallic=1.0, roughness=roughness), cos_theta_o)
    assert value.max() <= 1.0 + 4 * error.max()


def test_rough_white_metal_loses_its_multiple_scattering():
    # α = 1 seen head-on: D = 1/π and G_1(ω_i) = 2 cos θ_i / (1 + cos θ_i), so the albedo is
    # (1/4π) ∫ G_1 dω = 1 − ln 2; the rest would need bounces between microfacets
    value, error = albedo(gltf(base_color=1.0, metallic=1.0, roughness=1.0), 1.0)
    assert value[0] == pytest.approx(1.0 - math.log(2.0), abs=4 * error[0] + 1e-3)


@pytest.mark.parametrize("metallic, roughness, cos_theta_o", [
    (1.0, 1.0, 1.0), (1.0, 0.5, 0.3), (0.0, 0.4, 1.0), (0.0, 0.6, 0.1), (0.5, 0.8, 0.6)])
def test_sampled_albedo_is_the_references_integral(metallic, roughness, cos_theta_o):
    # The weights f cos / pdf average to ∫ f cos dω: sampling neither loses nor makes light.
    # A rough white metal keeps only its single scattering (below 1); glTF's dielectric
    # base is weighted by 1 − F(ω_o·h), not by 1 − (the lobe's albedo), so at grazing
    # angles the sum exceeds 1 (the spec's own model, appendix B)
    c = (1.0, 0.7, 0.4)
    value, error = albedo(gltf(base_color=c, metallic=metallic, roughness=roughness), cos_theta_o)
    wo = (math.sqrt(1 - cos_theta_o ** 2), 0.0, cos_theta_o)
    expected = reference_albedo(c, metallic, roughness, wo)
    np.testing.assert_allclose(value, expected, atol=4 * error.max() + 2e-3)


def test_components_are_chosen_by_reflectance():
    mats = pack_materials([gltf(base_color=0.5, metallic=1.0), gltf(base_color=0.5, metallic=0.0),
                           gltf(base_color=0.0, metallic=0.0)])
    assert mats.microfacet[:3].all()
    assert (mats.p_diffuse[0], mats.p_glossy[0]) == (0.0, 1.0)                 # a metal has no base
    assert mats.p_glossy[1] == pytest.approx(max(0.04 / 0.54, MIN_GGX_PROBABILITY))
    assert mats.p_glossy[2] == 1.0                                              # a black base reflects only by F
    assert mats.p_mirror[:3].sum() == mats.p_dielectric[:3].sum() == 0.0
    classic = pack_materials([Material(diffuse=0.5)])
    assert not classic.microfacet.any()
