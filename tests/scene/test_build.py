"""Building a scene from its file: what is refused when the file is loaded."""
from __future__ import annotations

import pytest

from inei.errors import InputError
from tests.integrators.room import scene


def test_subsurface_needs_a_closed_mesh(tmp_path):
    open_plane = """
[materials.wax]
ior = 1.4
subsurface = { albedo = 0.9, mean_free_path = 0.1 }

[[objects]]
primitive = "plane"
size = [1, 1]
translate = [0, 1, 0]
material = "wax"
"""
    with pytest.raises(InputError) as error:
        scene(tmp_path, objects=open_plane)                  # refused when the file is loaded
    assert "closed" in error.value.problem and error.value.field == "objects[2]"
    assert error.value.file.endswith("scene.toml")


TWO_MATERIAL_OBJ = """mtllib two.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 1 1 0
usemtl red
f 1 2 3
usemtl blue
f 2 4 3
"""
TWO_MATERIAL_MTL = """newmtl red
Kd 0.8 0.1 0.1
newmtl blue
Kd 0.1 0.1 0.8
Ks 0.5 0.5 0.5
Ns 20
"""


def _two_material_scene(folder, object_keys: str):
    from inei.io.scene_file import load_scene

    (folder / "two.obj").write_text(TWO_MATERIAL_OBJ)
    (folder / "two.mtl").write_text(TWO_MATERIAL_MTL)
    (folder / "scene.toml").write_text(f"""
[materials.paint]
diffuse = [0.2, 0.6, 0.3]
shininess = 7

[[objects]]
mesh = "two.obj"
{object_keys}
""")
    return load_scene(folder / "scene.toml")


def test_an_objects_materials_replace_the_meshs_named_ones(tmp_path):
    scene = _two_material_scene(tmp_path, 'materials = { blue = "paint" }')
    red, paint = scene.objects[0].mesh.materials
    assert red.name == "red" and red.diffuse == pytest.approx((0.8, 0.1, 0.1))   # not named: as the MTL has it
    assert paint is scene.materials["paint"] and paint.shininess == 7


@pytest.mark.parametrize("keys, field, problem", [
    ('materials = { green = "paint" }', "objects[0].materials.green", "the mesh has no material of that name"),
    ('materials = { blue = "varnish" }', "objects[0].materials.blue", "unknown material 'varnish'"),
    ('material = "paint"\nmaterials = { blue = "paint" }', "objects[0]", "'materials' replaces a mesh file's"),
])
def test_a_replacement_must_name_a_mesh_material_and_a_scene_material(tmp_path, keys, field, problem):
    with pytest.raises(InputError) as error:
        _two_material_scene(tmp_path, keys)
    assert error.value.field == field and error.value.problem.startswith(problem)
