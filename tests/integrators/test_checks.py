"""The warnings about a scene that renders black or with parts its integrator ignores."""
import warnings

import pytest

from inei import api
from inei.integrators.checks import SceneWarning, back_facing_fraction, warn_scene_problems
from inei.io.scene_file import load_scene

from tests.paths import EXAMPLES

SPHERE = """
[camera]
position = [0, 0, 5]
resolution = [32, 32]

[materials.m]
diffuse = 0.5
{material}

[[objects]]
{object}
material = "m"
{lights}
{render}
"""
POINT = '[[lights]]\ntype = "point"\nposition = [1, 1, 3]\n'
RECT = '[[lights]]\ntype = "rect"\nposition = [0, 3, 0]\nsize = [1, 1]\n'
# A box wound inward: every visible face is seen from behind
INWARD_BOX = "\n".join(["v -1 -1 -1", "v 1 -1 -1", "v 1 1 -1", "v -1 1 -1",
                        "v -1 -1 1", "v 1 -1 1", "v 1 1 1", "v -1 1 1",
                        "f 1 2 3 4", "f 8 7 6 5", "f 5 6 2 1", "f 4 3 7 8", "f 6 7 3 2", "f 1 4 8 5", ""])


def scene_with(tmp_path, *, material="", object='primitive = "sphere"', lights=POINT, render=""):
    path = tmp_path / "scene.toml"
    path.write_text(SPHERE.format(material=material, object=object, lights=lights, render=render))
    return load_scene(path)


def scene_warnings(scene) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_scene_problems(scene)
    assert all(issubclass(w.category, SceneWarning) for w in caught)
    return [str(w.message) for w in caught]


def test_a_lit_sphere_gives_no_warning(tmp_path):
    assert scene_warnings(scene_with(tmp_path)) == []


def test_no_light_and_no_emission(tmp_path):
    found = scene_warnings(scene_with(tmp_path, lights=""))
    assert len(found) == 1 and "lights: no light that the local integrator uses" in found[0]
    assert found[0].startswith(str(tmp_path / "scene.toml"))


@pytest.mark.parametrize("material, render", [("emission = 0.2", ""),
                                              ("ambient = 0.3", "[render]\nglobal_ambient = 0.5")])
def test_emission_or_global_ambient_is_light_enough(tmp_path, material, render):
    assert scene_warnings(scene_with(tmp_path, material=material, lights="", render=render)) == []


def test_a_rect_light_under_the_local_model_is_named(tmp_path):
    found = scene_warnings(scene_with(tmp_path, lights=POINT + RECT))
    assert found == [f"{tmp_path / 'scene.toml'}: lights: a RectLight is not used by the local integrator "
                     "(ignored; the path tracer uses it)"]


def test_a_rect_light_alone_under_whitted_also_leaves_no_light(tmp_path):
    found = scene_warnings(scene_with(tmp_path, lights=RECT, render='[render]\nintegrator = "whitted"'))
    assert len(found) == 2 and "RectLight" in found[0] and "no light that the whitted integrator" in found[1]


def test_the_path_tracer_uses_a_rect_light(tmp_path):
    assert scene_warnings(scene_with(tmp_path, lights=RECT, render='[render]\nintegrator = "path"')) == []


def test_faces_seen_from_behind(tmp_path):
    (tmp_path / "box.obj").write_text(INWARD_BOX)
    inward = scene_with(tmp_path, object='mesh = "box.obj"')
    assert back_facing_fraction(inward) > 0.99
    found = scene_warnings(inward)
    assert len(found) == 1 and "objects: 100% of the visible surface is seen from behind" in found[0]
    two_sided = scene_with(tmp_path, object='mesh = "box.obj"', render="[render]\ntwo_sided = true")
    assert scene_warnings(two_sided) == []


def test_faces_seen_from_the_front(tmp_path):
    assert back_facing_fraction(scene_with(tmp_path)) == 0.0


# The examples that warn on purpose: no_light.toml shows the black image of a scene without light.
EXPECTED = {"no_light.toml": ["no light that the local integrator uses"]}


@pytest.mark.parametrize("example", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_the_examples_stay_quiet(example):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = api.load_scene(EXAMPLES / example)
        warn_scene_problems(scene)
    found = [str(w.message) for w in caught]
    expected = EXPECTED.get(example, [])
    assert len(found) == len(expected) and all(e in f for e, f in zip(expected, found)), found
