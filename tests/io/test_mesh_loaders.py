"""The mesh loader registry: suffix dispatch, options and errors."""
import warnings

import pytest

from inei.errors import InputError
from inei.io.meshes import MESH_LOADERS, load_mesh
from inei.io.obj import load_obj
from inei.io.ply import load_ply
from tests.paths import ASSETS

needs_assets = pytest.mark.skipif(not ASSETS.exists(), reason="shared assets not present")

TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def test_registry_maps_suffixes_to_loaders():
    from inei.io.gltf import load_gltf
    from inei.io.stl import load_stl

    assert MESH_LOADERS == {".obj": load_obj, ".ply": load_ply, ".stl": load_stl, ".gltf": load_gltf,
                            ".glb": load_gltf}


@needs_assets
def test_upper_case_suffix():
    mesh = load_mesh(ASSETS / "trimesh" / "models" / "cube.OBJ")
    assert len(mesh.faces) == 12 and mesh.name == "cube"


@needs_assets
def test_ply_accepts_the_shared_options():
    mesh = load_mesh(ASSETS / "trimesh" / "models" / "tet.ply", strict_materials=True)
    assert len(mesh.faces) == 4


def test_options_reach_the_loader(tmp_path):
    path = tmp_path / "m.obj"
    path.write_text("mtllib absent.mtl\n" + TRIANGLE_OBJ)
    with pytest.warns(UserWarning, match="absent.mtl"):
        load_mesh(path)
    with pytest.raises(InputError) as info:
        load_mesh(path, strict_materials=True)
    assert info.value.field == "line 1" and "absent.mtl" in str(info.value)


def test_string_paths(tmp_path):
    path = tmp_path / "m.obj"
    path.write_text(TRIANGLE_OBJ)
    assert len(load_mesh(str(path)).faces) == 1


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as info:
        load_mesh(tmp_path / "nothing.obj")
    assert (info.value.file, info.value.field, info.value.problem) == (str(tmp_path / "nothing.obj"), "mesh",
                                                                       "file not found")


def test_a_folder_is_not_a_mesh(tmp_path):
    folder = tmp_path / "dir.obj"
    folder.mkdir()
    with pytest.raises(InputError, match="not a file"):
        load_mesh(folder)


@pytest.mark.parametrize("name", ["mesh.3ds", "mesh"])
def test_unsupported_suffix(tmp_path, name):
    path = tmp_path / name
    path.write_text("x")
    with pytest.raises(InputError) as info:
        load_mesh(path)
    assert info.value.field == "mesh" and str(path) in str(info.value)
    assert "unsupported mesh format" in str(info.value) and ".glb, .gltf, .obj, .ply, .stl" in str(info.value)


@pytest.mark.parametrize("name", ["scene.gltf", "scene.glb"])
def test_a_gltf_that_is_not_one_is_one_line(tmp_path, name):
    path = tmp_path / name
    path.write_text("x")
    with pytest.raises(InputError) as info:
        load_mesh(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


@pytest.mark.slow
@needs_assets
def test_every_staged_obj_and_ply_loads_or_fails_with_an_input_error():
    """No traceback for any staged file: each one gives a mesh or an InputError."""
    files = [p for p in ASSETS.rglob("*") if p.suffix.lower() in MESH_LOADERS and p.stat().st_size < 3_000_000]
    assert len(files) > 100
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for path in files:
            try:
                mesh = load_mesh(path)
            except InputError as error:
                assert error.file == str(path) and "\n" not in str(error)
                assert len(error.problem) < 200  # no file contents, only a short token
                continue
            assert len(mesh.faces) > 0 and mesh.faces.max() < len(mesh.positions)
            assert mesh.face_materials.max() < len(mesh.materials)


@pytest.mark.slow
@needs_assets
def test_every_staged_image_map_and_library_reads_or_fails_with_one_line(capfd):
    """HDR, EXR, PNG, JPEG and MTL files of the peers: a result or a one-line InputError, nothing printed."""
    from inei.io.envmap import read_envmap
    from inei.io.images import read_image
    from inei.io.mtl import read_mtl

    readers = {".hdr": read_envmap, ".exr": read_envmap, ".png": read_image, ".jpg": read_image,
               ".mtl": read_mtl}
    files = [p for p in ASSETS.rglob("*") if p.suffix.lower() in readers and p.stat().st_size < 8_000_000]
    assert len(files) > 50
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for path in files:
            try:
                readers[path.suffix.lower()](path)
            except InputError as error:
                assert "\n" not in str(error) and len(error.problem) < 200, str(error)
    assert capfd.readouterr() == ("", "")
