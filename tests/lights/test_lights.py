"""Lights: closed-form irradiance, the unit bridge, environment map lookups, and bad light entries."""
from __future__ import annotations

import math

import numpy as np
import pytest

from inei.lights import (UNIT_BRIDGE_FACTOR, DiskLight, EnvironmentMap, GradientSky, MeshEmitter, RectLight,
                         SphereLight, SunLight, UniformSky, envmap, gradient_sky, pack_lights, rect_axes)
from inei.errors import InputError
from inei.io.envmap import read_envmap
from inei.lights import DirectionalLight, PointLight, SpotLight
from inei.shading import reference
from inei.vecmath import LUMINANCE_WEIGHTS

from tests.paths import ASSETS
from tests.sampling.sampling_harness import sample_emitter_batch

UP = (0.0, 0.0, 1.0)
ORIGIN = (0.0, 0.0, 0.0)
NO_TRIANGLES = np.zeros((0, 3, 3), np.float32)
SAMPLES = 200_000


def irradiance_estimate(em, e=0, ref=ORIGIN, n=UP, triangles=NO_TRIANGLES, seed=0):
    """Monte Carlo E = ∫ L cos θ dω with the emitter's own sampling: mean of L cos / pdf (and its error)."""
    u = np.random.default_rng(seed).random((SAMPLES, 2))
    directions, radiance, pdf, _ = sample_emitter_batch(em, triangles, e, ref, n, u)
    cos = np.nan_to_num(directions @ np.asarray(n))
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.where(pdf[:, None] > 0, radiance * np.maximum(cos, 0)[:, None] / pdf[:, None], 0.0)
    return values.mean(axis=0), values.std(axis=0) / math.sqrt(SAMPLES)


# --- closed forms ---------------------------------------------------------------------------

def test_disk_light_on_axis():
    # E = π L r² / (r² + h²) below the centre of a disk facing down
    r, h, L = 0.5, 1.3, 2.0
    em = pack_lights([DiskLight(position=(0, 0, h), normal=(0, 0, -1), radius=r, radiance=L)])
    estimate, error = irradiance_estimate(em)
    assert estimate[0] == pytest.approx(math.pi * L * r * r / (r * r + h * h), abs=4 * error[0] + 1e-9)


def test_sphere_light_facing():
    # E = π L (r / D)² facing a sphere at distance D
    r, D, L = 0.4, 2.0, 3.0
    em = pack_lights([SphereLight(position=(0, 0, D), radius=r, radiance=L)])
    estimate, error = irradiance_estimate(em)
    assert estimate[0] == pytest.approx(math.pi * L * (r / D) ** 2, abs=4 * error[0])


def test_rect_light_against_area_quadrature():
    light = RectLight(position=(0.3, 0.2, 1.0), normal=(0.2, 0.0, -1.0), size=(0.8, 0.5), radiance=1.5)
    em = pack_lights([light])
    estimate, error = irradiance_estimate(em)
    # E = ∫_A L cos θ cos θ_l / r² dA on a fine grid
    u, v = rect_axes(light.normal)
    g = (np.arange(400) + 0.5) / 400 - 0.5
    points = (np.asarray(light.position) + g[:, None, None] * light.size[0] * u + g[None, :, None] * light.size[1] * v)
    to_point = points.reshape(-1, 3)
    dist2 = np.sum(to_point ** 2, axis=1)
    cos = to_point[:, 2] / np.sqrt(dist2)
    cos_light = -(to_point @ np.asarray(light.normal)) / np.sqrt(dist2)
    exact = 1.5 * np.sum(cos * cos_light / dist2) * light.area / len(to_point)
    assert estimate[0] == pytest.approx(exact, abs=4 * error[0] + 1e-4 * exact)


def test_emissive_mesh_matches_the_same_rect():
    light = RectLight(position=(0.0, 0.1, 1.2), normal=(0.0, 0.0, -1.0), size=(1.0, 0.6), radiance=1.0)
    corners = light.corners()          # counter-clockwise seen from the front (below)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    v0 = corners[faces[:, 0]]
    triangles = np.stack([v0, corners[faces[:, 1]] - v0, corners[faces[:, 2]] - v0], axis=1).astype(np.float32)
    areas = 0.5 * np.linalg.norm(np.cross(triangles[:, 1].astype(float), triangles[:, 2].astype(float)), axis=1)
    mesh = pack_lights([MeshEmitter(np.arange(2), areas, (1.0, 1.0, 1.0))])
    rect = pack_lights([light])
    E_mesh, error_mesh = irradiance_estimate(mesh, triangles=triangles)
    E_rect, error_rect = irradiance_estimate(rect, seed=1)
    assert E_mesh[0] == pytest.approx(E_rect[0], abs=4 * math.hypot(error_mesh[0], error_rect[0]))


def test_one_sided_lights_are_dark_behind():
    em = pack_lights([RectLight(position=(0, 0, 1), normal=(0, 0, 1), size=(1, 1))])
    estimate, _ = irradiance_estimate(em)
    assert estimate[0] == 0.0


def test_uniform_sky_irradiance_is_pi_l():
    em = pack_lights([UniformSky(radiance=(0.5, 1.0, 2.0))])
    estimate, _ = irradiance_estimate(em)
    np.testing.assert_allclose(estimate, math.pi * np.array([0.5, 1.0, 2.0]), rtol=1e-9)  # cosine sampling


def test_sun_irradiance():
    sun = SunLight(direction=(0.0, 0.0, -1.0), angular_diameter=2.0, radiance=1000.0)
    estimate, error = irradiance_estimate(pack_lights([sun]))
    assert estimate[0] == pytest.approx(sun.irradiance[0], rel=1e-4)
    assert sun.irradiance[0] == pytest.approx(1000.0 * math.pi * math.sin(math.radians(1.0)) ** 2)
    assert SunLight.radiance_for_irradiance(5.0, 2.0)[0] * math.pi * math.sin(math.radians(1.0)) ** 2 == pytest.approx(5.0)


def test_gradient_sky_blends_zenith_and_horizon():
    sky = GradientSky(zenith=(0.2, 0.4, 1.0), horizon=(1.0, 0.9, 0.8), ground=(0.1, 0.1, 0.1), up=(0, 1, 0))
    em = pack_lights([sky])
    for d in [(0, 1, 0), (1, 0, 0), (0, -1, 0), tuple(np.array([1, 1, 0]) / math.sqrt(2))]:
        np.testing.assert_allclose(gradient_sky.radiance(em, 0, d), sky.radiance_at(np.asarray(d)), rtol=1e-12)
    np.testing.assert_allclose(gradient_sky.radiance(em, 0, (0.0, 1.0, 0.0)), sky.zenith)
    np.testing.assert_allclose(gradient_sky.radiance(em, 0, (1.0, 0.0, 0.0)), sky.horizon)


# --- the unit bridge -------------------------------------------------------------------------

def test_point_light_matches_the_local_diffuse_term():
    """One point light, physical attenuation: f_r I cos θ / r² = K_diff L_diff cos θ / r² with I = π L_diff."""
    K_diff, L_diff = np.array([0.6, 0.5, 0.3]), np.array([2.0, 1.5, 1.0])
    light = PointLight(position=(0.3, -0.4, 1.5), attenuation="physical", diffuse=tuple(L_diff))
    em = pack_lights([light])
    point, normal = (0.1, 0.2, 0.0), UP
    directions, Li, pdf, distance = sample_emitter_batch(em, NO_TRIANGLES, 0, point, normal, np.full((1, 2), 0.5))
    wi = directions[0]
    path_tracer = (K_diff / math.pi) * Li[0] * (wi @ np.asarray(normal))
    local = reference.diffuse(np.asarray(normal), wi, K_diff, L_diff) * reference.distance_attenuation(
        distance[0], light.attenuation)
    np.testing.assert_allclose(path_tracer, local, rtol=1e-12)
    assert UNIT_BRIDGE_FACTOR == math.pi


def test_spot_and_directional_lights_follow_the_local_model():
    spot = SpotLight(position=(0, 0, 2), direction=(0, 0.2, -1), spot_exponent=8, spot_cutoff=30,
                     attenuation=(0.5, 0.1, 0.05), diffuse=(1, 1, 1))
    sun = DirectionalLight(direction=(0.3, 0.0, -1.0), diffuse=(0.5, 0.5, 0.5))
    em = pack_lights([spot, sun])
    for point in [(0.0, 0.0, 0.0), (0.4, 0.7, 0.0), (1.8, 0.0, 0.0)]:
        d, Li, pdf, distance = sample_emitter_batch(em, NO_TRIANGLES, 0, point, UP, np.full((1, 2), 0.5))
        to_light = -np.asarray(point) + spot.position
        r = np.linalg.norm(to_light)
        C_spot = reference.spot_factor(to_light / r, spot.direction, spot.spot_exponent, spot.cos_cutoff)
        expected = math.pi * C_spot * reference.distance_attenuation(r, spot.attenuation)
        assert Li[0, 0] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        d, Li, pdf, distance = sample_emitter_batch(em, NO_TRIANGLES, 1, point, UP, np.full((1, 2), 0.5))
        np.testing.assert_allclose(d[0], -np.asarray(sun.direction))
        np.testing.assert_allclose(Li[0], math.pi * 0.5)
        assert distance[0] == np.inf


# --- environment maps ------------------------------------------------------------------------

def test_envmap_uses_mitsubas_frame():
    """u = atan2(x, −z)/2π, v = arccos(y)/π; texel (i, j) centred at u = (i + ½)/W, v = j/(H − 1)."""
    height, width = 5, 8
    image = np.zeros((height, width, 3), np.float32)
    image[2, 2] = (1.0, 2.0, 3.0)                        # u = 2.5/8, v = 0.5: the equator, toward ...
    em = pack_lights([EnvironmentMap("synthetic", intensity=2.0, image=image)])
    phi = 2 * math.pi * 2.5 / width
    d = (math.sin(phi), 0.0, -math.cos(phi))              # ... d = (sin φ, cos θ, −sin θ cos φ)
    np.testing.assert_allclose(envmap.radiance(em, 0, d), (2.0, 4.0, 6.0), rtol=1e-6)
    # half a texel away the bilinear weight is one half
    phi = 2 * math.pi * 3.0 / width
    np.testing.assert_allclose(envmap.radiance(em, 0, (math.sin(phi), 0.0, -math.cos(phi))), (1.0, 2.0, 3.0),
                               rtol=1e-6)


def test_envmap_rotation_turns_the_map_about_up():
    image = np.zeros((5, 8, 3), np.float32)
    image[2, 2] = 1.0
    plain = pack_lights([EnvironmentMap("synthetic", image=image)])
    turned = pack_lights([EnvironmentMap("synthetic", image=image, rotation=90.0)])
    phi = 2 * math.pi * 2.5 / 8
    d = np.array([math.sin(phi), 0.0, -math.cos(phi)])
    turn = math.radians(90.0)
    rotated = (math.cos(turn) * d[0] + math.sin(turn) * d[2], 0.0, -math.sin(turn) * d[0] + math.cos(turn) * d[2])
    assert envmap.radiance(turned, 0, rotated)[0] == pytest.approx(envmap.radiance(plain, 0, tuple(d))[0])


@pytest.mark.slow
def _mis_irradiance(em, n, seed=0):
    """E = ∫ L cos θ dω as the path tracer estimates it: one light sample and one cosine-weighted
    sample, each weighted by the power heuristic against the other's density."""
    from tests.sampling.sampling_harness import emitter_pdf_batch

    rng = np.random.default_rng(seed)
    directions, radiance, pdf, _ = sample_emitter_batch(em, NO_TRIANGLES, 0, ORIGIN, n, rng.random((SAMPLES, 2)))
    cos = np.maximum(directions @ np.asarray(n), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        w = pdf ** 2 / (pdf ** 2 + (cos / math.pi) ** 2)
        light = np.where(pdf[:, None] > 0, radiance * (cos * w / pdf)[:, None], 0.0)
    u1, u2 = rng.random(SAMPLES), rng.random(SAMPLES)      # cosine-weighted about n = +y
    r, phi = np.sqrt(u1), 2 * math.pi * u2
    cosine_directions = np.stack([r * np.cos(phi), np.sqrt(1 - u1), r * np.sin(phi)], axis=1)
    light_pdf = emitter_pdf_batch(em, NO_TRIANGLES, np.zeros(0, np.int64), 0, ORIGIN, n, cosine_directions)
    cos_b = cosine_directions[:, 1]
    radiance_b = np.array([envmap.radiance(em, 0, tuple(d)) for d in cosine_directions[:20000]])
    p_b = cos_b[:20000] / math.pi
    w_b = p_b ** 2 / (p_b ** 2 + light_pdf[:20000] ** 2)
    bsdf = radiance_b * (cos_b[:20000] * w_b / p_b)[:, None]
    return light.mean(axis=0) + bsdf.mean(axis=0)


def _envmap_irradiance_by_quadrature(em):
    """E = ∫ L cos dω by quadrature over a fine (θ, φ) grid of bilinear lookups (normal +y)."""
    theta = (np.arange(600) + 0.5) / 600 * (math.pi / 2)
    phi = (np.arange(1200) + 0.5) / 1200 * 2 * math.pi
    T, P = np.meshgrid(theta, phi, indexing="ij")
    directions = np.stack([np.sin(T) * np.sin(P), np.cos(T), -np.sin(T) * np.cos(P)], axis=-1).reshape(-1, 3)
    radiance = np.array([envmap.radiance(em, 0, tuple(d)) for d in directions[::97]])
    weights = (np.cos(T) * np.sin(T)).reshape(-1)[::97]
    return (radiance * weights[:, None]).mean(axis=0) * (math.pi / 2) * 2 * math.pi


def test_envmap_importance_sampling_is_unbiased(monkeypatch):
    """Sampling ∝ the map's own luminance covers every direction the map lights: alone, it is unbiased."""
    image = read_envmap(ASSETS / "mitsuba-data/docs/scenes/principled_blend_creation/envmap.hdr")
    plain_tables = envmap.tables
    monkeypatch.setattr(envmap, "tables", lambda image: plain_tables(image, compensate=False))
    em = pack_lights([EnvironmentMap("envmap.hdr", intensity=0.5, rotation=20.0, image=image)])
    estimate, error = irradiance_estimate(em, n=(0.0, 1.0, 0.0))
    np.testing.assert_allclose(estimate, _envmap_irradiance_by_quadrature(em), rtol=0.03)


def test_compensated_envmap_sampling_is_unbiased_with_mis_and_lowers_the_variance():
    """MIS compensation: light samples follow max(Y − Ȳ, 0), which leaves the map's even part to BSDF
    sampling; the MIS pair is unbiased, and the light samples alone now miss that part."""
    image = read_envmap(ASSETS / "mitsuba-data/docs/scenes/principled_blend_creation/envmap.hdr")
    em = pack_lights([EnvironmentMap("envmap.hdr", intensity=0.5, rotation=20.0, image=image)])
    exact = _envmap_irradiance_by_quadrature(em)
    np.testing.assert_allclose(_mis_irradiance(em, (0.0, 1.0, 0.0)), exact, rtol=0.03)
    alone, _ = irradiance_estimate(em, n=(0.0, 1.0, 0.0))
    assert np.all(alone < 0.97 * exact)
    texels, sampled, *_ = envmap.tables(image)
    luminance = texels.astype(np.float64) @ np.array(LUMINANCE_WEIGHTS)
    assert (sampled == 0).mean() > 0.3 and np.all(sampled <= luminance + 1e-3)


# --- scene files ------------------------------------------------------------------------------

SCENE = """
[camera]
resolution = [8, 8]
[render]
integrator = "path"
[[objects]]
primitive = "sphere"
[[lights]]
{light}
"""


@pytest.mark.parametrize("light, field, problem", [
    ('type = "rect"\nposition = [0, 2, 0]\nsize = [1, 0]', "lights[0].size", "zero area"),
    ('type = "disk"\nposition = [0, 2, 0]\nradius = 0', "lights[0].radius", "zero area"),
    ('type = "sphere"\nposition = [0, 2, 0]\nradius = -1', "lights[0].radius", "zero area"),
    ('type = "sky"\nradiance = [1, -1, 1]', "lights[0].radiance", ">= 0"),
    ('type = "envmap"\npath = "nowhere.hdr"', "lights[0].path", "not found"),
    ('type = "envmap"\npath = "broken.hdr"', "lights[0].path", "corrupt"),
    ('type = "envmap"\npath = "broken.exr"', "lights[0].path", "OpenEXR"),
])
def test_bad_lights_name_the_field(tmp_path, light, field, problem):
    from inei import load_scene

    (tmp_path / "broken.hdr").write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 16\n\x02\x02\x00")
    (tmp_path / "broken.exr").write_bytes(b"not an exr file")
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(light=light))
    with pytest.raises(InputError) as error:
        load_scene(path)
    assert error.value.field == field
    assert problem in error.value.problem
    assert str(path) == error.value.file


def test_sun_irradiance_in_a_scene_file(tmp_path):
    from inei import load_scene

    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(light='type = "sun"\ndirection = [0, -1, 0]\nirradiance = 3\nangular_diameter = 1'))
    sun = load_scene(path).emitters[0]
    np.testing.assert_allclose(sun.irradiance, 3.0)
