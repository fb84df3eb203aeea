"""The quick look (inei.api.quick_look_scene, ``inei render MESH``): framed, lit by the default rig, own materials."""
import numpy as np
import pytest
from typer.testing import CliRunner

import inei
from inei.api import is_mesh_file, quick_look_scene
from inei.cli import app
from inei.io.images import read_image
from inei.lights import DirectionalLight, PointLight
from tests.paths import ASSETS

SUZANNE = ASSETS / "common-3d-test-models/data/suzanne.obj"
BUNNY = ASSETS / "mitsuba-data/common/meshes/bunny.ply"
CORNELL = ASSETS / "cornellbox-mcguire/akuna/CornellBox-Original.obj"


def assert_filled_and_whole(image: np.ndarray):
    """The mesh is lit, lies wholly inside the image, and spans most of its narrower side."""
    covered = image.max(axis=2) > 0
    height, width = covered.shape
    rows, columns = np.flatnonzero(covered.any(axis=1)), np.flatnonzero(covered.any(axis=0))
    assert rows.size and columns.size
    assert 0 < rows[0] and rows[-1] < height - 1 and 0 < columns[0] and columns[-1] < width - 1
    assert rows[-1] - rows[0] > 0.6 * height or columns[-1] - columns[0] > 0.6 * width


@pytest.mark.parametrize("mesh", [SUZANNE, BUNNY], ids=["suzanne", "bunny"])
def test_a_quick_look_frames_and_lights_the_mesh(mesh):
    scene = quick_look_scene(mesh, 32, 32)
    assert [type(light) for light in scene.lights] == [PointLight, DirectionalLight]
    assert np.allclose(scene.lights[0].position, scene.camera.position)   # the headlight
    assert scene.settings.two_sided
    assert_filled_and_whole(inei.render(scene).image)


def test_a_quick_look_keeps_the_meshs_own_materials():
    scene = quick_look_scene(CORNELL, 32, 32)
    names = {material.name for material in scene.objects[0].mesh.materials}
    assert {"leftWall", "rightWall", "light"} <= names


def test_which_files_get_a_quick_look():
    assert is_mesh_file("a.obj") and is_mesh_file("b.PLY")
    assert not any(is_mesh_file(name) for name in ("scene.toml", "model.gltf", "model.glb", "notes.txt"))


def test_inei_render_mesh_takes_the_usual_overrides(tmp_path):
    output = tmp_path / "suzanne.png"
    result = CliRunner().invoke(app, ["render", str(SUZANNE), "-o", str(output), "--size", "40x24",
                                      "--shading", "flat", "--specular", "phong"])
    assert result.exit_code == 0, result.output
    image = read_image(output)
    assert image.shape[:2] == (24, 40)
    assert_filled_and_whole(image.astype(float))


def test_a_missing_mesh_is_one_line_and_status_2(tmp_path):
    result = CliRunner().invoke(app, ["render", str(tmp_path / "gone.obj"), "-o", str(tmp_path / "x.png")])
    assert result.exit_code == 2
    assert "gone.obj: mesh: file not found" in result.output


def test_a_quick_look_at_an_stl_file(tmp_path):
    from inei.geometry.primitives import teapot as make_teapot
    from tests.io.test_stl import write_binary

    teapot = make_teapot()
    write_binary(tmp_path / "teapot.stl", teapot.positions[teapot.faces].reshape(-1, 3))
    assert_filled_and_whole(inei.render(quick_look_scene(tmp_path / "teapot.stl", 32, 24)).image)


@pytest.mark.parametrize("mesh", [SUZANNE, BUNNY], ids=["obj", "ply"])
def test_load_scene_on_a_mesh_file_gives_the_quick_look(mesh, tmp_path):
    scene = inei.load_scene(mesh)
    assert scene.title == f"A quick look at {mesh.name}"
    assert (scene.camera.width, scene.camera.height) == (512, 512)
    small = inei.api.apply_overrides(scene, width=32, height=32)
    output = tmp_path / "cli.png"
    result = CliRunner().invoke(app, ["render", str(mesh), "-o", str(output), "--size", "32x32"])
    assert result.exit_code == 0, result.output
    # The CLI frames for the size it is given; a square one gives the same camera as 512 × 512
    inei.render(small).save(tmp_path / "api.png")
    assert np.array_equal(read_image(tmp_path / "api.png"), read_image(output))


def test_load_scene_on_a_mesh_confines_it_and_its_mtl_to_root(tmp_path):
    inside, outside = tmp_path / "inside", tmp_path / "outside"
    inside.mkdir(), outside.mkdir()
    (outside / "paint.mtl").write_text("newmtl red\nKd 1 0 0\n")
    (inside / "square.obj").write_text("mtllib ../outside/paint.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\n"
                                       "usemtl red\nf 1 2 3\n")
    assert inei.load_scene(inside / "square.obj").objects      # no root: any path
    with pytest.raises(inei.InputError, match="resolves outside the allowed folder"):
        inei.load_scene(inside / "square.obj", root=inside)
    with pytest.raises(inei.InputError, match="resolves outside the allowed folder"):
        inei.load_scene(inside / "square.obj", root=outside)
