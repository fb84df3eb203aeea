"""White furnace tests: under a uniform sky, a scene that neither absorbs nor emits is invisible.

If every surface reflects (or transmits) all light, the radiance leaving every point in
every direction equals the sky's radiance L, so the whole image must be L: any energy the
integrator loses or creates shows up as a darker or brighter object.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from inei import load_scene
from inei.materials import pack_materials
from inei.integrators.path import render_path
from inei.materials import Material

from tests.sampling.sampling_harness import sample_bsdf_batch

SKY = 0.8

FURNACE = """
[camera]
position = [0, 0.3, 4]
look_at = [0, 0, 0]
fov = 40
resolution = [24, 24]

[render]
integrator = "path"
max_depth = {depth}

[materials.object]
{material}

[[lights]]
type = "sky"
radiance = {sky}

[[objects]]
primitive = "sphere"
radius = 1
segments = 24
rings = 12
normals = "flat"
material = "object"
{extra}
"""


def furnace(tmp_path, material: str, depth: int = 1000, extra: str = ""):
    path = tmp_path / "furnace.toml"
    path.write_text(FURNACE.format(material=material, sky=SKY, depth=depth, extra=extra))
    return load_scene(path)


def test_white_lambert_sphere_is_exactly_the_sky(tmp_path):
    # With cosine sky sampling, both MIS strategies see weight ½ and the sphere is convex:
    # every sample returns exactly L.
    image = render_path(furnace(tmp_path, "diffuse = 1.0"), spp=4).image
    np.testing.assert_allclose(image, SKY, rtol=1e-5)


def test_white_scene_with_interreflection_is_the_sky(tmp_path):
    # A box beside the sphere: light bounces between them, yet nothing is lost
    box = """
[[objects]]
primitive = "box"
size = [0.8, 0.8, 0.8]
translate = [1.2, -0.6, -0.5]
material = "object"
"""
    image = render_path(furnace(tmp_path, "diffuse = 1.0", extra=box), spp=64).image
    assert image.mean() == pytest.approx(SKY, rel=0.01)
    assert np.abs(image - SKY).max() < 0.15


@pytest.mark.parametrize("material", [
    "diffuse = 0.0\ntransmission = 1.0\nior = 1.5",                       # glass
    "diffuse = 0.0\nmirror = 1.0",                                         # mirror
    "ior = 1.3\nsubsurface = {albedo = 1.0, mean_free_path = 0.2, anisotropy = 0.4}",  # lossless medium
])
def test_lossless_materials_vanish(tmp_path, material):
    # Random walks are long and Russian roulette makes their weights heavy-tailed: average
    # two seeds of 64 samples per pixel
    scene = furnace(tmp_path, material)
    mean = np.mean([render_path(scene, spp=64, seed=seed).image.mean() for seed in (1, 2)])
    assert mean == pytest.approx(SKY, rel=0.01)


def test_absorbing_materials_darken(tmp_path):
    image = render_path(furnace(tmp_path, "diffuse = 0.5"), spp=8).image
    centre = image[10:14, 10:14].mean()
    assert 0.3 * SKY < centre < 0.7 * SKY


# --- the lobes on their own ----------------------------------------------------------------

def albedo(material, cos_theta_o, samples=200_000):
    """Mean weight f cos / pdf of sampled directions: the directional albedo, with its error."""
    mats = pack_materials([material])
    wo = (math.sqrt(1 - cos_theta_o ** 2), 0.0, cos_theta_o)
    u = np.random.default_rng(3).random((samples, 3))
    _, weight, _, _ = sample_bsdf_batch(mats, 0, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0), wo, u)
    return weight[:, 0].mean(), weight[:, 0].std() / math.sqrt(samples)


@pytest.mark.parametrize("model", ["phong", "blinn"])
@pytest.mark.parametrize("shininess", [1, 10, 100])
def test_white_lobes_reflect_everything_at_normal_incidence(model, shininess):
    lobe = Material(diffuse=0.0, specular=1.0, shininess=shininess, specular_model=model)
    value, error = albedo(lobe, 1.0)
    assert value == pytest.approx(1.0, abs=max(4 * error, 2e-3))


@pytest.mark.parametrize("model", ["phong", "blinn"])
@pytest.mark.parametrize("cos_theta_o", [0.9, 0.5, 0.1])
def test_lobes_never_create_energy(model, cos_theta_o):
    lobe = Material(diffuse=0.0, specular=1.0, shininess=20, specular_model=model)
    value, error = albedo(lobe, cos_theta_o)
    assert value <= 1.0 + 4 * error


def test_white_lambert_albedo_is_one_at_every_angle():
    for cos_theta_o in (1.0, 0.5, 0.05):
        value, error = albedo(Material(diffuse=1.0), cos_theta_o)
        assert value == pytest.approx(1.0, abs=1e-9)   # cosine sampling: weight K_diff exactly


def test_diffuse_plus_lobe_albedos_add():
    combined = Material(diffuse=0.4, specular=0.5, shininess=30, specular_model="phong")
    value, error = albedo(combined, 1.0)
    assert value == pytest.approx(0.9, abs=4 * error + 2e-3)


# --- glTF metallic-roughness (GGX) -----------------------------------------------------------

def with_gltf_material(scene, **factors):
    """``scene`` with every object's material replaced by a glTF metallic-roughness one."""
    from dataclasses import replace

    from inei.materials import MetallicRoughness, material_from_metallic_roughness

    material = material_from_metallic_roughness(MetallicRoughness(**factors), name="gltf")
    scene.objects = [replace(o, mesh=replace(o.mesh, materials=[material] * len(o.mesh.materials)))
                     for o in scene.objects]
    return scene


def test_smooth_white_metal_sphere_vanishes(tmp_path):
    # F = 1 and G ≈ 1 at ρ = 0.1: the path tracer's GGX path reflects the sky it sees
    scene = with_gltf_material(furnace(tmp_path, "diffuse = 1.0"), base_color=1.0, metallic=1.0, roughness=0.1)
    image = render_path(scene, spp=32).image
    assert image.mean() == pytest.approx(SKY, rel=0.01)


def test_rough_white_metal_sphere_keeps_its_single_scattering_albedo(tmp_path):
    # α = 1 seen head-on: D = 1/π and G_1(ω_i) = 2 cos θ_i / (1 + cos θ_i), so the albedo
    # is (1/4π) ∫ G_1 dω = 1 − ln 2 ≈ 0.307; the rest is light that single-scattering GGX loses
    scene = with_gltf_material(furnace(tmp_path, "diffuse = 1.0"), base_color=1.0, metallic=1.0, roughness=1.0)
    centre = render_path(scene, spp=64).image[10:14, 10:14].mean()
    assert centre == pytest.approx((1.0 - math.log(2.0)) * SKY, rel=0.05)
