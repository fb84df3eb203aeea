"""Scene files: size and nesting bounds before parsing, byte-order marks, and confinement to a root."""
import codecs
import os

import pytest

import inei
from inei.errors import InputError
from inei.io.inputs import SCENE_FILE_MAX_BYTES
from inei.io.scene_file import MAX_TOML_NESTING, read_scene_spec, toml_nesting

SCENE = """
[camera]
resolution = [8, 8]

[materials.m]
diffuse = 0.5

[[lights]]
type = "point"
position = [1, 1, 3]

[[objects]]
OBJECT
material = "m"
"""
TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
HDR_2X2 = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 2\n" + bytes([128, 128, 128, 129]) * 4


def scene_text(object_line='primitive = "sphere"') -> str:
    return SCENE.replace("OBJECT", object_line)


def refused(path, **options) -> InputError:
    with pytest.raises(InputError) as info:
        inei.load_scene(path, **options)
    assert "\n" not in str(info.value) and "Traceback" not in str(info.value)
    return info.value


# --- bounds before parsing ---------------------------------------------------------------

@pytest.mark.parametrize("value", ["[" * 5000 + "]" * 5000, "{a = " * 5000 + "1" + "}" * 5000,
                                   "[" * 100000])
def test_deep_nesting_is_refused_before_tomllib_recurses(tmp_path, value):
    path = tmp_path / "deep.toml"
    path.write_text(scene_text() + f"\n[extra]\nvalue = {value}\n")
    error = refused(path)
    assert error.field == "toml" and f"deeper than {MAX_TOML_NESTING}" in error.problem


def test_nesting_up_to_the_limit_reaches_the_schema(tmp_path):
    path = tmp_path / "ok.toml"
    depth = MAX_TOML_NESTING - 1  # one level for the [extra] header's line is not counted: it closes
    path.write_text(scene_text() + f"\n[extra]\nvalue = {'[' * depth}1{']' * depth}\n")
    assert refused(path).line().endswith("extra: unknown key")


def test_brackets_in_strings_and_comments_do_not_count():
    brackets = "[" * 100
    assert toml_nesting(f'a = "{brackets}"\nb = \'{brackets}\'\n# {brackets}\nc = """\n{brackets}\n"""') is None
    assert toml_nesting(f"a = '''{brackets}'''\nb = \"\\\"{brackets}\"") is None
    assert toml_nesting("a = " + "[" * 40) == 1
    assert toml_nesting("x = 1\n\na = " + "{b = " * 40) == 3


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(codecs.BOM_UTF8 + scene_text().encode())
    assert read_scene_spec(path).camera.resolution[0] == 8


def test_text_that_is_not_utf8(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(scene_text().encode() + b'title = "\xe9"\n')
    assert "not UTF-8" in refused(path).problem


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_scene_is_refused_without_hanging(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    assert refused(fifo).line() == f"{fifo}: scene: not a regular file"


def test_dev_zero_is_refused():
    assert refused("/dev/zero").problem == "not a regular file"


def test_a_two_gigabyte_sparse_scene_is_refused_unread(tmp_path):
    path = tmp_path / "sparse.toml"
    with open(path, "wb") as file:
        file.truncate(2 * 10**9)
    assert f"over the limit of {SCENE_FILE_MAX_BYTES // 2**20}.0 MiB" in refused(path).problem


# --- confinement -------------------------------------------------------------------------

@pytest.fixture
def root(tmp_path):
    """A root folder with a scene folder in it, and files outside the root."""
    inside = tmp_path / "root"
    (inside / "scenes").mkdir(parents=True)
    (inside / "meshes").mkdir()
    (inside / "meshes" / "tri.obj").write_text(TRIANGLE_OBJ)
    (tmp_path / "outside.obj").write_text(TRIANGLE_OBJ)
    (tmp_path / "outside.hdr").write_bytes(HDR_2X2)
    (tmp_path / "outside.mtl").write_text("secret-line: do not print\n")
    return inside


def write_scene(root, object_line, extra=""):
    path = root / "scenes" / "scene.toml"
    path.write_text(scene_text(object_line) + extra)
    return path


def test_a_scene_inside_the_root_loads(root):
    scene = inei.load_scene(write_scene(root, 'mesh = "../meshes/tri.obj"'), root=root)
    assert len(scene.objects) == 1


@pytest.mark.parametrize("reference", ["../../outside.obj", "../meshes/../../outside.obj", "ABSOLUTE"])
def test_mesh_references_out_of_the_root_are_refused(root, reference):
    reference = reference.replace("ABSOLUTE", str(root.parent / "outside.obj"))
    path = write_scene(root, f'mesh = "{reference}"')
    error = refused(path, root=root)
    assert error.file == str(path) and error.field == "objects[0].mesh"
    assert "resolves outside the allowed folder" in error.problem
    assert len(inei.load_scene(path).objects) == 1  # without a root, as the CLI loads it


def test_a_symlink_out_of_the_root_is_refused(root):
    (root / "meshes" / "link.obj").symlink_to(root.parent / "outside.obj")
    error = refused(write_scene(root, 'mesh = "../meshes/link.obj"'), root=root)
    assert error.field == "objects[0].mesh" and "'../meshes/link.obj' resolves outside" in error.problem


def test_a_symlinked_folder_out_of_the_root_is_refused(root):
    (root / "linked").symlink_to(root.parent)
    refused(write_scene(root, 'mesh = "../linked/outside.obj"'), root=root)


def test_mtllib_out_of_the_root_is_refused_and_its_contents_never_shown(root):
    (root / "meshes" / "m.obj").write_text("mtllib ../../outside.mtl\n" + TRIANGLE_OBJ)
    error = refused(write_scene(root, 'mesh = "../meshes/m.obj"'), root=root)
    assert error.file.endswith("m.obj") and error.field == "line 1"
    assert "resolves outside the allowed folder" in error.problem and "secret" not in error.line()


def test_mtllib_by_absolute_path_out_of_the_root_is_refused(root):
    (root / "meshes" / "m.obj").write_text(f"mtllib {root.parent / 'outside.mtl'}\n" + TRIANGLE_OBJ)
    assert "resolves outside" in refused(write_scene(root, 'mesh = "../meshes/m.obj"'), root=root).problem


def test_a_texture_out_of_the_root_is_refused(root):
    (root / "meshes" / "t.mtl").write_text("newmtl a\nKd 1 1 1\nmap_Kd ../../../etc/passwd\n")
    (root / "meshes" / "m.obj").write_text("mtllib t.mtl\nusemtl a\n" + TRIANGLE_OBJ)
    error = refused(write_scene(root, 'mesh = "../meshes/m.obj"'), root=root)
    assert error.file.endswith("t.mtl") and error.field == "line 3" and "resolves outside" in error.problem


def test_an_environment_map_out_of_the_root_is_refused(root):
    envmap = '\n[[lights]]\ntype = "envmap"\npath = "../../outside.hdr"\n'
    path = write_scene(root, 'primitive = "sphere"', envmap.replace("[[lights]]", "[render]\nintegrator = \"path\"\n"
                                                                    "\n[[lights]]"))
    error = refused(path, root=root)
    assert "resolves outside the allowed folder" in error.line() and "'../../outside.hdr'" in error.line()


def test_the_scene_file_itself_must_lie_in_the_root(root):
    path = root.parent / "scene.toml"
    path.write_text(scene_text())
    error = refused(path, root=root)
    assert error.field == "scene" and "resolves outside" in error.problem


def test_render_passes_the_root_on(root):
    path = write_scene(root, 'mesh = "../../outside.obj"')
    with pytest.raises(InputError, match="resolves outside the allowed folder"):
        inei.render(path, root=root)


def test_toml_and_schema_messages_quote_keys_briefly(tmp_path):
    path = tmp_path / "keys.toml"
    path.write_text(scene_text() + "\n[extra]\nvalue = {" + "k" * 300 + " = 1, " + "k" * 300 + " = 2}\n")
    error = refused(path)
    assert error.field == "toml" and "k" * 41 not in error.problem and "(at line" in error.problem
    path.write_text(scene_text() + "\n[" + "k" * 300 + "]\nx = 1\n")
    error = refused(path)
    assert error.problem == "unknown key" and "k" * 41 not in error.line()
