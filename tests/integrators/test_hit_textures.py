"""Textures in the path tracer: closed forms (texels seen directly, cut-outs, constant textures,
normal maps) and the textured models against their stored high-spp references."""
import numpy as np
import pytest

import inei
from inei.camera import Camera
from inei.geometry.mesh import TriangleMesh
from inei.materials import Material, MaterialTextures, MetallicRoughness, TextureRef, material_from_metallic_roughness
from inei.scene.build import RenderSettings, Scene, SceneObject
from inei.textures import srgb_to_linear, texture_image

from tests.integrators import textured
from tests.oracles.mitsuba.stats import compare, pass_statistics

HEAD_ON = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=20, width=8, height=8)
DIRECT_ONLY = 2         # max_depth: camera segment and one shadow ray
EMISSION_ONLY = 1


def quad(material, half_size=2.0, z=0.0):
    """A square at height z facing +z with UVs over it once (u along +x, v along +y)."""
    h = half_size
    positions = np.array([[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]], float)
    uvs = (positions[:, :2] + h) / (2 * h)
    return TriangleMesh(positions, [[0, 1, 2], [0, 2, 3]], np.tile([0, 0, 1.0], (4, 1)), uvs, materials=[material])


def texture(pixels, colour_space="srgb", **sampler):
    return TextureRef("test", colour_space=colour_space, image=texture_image(np.asarray(pixels, np.uint8),
                                                                             colour_space), **sampler)


def path_render(meshes, camera=HEAD_ON, lights=(), spp=4, seed=1, **settings):
    scene = Scene(camera=camera, settings=RenderSettings(integrator="path", spp=spp, seed=seed, **settings),
                  lights=list(lights), objects=[SceneObject(mesh) for mesh in meshes])
    return inei.render(scene).image.astype(np.float64)


QUADRANTS = np.array([[[200, 40, 90], [20, 180, 60]], [[90, 90, 250], [255, 255, 255]]])   # top row first


def test_a_textured_emissive_quad_seen_directly_is_its_texels():
    """L = L_emi ⊗ τ, τ the sRGB-decoded texel under the pixel (nearest filter, 2×2 texels, one per quadrant)."""
    emission = texture(QUADRANTS, mag_filter="nearest")
    material = Material(diffuse=(0, 0, 0), specular=(0, 0, 0), emission=(1.0, 0.5, 2.0),
                        textures=MaterialTextures(emission=emission))
    image = path_render([quad(material)], max_depth=EMISSION_ONLY)
    texels = srgb_to_linear(QUADRANTS / 255.0) * (1.0, 0.5, 2.0)
    expected = np.repeat(np.repeat(texels, 4, axis=0), 4, axis=1)
    np.testing.assert_allclose(image, expected, rtol=1e-6)


def test_a_bilinear_texture_seen_directly_follows_the_sampler():
    """With ``linear`` magnification the pixel centres read the bilinear blend of the four texels
    (clamped at the edges); the render's jittered samples average it over each pixel."""
    emission = texture(QUADRANTS, wrap_s="clamp_to_edge", wrap_t="clamp_to_edge")
    material = Material(diffuse=(0, 0, 0), specular=(0, 0, 0), emission=(1, 1, 1),
                        textures=MaterialTextures(emission=emission))
    image = path_render([quad(material, half_size=5.0 * HEAD_ON.half_extent[1])], spp=64,
                        max_depth=EMISSION_ONLY)
    corners = srgb_to_linear(QUADRANTS / 255.0)
    # the centre pixels lie next to the middle, where the four texels weigh about a quarter each
    centre = image[3:5, 3:5].mean(axis=(0, 1))
    np.testing.assert_allclose(centre, corners.mean(axis=(0, 1)), rtol=0.05)
    # the corners read their own texel only (clamp_to_edge, u and v beyond the texel centres)
    np.testing.assert_allclose(image[0, 0], corners[0, 0], rtol=1e-5)
    np.testing.assert_allclose(image[-1, -1], corners[1, 1], rtol=1e-5)


def masked_quad(alpha_left, alpha_right, **material):
    """A quad whose alpha texture is ``alpha_left`` on its left half and ``alpha_right`` on its right."""
    alpha = np.array([[[255, 255, 255, alpha_left], [255, 255, 255, alpha_right]]])
    ref = texture(alpha, "linear", mag_filter="nearest", channel=3)
    return quad(Material(**material, textures=MaterialTextures(alpha=ref)), z=1.0)


def test_a_masked_out_texel_is_invisible_to_camera_rays():
    behind = quad(Material(diffuse=(0, 0, 0), specular=(0, 0, 0), emission=(0.3, 0.6, 0.9)))
    front = masked_quad(0, 255, diffuse=(0, 0, 0), specular=(0, 0, 0), emission=(1.0, 0.0, 0.0))
    image = path_render([behind, front], max_depth=EMISSION_ONLY)
    np.testing.assert_allclose(image[:, :4], np.broadcast_to((0.3, 0.6, 0.9), (8, 4, 3)), rtol=1e-6)
    np.testing.assert_allclose(image[:, 4:], np.broadcast_to((1.0, 0.0, 0.0), (8, 4, 3)), rtol=1e-6)


def test_shadow_rays_pass_through_cut_outs():
    """A floor under a half-cut-out quad, lit from straight above and seen from above: under the
    cut-out half it is lit as if the quad were not there (the same samples, the same values)."""
    light = inei.DirectionalLight(direction=(0, 0, -1), diffuse=(1, 1, 1), specular=(0, 0, 0))
    floor = quad(Material(diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0)), half_size=4.0)
    holed = masked_quad(0, 255, diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0))
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=20, width=8, height=8)
    alone = path_render([floor], camera, [light], max_depth=DIRECT_ONLY)
    covered = path_render([floor, holed], camera, [light], max_depth=DIRECT_ONLY)
    np.testing.assert_allclose(covered[:, :3], alone[:, :3], rtol=1e-6)
    assert alone[:, :3].min() > 0.1
    # the opaque half is the quad's lit top, at z = 1: as bright as the floor, nearer the camera
    np.testing.assert_allclose(covered[:, 5:], alone[:, 5:], rtol=1e-6)
    opaque = path_render([floor, masked_quad(255, 255, diffuse=(0, 0, 0), specular=(0, 0, 0))], camera, [light],
                         max_depth=DIRECT_ONLY)
    assert opaque.max() == 0.0    # an opaque black quad hides and shadows the floor


POINT_LIGHT = inei.PointLight(position=(1.0, 1.5, 3.0), diffuse=(2, 2, 2), specular=(2, 2, 2))
ORBIT = Camera(position=(0, -3, 4), look_at=(0, 0, 0), fov=45, width=16, height=16)


def room(material):
    """The textured quad with an untextured wall beside it, so that light also arrives indirectly."""
    wall = TriangleMesh(np.array([[-2, 2, 0], [2, 2, 0], [2, 2, 3], [-2, 2, 3.0]]), [[0, 1, 2], [0, 2, 3]],
                        np.tile([0, -1.0, 0], (4, 1)), materials=[Material(diffuse=(0.7, 0.7, 0.7), specular=(0, 0, 0))])
    return [quad(material), wall]


def test_a_constant_diffuse_texture_equals_its_colour_as_the_factor():
    pixels = np.full((2, 2, 3), (128, 64, 200), np.uint8)
    ref = texture(pixels)
    colour = tuple(float(c) for c in ref.image.levels[0][0, 0, :3])
    textured_material = Material(diffuse=(1, 1, 1), specular=(0, 0, 0), textures=MaterialTextures(diffuse=ref))
    plain = Material(diffuse=colour, specular=(0, 0, 0))
    kwargs = dict(camera=ORBIT, lights=[POINT_LIGHT], spp=8, max_depth=4)
    a, b = path_render(room(textured_material), **kwargs), path_render(room(plain), **kwargs)
    assert a.mean() > 0.01
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9)


def test_a_constant_metallic_roughness_texture_equals_its_values_as_the_factors():
    """glTF: m = m_factor · B and ρ = ρ_factor · G. A texture of constant (G, B) with factors 1
    renders as the factors (G, B) without it; the lobe probability follows the texel (a metal's
    factor would otherwise never sample the texel's diffuse base)."""
    pixels = np.full((2, 2, 3), (0, 102, 128), np.uint8)
    ref = texture(pixels, "linear")
    roughness, metallic = (float(c) for c in ref.image.levels[0][0, 0, 1:3])
    colour = (0.8, 0.5, 0.2)
    textured_description = MetallicRoughness(base_color=colour, metallic=1.0, roughness=1.0,
                                             metallic_roughness_texture=ref)
    plain_description = MetallicRoughness(base_color=colour, metallic=metallic, roughness=roughness)
    kwargs = dict(camera=ORBIT, lights=[POINT_LIGHT], spp=16, max_depth=4)
    a = path_render(room(material_from_metallic_roughness(textured_description)), **kwargs)
    b = path_render(room(material_from_metallic_roughness(plain_description)), **kwargs)
    assert a.mean() > 0.01
    # the same samples; a rare component choice may differ in the last bit of its probability
    assert np.mean(np.isclose(a, b, rtol=1e-5, atol=1e-9)) > 0.99
    assert abs(a.mean() - b.mean()) < 1e-3 * b.mean()
    # and the texture matters: the factors alone (a rough metal) give another image
    factors = path_render(room(material_from_metallic_roughness(
        MetallicRoughness(base_color=colour, metallic=1.0, roughness=1.0))), **kwargs)
    assert abs(factors.mean() - b.mean()) > 0.05 * b.mean()


def test_a_normal_map_tilts_the_shading_normal_along_the_tangent():
    """A normal map texel (x, y, z) = 2τ − 1 turns N into normalize(x T + y B + z N), T = +x
    (the UVs' u), B = +y; direct light from a directional light then scales by N'·L / N·L."""
    texel = np.array([204, 128, 230])
    normal_map = texture(np.full((2, 2, 3), texel, np.uint8), "linear", mag_filter="nearest")
    to_light = np.array([1.0, 0.0, 1.0]) / np.sqrt(2.0)
    light = inei.DirectionalLight(direction=tuple(-to_light), diffuse=(1, 1, 1), specular=(0, 0, 0))
    flat = Material(diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0))
    mapped = flat.with_(textures=MaterialTextures(normal=normal_map))
    plain = path_render([quad(flat)], lights=[light], max_depth=DIRECT_ONLY)
    tilted = path_render([quad(mapped)], lights=[light], max_depth=DIRECT_ONLY)
    x, y, z = 2 * texel / 255.0 - 1
    N = np.array([x, y, z]) / np.linalg.norm([x, y, z])
    np.testing.assert_allclose(tilted / plain, N @ to_light / to_light[2], rtol=1e-5)


# --- the textured models against their references -------------------------------------------

@pytest.mark.parametrize("name", sorted(textured.PATH_REFERENCES))
def test_textured_model_matches_its_path_traced_reference(name, tmp_path):
    """The model's passes against the stored high-spp passes' statistics (region Z-tests); the
    same model without its textures fails the same test, so a wrong texture would too."""
    reference = textured.read_path_reference(name)
    rendered = pass_statistics(textured.path_passes(name, tmp_path, textured.TEST_PASSES, textured.TEST_SPP))
    comparison = compare(rendered, reference)
    assert comparison.passed, comparison.report(("inei", "reference"))
    untextured = pass_statistics(textured.path_passes(name, tmp_path, textured.TEST_PASSES, textured.TEST_SPP,
                                                      strip_textures=True))
    assert not compare(untextured, reference).passed


def test_materials_sharing_an_image_share_its_texels_in_the_path_tracers_table():
    from inei.integrators.hit_textures import DIFFUSE, EMISSION, pack_hit_textures

    ref = texture(QUADRANTS)
    first = Material(diffuse=(1, 1, 1), textures=MaterialTextures(diffuse=ref))
    second = Material(emission=(1, 1, 1), textures=MaterialTextures(emission=ref.with_image(ref.image)))
    plain = Material()
    packed = pack_hit_textures([first, second, plain])
    assert len(packed.texels) == sum(level.shape[0] * level.shape[1] for level in ref.image.levels)
    assert packed.slot_texture[0, DIFFUSE] >= 0 and packed.slot_texture[1, EMISSION] >= 0
    assert list(packed.textured) == [True, True, False] * 2
    assert not packed.cut_outs
