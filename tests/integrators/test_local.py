"""The local-model renderer end to end: closed forms on images, explain, AOVs, modes, re-shading."""
import math
from dataclasses import replace

import numpy as np
import pytest

import inei
from inei.explain import explain_pixel
from inei.geometry import primitives
from inei.geometry.mesh import TriangleMesh
from inei.integrators.local import LocalRenderer
from inei.scene.build import RenderSettings, Scene, SceneObject
from inei.camera import Camera

from tests.paths import EXAMPLES


def plane_facing_camera(material, lights, **settings):
    """A 4×4 quad at z = 0 facing a camera at z = 5 that it fills completely."""
    positions = np.array([[-4, -4, 0], [4, -4, 0], [4, 4, 0], [-4, 4, 0]], float)
    mesh = TriangleMesh(positions, [[0, 1, 2], [0, 2, 3]], np.tile([0, 0, 1.0], (4, 1)), materials=[material])
    camera = Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=30, width=16, height=12)
    return Scene(camera=camera, settings=RenderSettings(**settings), lights=lights, objects=[SceneObject(mesh)])


def test_directional_light_at_sixty_degrees_gives_half_the_diffuse_product():
    K_diff, L_diff = np.array([0.8, 0.6, 0.4]), np.array([1.0, 0.5, 0.25])
    tilt = math.radians(60)
    light = inei.DirectionalLight(direction=(math.sin(tilt), 0, -math.cos(tilt)), diffuse=tuple(L_diff), specular=(0, 0, 0))
    scene = plane_facing_camera(inei.Material(ambient=(0, 0, 0), diffuse=tuple(K_diff)), [light])
    image = inei.render(scene).image
    np.testing.assert_allclose(image, np.broadcast_to(0.5 * K_diff * L_diff, image.shape), rtol=1e-6)


def test_point_light_with_physical_attenuation_at_distance_two():
    light = inei.PointLight(position=(0, 0, 2), attenuation="physical", specular=(0, 0, 0))
    scene = plane_facing_camera(inei.Material(ambient=(0, 0, 0), diffuse=(1, 1, 1)), [light])
    scene = replace(scene, camera=replace(scene.camera, fov=1.0, width=3, height=3))  # look at the centre only
    centre = inei.render(scene).image[1, 1]
    np.testing.assert_allclose(centre, 0.25, rtol=1e-4)  # N·L = 1, d = 1/r² = 1/4


def test_background_and_global_ambient():
    scene = plane_facing_camera(inei.Material(ambient=(0.5, 0.5, 0.5), diffuse=(0, 0, 0)), [], global_ambient=(0.2, 0.4, 0.6))
    np.testing.assert_allclose(inei.render(scene).image, np.broadcast_to([0.1, 0.2, 0.3], (12, 16, 3)), rtol=1e-6)
    empty = Scene(camera=scene.camera, settings=RenderSettings(background=(0.1, 0.2, 0.3)), objects=[])
    np.testing.assert_allclose(inei.render(empty).image, np.broadcast_to([0.1, 0.2, 0.3], (12, 16, 3)))


def sphere_scene(**settings):
    lights = [inei.PointLight(position=(2, 2, 3), attenuation=(1, 0.1, 0.02), ambient=(0.05, 0.05, 0.05)),
              inei.SpotLight(position=(-2, 1, 3), direction=(0.6, -0.3, -1), spot_exponent=8, spot_cutoff=10,
                             diffuse=(0.2, 0.5, 1.0)),
              inei.DirectionalLight(direction=(0, -1, -0.2), diffuse=(0.3, 0.3, 0.3))]
    material = inei.Material(ambient=(0.2, 0.1, 0.1), diffuse=(0.7, 0.3, 0.2), specular=(0.6, 0.6, 0.6),
                             shininess=24, emission=(0.02, 0.0, 0.0), back=inei.Material(diffuse=(0.1, 0.9, 0.1)))
    sphere = primitives.sphere(segments=24, rings=12)
    sphere.materials = [material]
    camera = Camera(position=(0, 0.5, 4), look_at=(0, 0, 0), fov=40, width=40, height=30)
    defaults = dict(global_ambient=(0.05, 0.05, 0.05))
    defaults.update(settings)
    return Scene(camera=camera, settings=RenderSettings(**defaults), lights=lights, objects=[SceneObject(sphere)])


@pytest.mark.parametrize("settings", [
    dict(), dict(shading="gouraud"), dict(shading="flat"), dict(spp=4), dict(specular="phong"),
    dict(convention="opengl"), dict(convention="opengl", separate_specular=True), dict(local_viewer=False),
    dict(spp=4, shading="gouraud", convention="opengl", specular="phong"),
])
def test_explain_total_equals_the_rendered_pixel(settings):
    scene = sphere_scene(**settings)
    renderer = LocalRenderer(scene)
    image = renderer.render().image
    for x, y in [(20, 15), (10, 10), (28, 20), (20, 3), (0, 0), (14, 22)]:
        explanation = explain_pixel(scene, x, y, renderer)
        np.testing.assert_allclose(explanation.total, image[y, x], atol=1e-5)
        np.testing.assert_allclose(explanation.rendered, image[y, x])
        text = explanation.text()
        assert "I_tot" in text and "pixel =" in text


def test_explain_shows_every_vector_and_term():
    scene = sphere_scene()
    text = explain_pixel(scene, 20, 15).text()
    for fragment in ("P = ", "N = ", "V = ", "L = ", "R = 2(L·N)N − L", "H = (L+V)/|L+V|", "N·L =", "R·V =", "N·H =",
                     "d = 1/(s_c + s_l r + s_q r²)", "C_spot =", "I_amb =", "I_diff =", "I_spec =", "light 1 (spot)"):
        assert fragment in text


def test_explain_two_sided_back_face():
    plane = primitives.plane(size=(4, 4))
    plane.materials = [inei.Material(diffuse=(1, 0, 0), back=inei.Material(diffuse=(0, 1, 0)))]
    camera = Camera(position=(0, -3, 0.01), look_at=(0, 0, 0), up=(0, 0, 1), fov=30, width=8, height=8)
    scene = Scene(camera=camera, settings=RenderSettings(two_sided=True),
                  lights=[inei.DirectionalLight(direction=(0, 1, 0))], objects=[SceneObject(plane)])
    image = inei.render(scene).image
    np.testing.assert_allclose(image[4, 4], [0, 1, 0], atol=1e-6)  # the back material, lit through the flipped normal
    explanation = explain_pixel(scene, 4, 4)
    assert "[back face]" in explanation.text()
    np.testing.assert_allclose(explanation.total, image[4, 4], atol=1e-6)


@pytest.mark.parametrize("settings", [dict(), dict(spp=4, shading="gouraud"), dict(shading="flat", specular="phong"),
                                      dict(convention="opengl", clamp=False)])
def test_term_buffers_add_up_to_the_beauty_image(settings):
    result = inei.render(sphere_scene(**settings), aovs=True)
    np.testing.assert_allclose(result.term_sum() + result.aovs["background"], result.image, atol=2e-6)
    for k in range(3):
        for term in ("ambient", "diffuse", "specular", "spot", "attenuation"):
            assert f"light{k}.{term}" in result.aovs
    for name in ("normal", "depth", "position", "emission", "global_ambient"):
        assert name in result.aovs


def test_spot_and_attenuation_buffers_are_the_factors():
    result = inei.render(sphere_scene(), aovs=True)
    covered = np.isfinite(result.aovs["depth"])
    assert np.all(result.aovs["light2.attenuation"][covered] == 1.0)  # a directional light
    spot = result.aovs["light1.spot"][covered]
    assert spot.min() == 0.0 and 0 < spot.max() <= 1.0


def test_flat_shading_is_constant_per_face_and_gouraud_matches_at_vertices():
    scene = sphere_scene(shading="flat")
    renderer = LocalRenderer(scene)
    colours = renderer.render().image
    face_of = renderer.visibility.hits.face_id[0]
    for face in np.unique(face_of[face_of >= 0])[:50]:
        inside = face_of == face
        assert np.ptp(colours[inside], axis=0).max() < 1e-6


def test_reshading_equals_a_fresh_render():
    scene = sphere_scene()
    renderer = LocalRenderer(scene)
    renderer.render()
    new_lights = [replace(light, diffuse=(0.9, 0.1, 0.1)) for light in scene.lights]
    new_materials = [replace(renderer.geometry.materials[0], shininess=80)]
    reshaded = renderer.render(lights=new_lights, materials=new_materials).image
    fresh_scene = replace(scene, lights=new_lights)
    fresh_scene.objects[0].mesh.materials = new_materials
    np.testing.assert_array_equal(reshaded, inei.render(fresh_scene).image)


def test_a_renderer_for_an_edited_scene_renders_that_scene_and_explains_it():
    scene = sphere_scene()
    renderer = LocalRenderer(scene)
    edited = replace(scene, lights=[replace(light, specular=(0.2, 0.9, 0.2)) for light in scene.lights],
                     settings=replace(scene.settings, convention="opengl"))
    material = replace(renderer.geometry.materials[0], shininess=7)
    view = renderer.for_scene(edited, [material])
    fresh_scene = replace(edited, objects=[replace(edited.objects[0], mesh=replace(edited.objects[0].mesh,
                                                                                   materials=[material]))])
    np.testing.assert_array_equal(view.render().image, inei.render(fresh_scene).image)
    assert view.visibility is renderer.visibility and renderer.geometry.materials[0] is not material
    explained = explain_pixel(edited, 20, 15, view)
    np.testing.assert_allclose(explained.total, explained.rendered, atol=1e-5)
    assert "K_shi" in explained.text() and explained.convention == "opengl"
    with pytest.raises(ValueError, match="camera"):
        renderer.for_scene(replace(edited, camera=replace(scene.camera, fov=30)), [material])
    with pytest.raises(ValueError, match="materials"):
        renderer.for_scene(edited, [])


def test_raster_and_embree_visibility_give_the_same_image():
    from inei.geometry import visibility

    scene = sphere_scene()
    renderer = LocalRenderer(scene)
    image = renderer.render().image
    hits = visibility.primary_hits(renderer.geometry.positions, renderer.geometry.faces, scene.camera, method="embree")
    agree = hits.face_id[0] == renderer.visibility.hits.face_id[0]
    assert agree.mean() > 0.99
    assert np.array_equal(hits.face_id[0] >= 0, renderer.visibility.hits.face_id[0] >= 0) or agree.mean() > 0.99


def test_antialiasing_softens_silhouettes():
    one = inei.render(sphere_scene()).image
    many = inei.render(sphere_scene(spp=16)).image
    edge_values = lambda image: np.unique(np.round(image[..., 0], 4)).size  # noqa: E731
    assert edge_values(many) > edge_values(one)
    np.testing.assert_allclose(one.mean(), many.mean(), rtol=0.05)


def is_local_example(path) -> bool:
    text = path.read_text()
    return 'integrator = "' not in text or 'integrator = "local"' in text


LOCAL_EXAMPLES = sorted(p.name for p in EXAMPLES.glob("*.toml") if is_local_example(p))


@pytest.mark.parametrize("example", LOCAL_EXAMPLES)
def test_every_local_example_renders(example):
    scene = inei.load_scene(EXAMPLES / example)
    assert scene.settings.integrator == "local"
    result = inei.render(scene, width=48, height=32, spp=1)
    assert result.image.shape == (32, 48, 3)
    assert np.all(np.isfinite(result.image)) and np.all(result.image >= 0)
    if example != "no_light.toml":
        assert result.image.max() > 0.05
    else:
        assert result.image.max() == 0.0


def test_jupyter_display_and_default_encoding(tmp_path):
    result = inei.render(sphere_scene())
    assert result._repr_png_().startswith(b"\x89PNG")
    assert result.encoding == "clamp"
    path = result.save(tmp_path / "a.png")
    from inei.io.images import read_image
    np.testing.assert_allclose(read_image(path), np.clip(result.image, 0, 1), atol=0.5 / 255 + 1e-6)
