"""Scenes written in Python (inei.compose): the same images as the scene files, through the same checks."""
import tomllib

import numpy as np
import pytest

import inei
from inei.io.scene_file import read_scene_spec
from tests.paths import ASSETS, EXAMPLES

TINY = dict(width=32, height=32, spp=1)
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.toml"))


def tiny_image(scene) -> np.ndarray:
    return inei.render(scene, **TINY).image


def example_dict(name: str) -> dict:
    return tomllib.loads((EXAMPLES / name).read_text(encoding="utf-8"))


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_load_dict_and_to_toml_render_every_example_as_its_file(path, tmp_path):
    from_file = tiny_image(inei.load_scene(path))
    scene = inei.load_dict(example_dict(path.name), folder=EXAMPLES)
    np.testing.assert_array_equal(tiny_image(scene), from_file)
    written = tmp_path / "sub" / path.name
    written.parent.mkdir()
    scene.to_toml(written)
    np.testing.assert_array_equal(tiny_image(inei.load_scene(written)), from_file)
    # the written file describes the same scene, key for key
    assert read_scene_spec(written).model_dump(exclude={"objects", "lights"}) == \
        read_scene_spec(path).model_dump(exclude={"objects", "lights"})


def _teapot():
    porcelain = inei.Material(ambient=0.3, diffuse=(0.85, 0.8, 0.7), specular=0.7, shininess=60, name="porcelain")
    scene = inei.Scene(inei.Camera.look_at((0, 3, 8), (0, 1.2, 0), fov=35, resolution=(480, 360)),
                       render={"spp": 4, "global_ambient": 0.1})
    return scene.add(inei.PointLight(position=(4, 6, 5)),
                     inei.DirectionalLight(direction=(1, -0.3, -0.5), diffuse=0.3, specular=0.3),
                     inei.Teapot(material=porcelain))


def _light_spot():
    floor = inei.Material(ambient=0.0, diffuse=0.7)
    ball = inei.Material(ambient=0.0, diffuse=(0.2, 0.4, 0.8), specular=0.6, shininess=40)
    scene = inei.Scene(inei.Camera.look_at((0, 4, 7), (0, 0, 0), fov=40, resolution=(480, 360)), {"spp": 4})
    return scene.add(inei.SpotLight(position=(1.5, 4, 1), direction=(-0.35, -1, -0.25), spot_exponent=10,
                                    spot_cutoff=30),
                     inei.Plane(material=floor, size=(10, 10), subdivisions=16),
                     inei.Sphere(material=ball, translate=(0, 1, 0)))


def _cornell_box():
    scene = inei.Scene(inei.Camera.look_at((0, 1, 3.4), (0, 1, 0), fov=40, resolution=(256, 256)),
                       {"integrator": "path", "spp": 64, "max_depth": 8})
    return scene.add(inei.Mesh.from_file(ASSETS / "cornellbox-mcguire/akuna/CornellBox-Original.obj",
                                         normals="flat"))


def _area_vs_point():
    floor, wall = inei.Material(ambient=0.0, diffuse=0.7), inei.Material(ambient=0.0, diffuse=0.5)
    ball = inei.Material(ambient=0.0, diffuse=(0.75, 0.35, 0.2), specular=0.2, shininess=30, name="ball")
    scene = inei.Scene(inei.Camera.look_at((0, 3.2, 7.5), (0, 0.6, 0), fov=38, resolution=(640, 320)),
                       {"integrator": "path", "spp": 256, "max_depth": 6})
    return scene.add(inei.PointLight(position=(-2.2, 3.0, 0.0), attenuation=inei.ATTENUATION_PRESETS["physical"],
                                     diffuse=5.0, specular=5.0),
                     inei.RectLight(position=(2.2, 3.0, 0.0), normal=(0, -1, 0), size=(1.0, 1.0),
                                    radiance=(15.708,) * 3),
                     inei.Plane(material=floor, size=(10, 6)),
                     inei.Box(material=wall, name="divider", size=(0.1, 4.0, 6.0), translate=(0, 2.0, -0.5)),
                     inei.Sphere(material=ball, radius=0.6, translate=(-2.2, 0.6, 0.3)),
                     inei.Sphere(material=ball, radius=0.6, translate=(2.2, 0.6, 0.3)))


def _sky_light():
    porcelain = inei.Material(ambient=0.0, diffuse=(0.8, 0.78, 0.72), specular=0.15, shininess=60)
    blue = inei.Material(ambient=0.0, diffuse=(0.15, 0.3, 0.7))
    ground = inei.Material(ambient=0.0, diffuse=(0.45, 0.42, 0.38))
    sky = ASSETS / "gltf-render-fidelity/public/env_maps/qwantani_afternoon_puresky_1k.hdr"
    scene = inei.Scene(inei.Camera.look_at((0, 1.6, 5.2), (0, 0.6, 0), fov=40, resolution=(480, 320)),
                       {"integrator": "path", "spp": 256, "max_depth": 6})
    return scene.add({"type": "envmap", "path": str(sky), "intensity": 0.35, "rotation": 60},   # read when built
                     inei.Teapot(material=porcelain, scale=0.45, translate=(-0.3, 0, 0)),
                     inei.Sphere(material=blue, radius=0.4, translate=(1.3, 0.4, 0.4)),
                     inei.Sphere(material=blue, radius=0.25, translate=(-1.5, 0.25, 0.8)),
                     inei.Plane(material=ground, size=(12, 12)))


@pytest.mark.parametrize("name, written", [("teapot", _teapot), ("light_spot", _light_spot),
                                           ("cornell_box", _cornell_box), ("area_vs_point", _area_vs_point),
                                           ("sky_light", _sky_light)])
def test_examples_written_with_the_classes_render_as_their_files(name, written):
    from_file = tiny_image(inei.load_scene(EXAMPLES / f"{name}.toml"))
    np.testing.assert_allclose(tiny_image(written()), from_file, rtol=1e-5, atol=1e-6)


def test_load_dict_refuses_what_the_file_refuses_with_the_same_line(tmp_path):
    table = {"camera": {"fov": 200}, "objects": [{"primitive": "sphere"}]}
    with pytest.raises(inei.InputError) as from_dict:
        inei.load_dict(table)
    bad = tmp_path / "bad.toml"
    bad.write_text('[camera]\nfov = 200\n[[objects]]\nprimitive = "sphere"\n')
    with pytest.raises(inei.InputError) as from_file:
        inei.load_scene(bad)
    assert (from_dict.value.field, from_dict.value.problem) == (from_file.value.field, from_file.value.problem)
    assert from_dict.value.field == "camera.fov"
    for wrong in ({}, {"objects": [{"primitive": "cone"}]}, {"lights": [{"type": "laser"}]}, {"colour": 1}):
        with pytest.raises(inei.InputError):
            inei.load_dict(wrong)


def test_the_classes_check_their_keys_when_made():
    with pytest.raises(inei.InputError, match="camera.fov"):
        inei.Camera(fov=0)
    with pytest.raises(inei.InputError, match="size"):
        inei.Sphere(size=2)   # a sphere takes a radius
    with pytest.raises(inei.InputError, match="scale"):
        inei.Box(scale=0)
    with pytest.raises(inei.InputError, match="cannot add"):
        inei.Scene().add("sphere")


def test_shared_materials_get_one_table_and_names_do_not_clash():
    a, b, c = (inei.Material(diffuse=grey, name="paint") for grey in (0.1, 0.9, 0.5))
    scene = inei.Scene().add(inei.Material(diffuse=0.3, name="paint_1"))
    scene.add(inei.Sphere(material=a), inei.Box(material=a), inei.Plane(material=b), inei.Teapot(material=c))
    description = scene.to_dict()
    names = [o["material"] for o in description["objects"]]
    assert names[0] == names[1] and len({names[0], names[2], names[3], "paint_1"}) == 4
    assert description["materials"][names[0]]["diffuse"] == (0.1,) * 3
    assert description["materials"][names[2]]["diffuse"] == (0.9,) * 3


def test_light_descriptions_build_back_to_equal_lights():
    from inei.compose import load_dict

    lights = [inei.PointLight(), inei.SpotLight(position=(1, 2, 3), spot_cutoff=20, spot_exponent=4),
              inei.DirectionalLight(direction=(1, -1, 0), diffuse=(0.5, 0.2, 0.1)),
              inei.RectLight(position=(0, 2, 0), size=(2, 1)), inei.SunLight(direction=(0, -1, 1))]
    scene = inei.Scene().add(inei.Sphere(), *lights)
    built = load_dict(scene.to_dict()).build()
    for light, rebuilt in zip(lights, built.lights + built.emitters, strict=True):   # directions: renormalised
        assert type(rebuilt) is type(light)
        for name in light.__dataclass_fields__:
            value, expected = getattr(rebuilt, name), getattr(light, name)
            assert value == expected if isinstance(expected, str) else np.allclose(value, expected, rtol=1e-15), name


def test_look_at_places_the_camera():
    camera = inei.Camera.look_at((1, 2, 3), (0, 1, 0), up=(0, 0, 1), fov=30)
    assert (camera.get("position"), camera.get("look_at"), camera.get("up"), camera.get("fov")) == \
        ((1, 2, 3), (0, 1, 0), (0, 0, 1), 30)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_frame_fills_the_view_with_the_objects(projection):
    camera = inei.Camera.look_at((3, 40, 50), (9, 9, 9), resolution=(48, 32), projection=projection)
    scene = inei.Scene(camera, {"background": 0.0}).add(inei.Teapot(translate=(5, -2, 1)),
                                                        inei.DirectionalLight(direction=(0, -1, -1)))
    covered = inei.render(scene.frame()).image.max(axis=2) > 0
    rows, columns = np.flatnonzero(covered.any(axis=1)), np.flatnonzero(covered.any(axis=0))
    assert rows.size and columns.size
    assert 0 < rows[0] and rows[-1] < 31 and 0 < columns[0] and columns[-1] < 47   # all of it is in view
    assert rows[-1] - rows[0] > 0.5 * 32 or columns[-1] - columns[0] > 0.5 * 48   # and it is large in it


def test_to_toml_rewrites_file_names_for_its_folder(tmp_path):
    mesh = ASSETS / "common-3d-test-models/data/suzanne.obj"
    scene = inei.Scene(folder=mesh.parent).add(inei.Mesh.from_file(mesh.name), inei.PointLight(position=(0, 0, 4)))
    (tmp_path / "deep").mkdir()
    text = scene.to_toml(tmp_path / "deep" / "s.toml")
    assert "suzanne.obj" in text and str(tmp_path) not in text
    assert inei.load_scene(tmp_path / "deep" / "s.toml").objects[0].mesh.faces.shape == \
        scene.build().objects[0].mesh.faces.shape


def test_the_module_example_runs():
    import doctest

    import inei.compose

    assert doctest.testmod(inei.compose).failed == 0
