"""Textures in the local model: against a NumPy reference render, a golden image, normal and
alpha maps, explain, and the errors."""
import math
from dataclasses import replace

import numpy as np
import pytest

import inei
from inei.camera import Camera
from inei.errors import InputError
from inei.explain import explain_pixel
from inei.geometry.mesh import TriangleMesh
from inei.io.images import read_image
from inei.materials import MaterialTextures, TextureRef
from inei.scene.build import RenderSettings, Scene, SceneObject
from inei.textures import srgb_to_linear, texture_image

from tests.paths import ASSETS
from tests.integrators.textured import GLTF_GOLDEN, GOLDEN, render_box_gltf, render_spot, write_spot_scene
from tests.textures import reference

GOLDEN_TOLERANCE = 1e-4
QUAD_HALF_SIZE = 4.0
UNLIT = dict(ambient=(0, 0, 0), specular=(0, 0, 0))
HEAD_ON = inei.DirectionalLight(direction=(0, 0, -1), diffuse=(1, 1, 1), specular=(0, 0, 0))


def checker_pixels(size=32, squares=8, first=(200, 40, 90), second=(20, 180, 60)):
    index = np.arange(size) * squares // size
    even = ((index[:, None] + index[None, :]) % 2 == 0)[..., None]
    return np.where(even, np.array(first, np.uint8), np.array(second, np.uint8)).astype(np.uint8)


def quad(material, repeats=1.0, z=0.0, flip_u=False):
    """A square at height z facing +z, UVs over it ``repeats`` times (u along ±x, v along +y)."""
    h = QUAD_HALF_SIZE
    positions = np.array([[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]], float)
    u = (positions[:, 0] + h) / (2 * h)
    uvs = np.stack([1 - u if flip_u else u, (positions[:, 1] + h) / (2 * h)], axis=1) * repeats
    return TriangleMesh(positions, [[0, 1, 2], [0, 2, 3]], np.tile([0, 0, 1.0], (4, 1)), uvs, materials=[material])


def textured(pixels, colour_space="srgb", slot="diffuse", **sampler):
    ref = TextureRef("test", colour_space=colour_space, image=texture_image(pixels, colour_space), **sampler)
    return MaterialTextures(**{slot: ref})


def scene_of(meshes, camera, lights=(HEAD_ON,), **settings):
    return Scene(camera=camera, settings=RenderSettings(**settings), lights=list(lights),
                 objects=[SceneObject(mesh) for mesh in meshes])


def reference_render(camera, pixels, repeats):
    """The textured quad at z = 0 lit head-on, in NumPy: each pixel's ray meets the plane,
    its UV and ray differentials give (s, t) and λ, and the reference's trilinear filter
    (over a box pyramid) gives the texel; the pixel is K_diff ⊗ τ with K_diff = 1."""
    level0 = np.concatenate([srgb_to_linear(pixels[::-1] / 255.0), np.ones(pixels.shape[:2] + (1,))], axis=2)
    levels = reference.box_pyramid(level0)
    size = pixels.shape[0]

    def plane_points(offset):
        directions = camera.ray_directions(np.array([offset])).reshape(-1, 3)
        t = -camera.position[2] / directions[:, 2]
        return np.asarray(camera.position) + t[:, None] * directions

    def uv_at(offset):
        return (plane_points(offset)[:, :2] + QUAD_HALF_SIZE) / (2 * QUAD_HALF_SIZE) * repeats

    uv = uv_at((0.5, 0.5))
    d_x, d_y = uv_at((1.5, 0.5)) - uv, uv_at((0.5, 1.5)) - uv
    rho = np.maximum(np.linalg.norm(d_x * size, axis=1), np.linalg.norm(d_y * size, axis=1))
    texel = reference.trilinear(levels, uv[:, 0], uv[:, 1], np.log2(rho))
    on_quad = (np.abs(plane_points((0.5, 0.5))[:, :2]) <= QUAD_HALF_SIZE).all(axis=1)
    return (texel[:, :3] * on_quad[:, None]).reshape(camera.height, camera.width, 3)


@pytest.mark.parametrize("position, repeats", [((0, 0, 5), 1.0), ((0, 0, 5), 16.0), ((0, -5, 1.5), 6.0)],
                         ids=["magnified", "minified", "receding"])
def test_textured_quad_matches_the_numpy_reference_render(position, repeats):
    pixels = checker_pixels()
    camera = Camera(position=position, look_at=(0, 0, 0), fov=30, width=24, height=20)
    material = inei.Material(diffuse=(1, 1, 1), textures=textured(pixels), **UNLIT)
    image = inei.render(scene_of([quad(material, repeats)], camera)).image
    expected = reference_render(camera, pixels, repeats)
    np.testing.assert_allclose(image, expected, atol=2e-5)


def test_minification_without_mipmaps_aliases_and_trilinear_does_not():
    pixels = checker_pixels(32, 16, (255, 255, 255), (0, 0, 0))
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=24, height=20)
    renders = {}
    for min_filter in ("linear", "linear_mipmap_linear"):
        material = inei.Material(diffuse=(1, 1, 1), textures=textured(pixels, min_filter=min_filter), **UNLIT)
        renders[min_filter] = inei.render(scene_of([quad(material, 40.0)], camera)).image[..., 0]
    assert renders["linear"].std() > 0.2                                  # texels picked at random: noise
    np.testing.assert_allclose(renders["linear_mipmap_linear"], 0.5, atol=0.02)  # about 20 texels a pixel: grey


def test_every_colour_slot_modulates_its_parameter():
    grey = np.full((2, 2, 3), 128, np.uint8)
    tau = srgb_to_linear(128 / 255)
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=8, height=6)
    material = inei.Material(ambient=(0.5, 0.5, 0.5), diffuse=(0.4, 0.4, 0.4), specular=(0, 0, 0),
                             emission=(0.1, 0.2, 0.3))
    plain = inei.render(scene_of([quad(material)], camera, global_ambient=(1, 1, 1))).image[3, 4]
    np.testing.assert_allclose(plain, [0.5 + 0.4 + 0.1, 0.5 + 0.4 + 0.2, 0.5 + 0.4 + 0.3], rtol=1e-5)
    for slot, expected in (("ambient", [0.5 * tau + 0.5, 0.5 * tau + 0.6, 0.5 * tau + 0.7]),
                           ("diffuse", [0.5 + 0.4 * tau + 0.1, 0.5 + 0.4 * tau + 0.2, 0.5 + 0.4 * tau + 0.3]),
                           ("emission", [0.9 + 0.1 * tau, 0.9 + 0.2 * tau, 0.9 + 0.3 * tau])):
        with_map = material.with_(textures=textured(grey, slot=slot))
        image = inei.render(scene_of([quad(with_map)], camera, global_ambient=(1, 1, 1))).image
        np.testing.assert_allclose(image[3, 4], expected, rtol=1e-5, err_msg=slot)


def test_specular_and_shininess_maps():
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=1, width=1, height=1)
    light = inei.DirectionalLight(direction=(-math.sin(0.3), 0, -math.cos(0.3)), diffuse=(0, 0, 0),
                                  specular=(1, 1, 1))
    material = inei.Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=40)
    half = np.array([math.sin(0.3), 0, 1 + math.cos(0.3)])
    N_dot_H = half[2] / np.linalg.norm(half)
    quarter = np.full((2, 2, 3), 64, np.uint8)
    specular_map = material.with_(textures=textured(quarter, slot="specular"))
    image = inei.render(scene_of([quad(specular_map)], camera, [light])).image[0, 0]
    np.testing.assert_allclose(image, srgb_to_linear(64 / 255) * N_dot_H ** 40, rtol=1e-4)
    shininess_map = material.with_(textures=textured(quarter[..., 0], "linear", slot="shininess"))
    image = inei.render(scene_of([quad(shininess_map)], camera, [light])).image[0, 0]
    np.testing.assert_allclose(image, N_dot_H ** (40 * 64 / 255), rtol=1e-4)


@pytest.mark.parametrize("flip_u", [False, True], ids=["right-handed", "mirrored UVs"])
def test_a_normal_map_tilts_the_normal_along_the_tangent(flip_u):
    tilt = 0.5
    # n_ts = (sin, 0, cos) stored as (n + 1)/2 in 8 bits; decode what was stored.
    stored = np.round((np.array([math.sin(tilt), 0.0, math.cos(tilt)]) + 1) / 2 * 255)
    n_ts = 2 * stored / 255 - 1
    pixels = np.tile(stored.astype(np.uint8), (2, 2, 1))
    light = inei.DirectionalLight(direction=(-1, 0, -1), diffuse=(1, 1, 1), specular=(0, 0, 0))
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=8, height=6)
    material = inei.Material(diffuse=(1, 1, 1), textures=textured(pixels, "linear", slot="normal"), **UNLIT)
    image = inei.render(scene_of([quad(material, flip_u=flip_u)], camera, [light])).image
    tangent = np.array([-1.0 if flip_u else 1.0, 0, 0])  # along increasing u
    normal = n_ts[0] * tangent + n_ts[1] * np.array([0, 1.0, 0]) + n_ts[2] * np.array([0, 0, 1.0])
    normal /= np.linalg.norm(normal)
    expected = max(normal @ (np.array([1.0, 0, 1]) / math.sqrt(2)), 0)
    np.testing.assert_allclose(image, expected, rtol=1e-5)
    flat = np.tile(np.array([128, 128, 255], np.uint8), (2, 2, 1))  # (0, 0, 1): the normal itself
    unmapped = material.with_(textures=textured(flat, "linear", slot="normal"))
    image = inei.render(scene_of([quad(unmapped, flip_u=flip_u)], camera, [light])).image
    n = np.array([2 * 128 / 255 - 1, 2 * 128 / 255 - 1, 1.0])
    n = n / np.linalg.norm(n)
    n_world = n[0] * tangent + n[1] * np.array([0, 1.0, 0]) + n[2] * np.array([0, 0, 1.0])
    np.testing.assert_allclose(image, max(n_world @ np.array([1.0, 0, 1]) / math.sqrt(2), 0), rtol=1e-5)


def test_a_bump_map_ramp_tilts_the_normal_against_its_slope():
    ramp = np.tile(np.arange(0, 256, 16, dtype=np.uint8)[None, :], (4, 1))  # 16 texels, h rising along u
    light = inei.DirectionalLight(direction=(0, 0, -1), diffuse=(1, 1, 1), specular=(0, 0, 0))
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=10, width=4, height=4)
    bm = 4.0
    ref = TextureRef("ramp", colour_space="linear", scale=bm, wrap_s="clamp_to_edge",
                     image=texture_image(ramp, "linear"))
    material = inei.Material(diffuse=(1, 1, 1), textures=MaterialTextures(bump=ref), **UNLIT)
    image = inei.render(scene_of([quad(material)], camera, [light])).image
    slope = bm * 16 / 255  # ∂h/∂u per texel, times bm
    np.testing.assert_allclose(image, 1 / math.sqrt(1 + slope ** 2), rtol=1e-4)


def test_alpha_masked_samples_see_the_surface_behind():
    mask = np.zeros((4, 4), np.uint8)
    mask[:, 2:] = 255  # the right half is there
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=20, height=10)
    front = inei.Material(diffuse=(1, 0, 0), textures=textured(mask, "linear", slot="alpha",
                                                               mag_filter="nearest"), **UNLIT)
    back = inei.Material(diffuse=(0, 0, 1), **UNLIT)
    meshes = [quad(front, repeats=1.0), quad(back, z=-1.0)]
    image = inei.render(scene_of(meshes, camera)).image
    np.testing.assert_allclose(image[:, :8], np.broadcast_to([0, 0, 1], (10, 8, 3)), atol=1e-6)
    np.testing.assert_allclose(image[:, 12:], np.broadcast_to([1, 0, 0], (10, 8, 3)), atol=1e-6)


def test_explain_shows_the_texels_and_matches_the_render():
    pixels = checker_pixels()
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=24, height=20)
    material = inei.Material(diffuse=(1, 1, 1), textures=textured(pixels), **UNLIT)
    scene = scene_of([quad(material, 3.0)], camera)
    explanation = explain_pixel(scene, 7, 5)
    text = explanation.text()
    assert "diffuse texel (linear RGBA)" in text and "texture coordinates" in text
    np.testing.assert_allclose(explanation.total, explanation.rendered, atol=1e-5)
    texel = explanation.evaluations[0].texels["diffuse"]
    np.testing.assert_allclose(explanation.evaluations[0].textured["diffuse"], texel[:3], rtol=1e-6)


def test_textured_obj_renders_to_its_golden_image(tmp_path):
    expected = read_image(GOLDEN)
    actual = render_spot(tmp_path)
    assert actual.shape == expected.shape
    np.testing.assert_allclose(actual, expected, atol=GOLDEN_TOLERANCE)


def test_textured_gltf_renders_to_its_golden_image():
    np.testing.assert_allclose(render_box_gltf(), read_image(GLTF_GOLDEN), atol=GOLDEN_TOLERANCE)


def test_a_missing_texture_is_one_line_naming_the_mtl_file_and_line(tmp_path):
    scene = write_spot_scene(tmp_path, "no such texture.png")
    with pytest.raises(InputError) as caught:
        inei.load_scene(scene)
    message = str(caught.value)
    assert message.startswith(f"{tmp_path / 'spot.mtl'}: line 6: map_kd 'no such texture.png'")
    assert "not found" in message and "\n" not in message


def test_objects_using_one_image_share_its_decoded_texels(tmp_path):
    scene_file = write_spot_scene(tmp_path)
    scene_file.write_text(scene_file.read_text() + '\n[[objects]]\nmesh = "spot.obj"\ntranslate = [1, 0, 0]\n')
    scene = inei.load_scene(scene_file)
    first, second = (obj.mesh.materials[0].textures.diffuse.image for obj in scene.objects)
    assert first is second


def test_integrators_that_do_not_read_textures_yet_say_so(tmp_path):
    scene = inei.load_scene(write_spot_scene(tmp_path))
    from inei.integrators.texturing import warn_unread_textures

    with pytest.warns(UserWarning, match="textures are not used by the whitted integrator yet"):
        assert warn_unread_textures(scene.objects, "whitted", "spot.toml")
    assert not warn_unread_textures(scene.objects, "local")
    assert not warn_unread_textures(scene.objects, "path")


@pytest.mark.parametrize("mode", ["flat", "gouraud"])
def test_flat_and_gouraud_read_the_texture_at_their_evaluation_points(mode):
    pixels = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 0]]], np.uint8)  # top row first
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=12, height=12)
    edges = dict(wrap_s="clamp_to_edge", wrap_t="clamp_to_edge")  # so that s = 1 reads the last texel
    material = inei.Material(diffuse=(1, 1, 1), textures=textured(pixels, mag_filter="nearest", **edges), **UNLIT)
    image = inei.render(scene_of([quad(material)], camera, shading=mode)).image
    if mode == "flat":
        # Triangle (0, 2, 3) covers the top left, its centroid at uv (1/3, 2/3): the file's top-left texel;
        # triangle (0, 1, 2) the bottom right, at uv (2/3, 1/3): the bottom-right one.
        np.testing.assert_allclose(image[1, 1], [1, 0, 0], atol=1e-6)
        np.testing.assert_allclose(image[-2, -2], [1, 1, 0], atol=1e-6)
    else:
        # The corners, at uv (0, 0), (1, 0), (1, 1), (0, 1), read the four corner texels and the
        # colours are interpolated over each triangle.
        h = QUAD_HALF_SIZE
        corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
        colours = np.array([[0, 0, 1], [1, 1, 0], [0, 1, 0], [1, 0, 0]], float)
        directions = camera.ray_directions(np.array([[0.5, 0.5]])).reshape(12, 12, 3)
        points = (np.asarray(camera.position) + (-5 / directions[..., 2])[..., None] * directions)[..., :2]
        expected = np.empty((12, 12, 3))
        for row, column in np.ndindex(12, 12):
            p = points[row, column]
            triangle = [0, 2, 3] if p[1] > p[0] else [0, 1, 2]
            a, b, c = corners[triangle]
            weights = np.linalg.solve(np.array([b - a, c - a]).T, p - a)
            barycentric = [1 - weights.sum(), *weights]
            expected[row, column] = barycentric @ colours[triangle]
        np.testing.assert_allclose(image, expected, atol=1e-5)


def test_a_textured_gltf_model_renders_with_its_base_colour_texture():
    """BoxTextured (Khronos glTF sample models, as copied into assimp's tests): without highlights the local model
    is (L_glob + Σ L_amb) ⊗ K_amb + Σ L_diff ⊗ K_diff, and the glTF rule textures both K_amb
    and K_diff with the base colour, so textured / untextured is the texel under each pixel."""
    from inei.io.gltf import load_gltf_scene

    path = ASSETS / "assimp" / "test" / "models" / "glTF2" / "BoxTextured-glTF" / "BoxTextured.gltf"
    scene = load_gltf_scene(path)
    mesh = scene.objects[0].mesh
    material = mesh.materials[0].with_(specular=0.0)
    texture = material.textures.diffuse
    assert texture is not None and material.textures.ambient is texture

    def rendered(m):
        objects = [replace(scene.objects[0], mesh=replace(mesh, materials=[m]))]
        return inei.render(replace(scene, objects=objects), width=48, height=48).image.astype(np.float64)

    textured_image, plain = rendered(material), rendered(material.with_(textures=MaterialTextures()))
    lit = plain.sum(axis=2) > 0.05
    assert lit.sum() > 200
    ratio = textured_image[lit] / plain[lit]
    texels = texture.image.levels[0][..., :3].reshape(-1, 3)
    assert np.all(ratio <= texels.max(axis=0) + 1e-3) and np.all(ratio >= texels.min(axis=0) - 1e-3)
    # the logo's colours appear: each lit pixel is near some texel (filtering blends only neighbours)
    nearest = np.min(np.linalg.norm(ratio[:, None, :] - texels[None, ::7, :], axis=2), axis=1)
    assert np.quantile(nearest, 0.9) < 0.05
    assert ratio.std(axis=0).max() > 0.1     # not one flat colour


def test_a_metallic_roughness_texture_maps_per_texel_by_the_rule():
    """glTF's metallicRoughness texture (linear, G = ρ, B = m, times the factors): each half of the
    quad renders as the untextured material whose factors are that half's texel, and explain
    prints the texel's m and ρ."""
    from inei.materials import MetallicRoughness, material_from_metallic_roughness

    pixels = np.array([[[0, 255, 0], [0, 51, 255]]], np.uint8)      # left: ρ = 1, m = 0; right: ρ = 0.2, m = 1
    ref = TextureRef("mr", colour_space="linear", mag_filter="nearest", image=texture_image(pixels, "linear"))
    colour = (0.8, 0.5, 0.2)
    textured_material = material_from_metallic_roughness(MetallicRoughness(
        base_color=colour, metallic=1.0, roughness=1.0, metallic_roughness_texture=ref))
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=8, height=6)
    light = inei.DirectionalLight(direction=(-0.3, 0.2, -1), diffuse=(1, 1, 1), specular=(1, 1, 1))
    rendered = lambda material: inei.render(scene_of([quad(material)], camera, [light])).image  # noqa: E731
    image = rendered(textured_material)
    for columns, (metallic, roughness) in ((slice(0, 4), (0.0, 1.0)), (slice(4, 8), (1.0, 51 / 255))):
        plain = rendered(material_from_metallic_roughness(MetallicRoughness(
            base_color=colour, metallic=metallic, roughness=float(np.float32(roughness)))))
        np.testing.assert_allclose(image[:, columns], plain[:, columns], rtol=1e-4, atol=1e-6)
    assert not np.allclose(image[:, :4].mean(axis=(0, 1)), image[:, 4:].mean(axis=(0, 1)), rtol=0.05)
    text = explain_pixel(scene_of([quad(textured_material)], camera, [light]), 6, 3).text()
    assert "metallic_roughness texel (linear RGBA)" in text
    assert "m = m_factor · B = 1" in text and "ρ = ρ_factor · G = 0.2" in text
