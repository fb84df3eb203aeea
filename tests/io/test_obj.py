"""OBJ reader against the tinyobjloader, assimp, trimesh and McGuire test files.

Where our contract differs from a peer's expectation it is said in the test: a file with
no faces is an error here (tinyobjloader and assimp load it empty), and so is an index
out of range (assimp's ``invalid_normals_uvs`` loads).
"""
import warnings
from pathlib import Path

import numpy as np
import pytest

from inei.errors import InputError
from inei.geometry.polygons import newell_normal
from inei.io.obj import load_obj, read_obj
from tests.paths import ASSETS

TINYOBJ = ASSETS / "tinyobjloader" / "models"
ASSIMP = ASSETS / "assimp" / "test" / "models" / "OBJ"
TRIMESH = ASSETS / "trimesh" / "models"
MCGUIRE = ASSETS / "cornellbox-mcguire"

pytestmark = pytest.mark.skipif(not ASSETS.exists(), reason="shared assets not present")


def write(tmp_path: Path, text: str, name: str = "inline.obj", encoding: str = "utf-8") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return path


def quietly(path, **options):
    """Read and fail on any warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return read_obj(path, **options)


def with_warnings(path, **options):
    """Read, returning the ObjFile and the warning messages."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        obj = read_obj(path, **options)
    return obj, [str(w.message) for w in caught]


def expect_error(path, field, *words, **options) -> InputError:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError) as info:
            load_obj(path, **options)
    error = info.value
    text = str(error)
    assert str(path) in text and error.file == str(path)
    assert error.field == field and field in text
    for word in words:
        assert word in text, text
    return error


def polygon_faces(path):
    """The face lines of a file as lists of 0-based position indices (positive indices only)."""
    faces = []
    for line in Path(path).read_text().splitlines():
        tokens = line.split()
        if tokens and tokens[0] == "f" and len(tokens) > 3:
            faces.append([int(token.split("/")[0]) - 1 for token in tokens[1:]])
    return faces


def check_triangulation(path):
    """Triangles tile each polygon: n - 2 per polygon, none flipped against the polygon's
    normal, projected areas summing to the polygon's (so none overlap)."""
    mesh = load_obj(path)
    positions = np.array([[float(c) for c in line.split()[1:4]] for line in Path(path).read_text().splitlines()
                          if line.startswith("v ")])
    polygons = polygon_faces(path)
    assert len(mesh.faces) == sum(len(p) - 2 for p in polygons)
    a, b, c = (mesh.positions[mesh.faces[:, k]] for k in range(3))
    vector_areas = np.cross(b - a, c - a) / 2
    start = 0
    for polygon in polygons:
        normal = newell_normal(positions[polygon] - positions[polygon].mean(axis=0)) / 2
        unit = normal / np.linalg.norm(normal)
        projected = vector_areas[start:start + len(polygon) - 2] @ unit
        assert (projected >= -1e-12 * np.linalg.norm(normal)).all()  # zero where corners repeat (issue 319)
        assert projected.sum() == pytest.approx(np.linalg.norm(normal), rel=1e-9)
        start += len(polygon) - 2
    return mesh


# ------------------------------------------------------------------ tinyobjloader

def test_zero_index_fails_issue_140():
    expect_error(TINYOBJ / "issue-140-zero-face-idx.obj", "line 16", "index 0")


def test_relative_vertex_index_before_any_vertex_fails():
    expect_error(TINYOBJ / "invalid-relative-vertex-index.obj", "line 1", "-4", "0 defined")


def test_relative_texture_index_out_of_range_fails():
    expect_error(TINYOBJ / "invalid-relative-texture-index.obj", "line 2", "texture coordinate", "-2")


def test_only_degenerate_faces_means_no_faces():
    # tinyobjloader loads this with 0 indices; a mesh without faces is an error for us
    expect_error(TINYOBJ / "invalid-face-definition.obj", "faces", "mesh has no faces")


def test_issue_295_huge_coordinates_triangulate_to_28_triangles():
    obj = quietly(TINYOBJ / "issue-295-trianguation-failure.obj")
    assert len(obj.mesh.faces) == 28 and obj.mesh.faces.size == 84
    assert (obj.mesh.face_areas > 0.49).all()  # unit quads, halved: none degenerate
    assert obj.mesh.face_areas.sum() == pytest.approx(14.0)
    check_triangulation(TINYOBJ / "issue-295-trianguation-failure.obj")


@pytest.mark.parametrize("name", ["issue-319-002.obj", "issue-319-003.obj", "issue-330.obj"])
def test_concave_and_far_polygons_are_ear_clipped(name):
    check_triangulation(TINYOBJ / name)


@pytest.mark.parametrize("name", ["leading-decimal-dot-issue-201.obj",
                                  "leading-zero-in-exponent-notation-issue-210.obj"])
def test_leading_decimal_dot_and_exponent_zeros(name):
    mesh = load_obj(TINYOBJ / name)
    np.testing.assert_allclose(mesh.positions[0], [0.08, -70.0, -5.532511])
    np.testing.assert_allclose(mesh.positions[1], [0.575869, -0.666304, 5.896140])


def test_nan_and_inf_vertices_fail():
    expect_error(TINYOBJ / "test-nan.obj", "line 12", "nan", "not a finite number")


def test_cube_has_six_groups_and_inherits_the_material():
    obj = quietly(TINYOBJ / "cube.obj")
    assert obj.groups == ["front cube", "back cube", "right cube", "top cube", "left cube", "bottom cube"]
    assert len(obj.mesh.faces) == 12 and len(obj.mesh.positions) == 8
    names = [m.name for m in obj.mesh.materials]
    back = obj.face_groups == 1
    assert {names[i] for i in obj.mesh.face_materials[back]} == {"white"}  # no usemtl: inherits
    red = obj.mesh.materials[names.index("red")]
    assert red.diffuse == (1.0, 0.0, 0.0)


def test_vertex_colours_are_ignored():
    plain, coloured = load_obj(TINYOBJ / "cube.obj"), load_obj(TINYOBJ / "cube-vertexcol.obj")
    np.testing.assert_array_equal(plain.positions, coloured.positions)
    np.testing.assert_array_equal(plain.faces, coloured.faces)


def test_w_component_divides():
    plain, homogeneous = load_obj(TINYOBJ / "cube.obj"), load_obj(TINYOBJ / "cube-vertex-w-component.obj")
    w = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    np.testing.assert_allclose(homogeneous.positions, plain.positions / w[:, None])


def test_several_mtllib_names_load_the_one_that_exists_issue_112():
    with pytest.warns(UserWarning, match="invalid-file-aaa.mtl"):
        obj = read_obj(TINYOBJ / "mtllib-multiple-files-issue-112.obj", strict_materials=True)
    assert len(obj.material_records) == 1 and len(obj.material_libraries) == 1
    assert [m.name for m in obj.mesh.materials] == ["default"]


def test_escaped_spaces_in_mtllib_names_issue_46():
    with pytest.warns(UserWarning, match="invalid file with spaces.mtl"):
        obj = read_obj(TINYOBJ / "mtl filename with whitespace issue46.obj")
    assert list(obj.material_records) == ["green"]
    assert [m.name for m in obj.mesh.materials] == ["green"]


def test_mtl_search_paths_issue_244():
    path = TINYOBJ / "issue-244-mtl-searchpaths.obj"
    obj = quietly(path, search_paths=[TINYOBJ.parent / "tests" / "assets"])
    assert len(obj.groups) == 2 and len(obj.mesh.materials) == 2
    with pytest.warns(UserWarning, match="issue-244.mtl"):
        read_obj(path)
    expect_error(path, "line 2", "issue-244.mtl", "not found", strict_materials=True)


def test_mtl_beside_an_obj_in_another_folder_issue_177():
    obj = quietly(TINYOBJ.parent / "tests" / "issue-177.obj")
    assert len(obj.mesh.faces) > 0 and obj.material_libraries


def test_usemtl_before_o_issue_235():
    obj = quietly(TINYOBJ / "issue-235-usemtl-then-o.obj")
    assert obj.groups == ["Plane.001", "Plane"]
    assert [m.name for m in obj.mesh.materials] == ["None", "None1"]
    np.testing.assert_array_equal(obj.mesh.face_materials, [0, 1])


def test_usemtl_on_the_last_line_issue_104():
    obj = quietly(TINYOBJ / "usemtl-issue-104.obj")
    assert len(obj.groups) == 1 and len(obj.mesh.faces) == 6


def test_trailing_whitespace_after_usemtl_issue_246():
    obj = quietly(TINYOBJ / "issue-246-usemtl-whitespace.obj")
    assert [m.name for m in obj.mesh.materials] == ["1"]


def test_group_after_usemtl_and_indented_newmtl_issue_138():
    obj = quietly(TINYOBJ / "issue-138.obj")
    assert obj.groups == ["test1", "test2"] and len(obj.mesh.materials) == 2


@pytest.mark.parametrize("name", ["line-prim.obj", "points-prim.obj", "issue-356-leading-spaces-newmtl.obj"])
def test_lines_points_and_faceless_files_have_no_faces(name):
    expect_error(TINYOBJ / name, "faces", "mesh has no faces")


@pytest.mark.parametrize("name", ["catmark_torus_creases0.obj", "skin-weight.obj", "issue-161-inconsistent-f.obj",
                                  "issue-162-smoothing-group.obj", "smoothing-normal.obj",
                                  "smoothing-group-two-squares.obj", "usemtl-issue-68.obj", "map-bump.obj",
                                  "refl.obj", "pbr-mat-ext.obj", "texture-options-issue-85.obj",
                                  "texture-filename-with-whitespace.obj", "colorspace-issue-184.obj",
                                  "issue-248-texres-texopt.obj", "norm-texopt.obj", "issue-92.obj",
                                  "cornell_box_multimaterial.obj", "no_material.obj"])
def test_other_tinyobjloader_files_load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_obj(TINYOBJ / name)
    assert len(mesh.faces) > 0 and np.isfinite(mesh.positions).all()
    assert mesh.face_materials.max() < len(mesh.materials)


def test_inconsistent_corners_drop_normals_issue_161():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_obj(TINYOBJ / "issue-161-inconsistent-f.obj")
    assert mesh.uvs is None  # some corners have vt, some do not


def test_embree_cornell_box():
    obj = quietly(TINYOBJ / "cornell_box.obj")
    assert len(obj.groups) == 8 and len(obj.mesh.faces) == 36
    light = next(m for m in obj.mesh.materials if m.name == "light")
    assert light.ambient == (20.0, 20.0, 20.0) and light.emission == (0.0, 0.0, 0.0)  # Ka, not Ke
    assert obj.material_libraries == [TINYOBJ / "cornell_box.mtl"]


def test_usemtl_without_mtllib():
    with pytest.warns(UserWarning, match="not defined"):
        mesh = load_obj(TINYOBJ / "missing_material_file.obj")
    assert {m.name for m in mesh.materials} == {"white", "light", "green", "red"}
    assert all(m.diffuse == (0.8, 0.8, 0.8) for m in mesh.materials)  # defaults
    expect_error(TINYOBJ / "missing_material_file.obj", "line 11", "usemtl 'white'", strict_materials=True)


# ------------------------------------------------------------------ assimp

def test_utf16_big_endian_with_bom_and_crlf():
    with pytest.warns(UserWarning, match="Default"):  # usemtl without mtllib
        mesh = load_obj(ASSIMP / "box_UTF16BE.obj")
    assert len(mesh.positions) == 8 and len(mesh.faces) == 12
    np.testing.assert_array_equal(np.abs(mesh.positions), 0.5)


@pytest.mark.parametrize("name", ["box.obj", "box_longline.obj", "box_without_lineending.obj", "testmixed.obj"])
def test_plain_boxes(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_obj(ASSIMP / name)
    assert len(mesh.positions) == 8
    assert len(mesh.faces) == (944 if name == "box_longline.obj" else 12)


def test_long_face_line_is_one_polygon():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_obj(ASSIMP / "box_longline.obj")
    longest = max(len(line.split()) - 1 for line in (ASSIMP / "box_longline.obj").read_text().splitlines()
                  if line.startswith("f "))
    assert longest > 100 and len(mesh.faces) >= longest - 2


def test_mtllib_with_dot_slash_and_names_with_spaces_and_commas():
    obj, found = with_warnings(ASSIMP / "box_mat_with_spaces.obj")
    assert found == [f"{ASSIMP / 'box_spaces.mtl'}: d: parsed but not used by the renderers (ignored)"]  # Windows: d 0.5
    (material,) = obj.mesh.materials
    assert material.name == "Material name with many, many spaces"
    assert material.diffuse == (0.2, 0.2, 0.2) and material.specular == (0.9, 0.9, 0.9)


def test_usemtl_name_with_inner_and_trailing_spaces():
    obj = quietly(ASSIMP / "space_in_material_name.obj")
    assert [m.name for m in obj.mesh.materials] == ["Hard Shiny Plastic White"]
    assert obj.mesh.materials[0].diffuse == (0.141176, 0.184314, 0.411765)


def test_concave_lightwave_polygon():
    mesh = check_triangulation(ASSIMP / "concave_polygon.obj")
    polygon_normal = newell_normal(mesh.positions[mesh.faces].reshape(-1, 3)[None])  # any: all agree below
    assert (mesh.face_normals @ (polygon_normal[0] / np.linalg.norm(polygon_normal[0])) > 0.99).all()


def test_number_formats_malformed_exponent_fails():
    expect_error(ASSIMP / "number_formats.obj", "line 11", "3.1+e2", "not a number")


def test_number_formats_well_formed_ones_parse(tmp_path):
    text = "\n".join(line for line in (ASSIMP / "number_formats.obj").read_text().splitlines()
                     if "+e" not in line and "-e" not in line)
    mesh = load_obj(write(tmp_path, text))
    expected = {(0, 0, 0), (1, 2, 3), (-1, -2, -3)}
    assert {tuple(p) for p in mesh.positions.tolist()} == expected  # f 1 2 4 uses these three


@pytest.mark.parametrize("value, expected", [("2.", 2.0), ("+1", 1.0), ("1e2", 100.0), ("2.e1", 20.0),
                                             ("1E2", 100.0), ("1e+2", 100.0), ("1e-2", 0.01),
                                             (".8e-1", 0.08), ("-.7e+02", -70.0)])
def test_number_grammar(tmp_path, value, expected):
    mesh = load_obj(write(tmp_path, f"v {value} 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n"))
    assert mesh.positions[0, 0] == expected


@pytest.mark.parametrize("value", ["3.1+e2", "3.1-e2", "1_0", "0x1p3", "1e", "--1", "1.#INF", "inf", "nan", "1e999"])
def test_malformed_or_non_finite_numbers_fail(tmp_path, value):
    path = write(tmp_path, f"v 0 1 0\nv {value} 0 0\nv 0 0 1\nf 1 2 3\n")
    expect_error(path, "line 2", repr(value))


def test_mtllib_points_to_a_missing_file():
    obj, messages = with_warnings(ASSIMP / "cube_mtllib_after_g.obj")
    assert any("cube_mtllib_after_g.mat" in m and "line 2" in m for m in messages)
    assert [m.name for m in obj.mesh.materials] == ["MyMaterial"]  # the usemtl name, default values
    expect_error(ASSIMP / "cube_mtllib_after_g.obj", "line 2", "cube_mtllib_after_g.mat", "not found",
                 strict_materials=True)


def test_empty_usemtl_and_newmtl_names_issue_1111():
    obj = quietly(ASSIMP / "empty_mat.obj", strict_materials=True)
    (material,) = obj.mesh.materials
    assert material.name == "" and material.diffuse == (0.8, 0.8, 0.8)
    assert "" in obj.material_records


def test_mtl_in_a_sub_folder_resolves_textures_beside_it():
    obj, messages = with_warnings(ASSIMP / "mtl_different_folder.obj")
    assert any("mtl_different_folder.mtl: line 12: map_kd 'image.jpg'" in message and "not found" in message
               for message in messages)  # the asset lacks the image: the material goes without it
    assert not any("map_kd: parsed but not used" in message for message in messages)  # textures are used
    record = obj.material_records["Whatever"]
    assert record.textures["map_kd"].path == ASSIMP / "folder" / "image.jpg"
    assert obj.mesh.materials[0].name == "Whatever"


@pytest.mark.parametrize("name", ["cube_with_vertexcolors.obj", "cube_with_vertexcolors_uni.obj"])
def test_assimp_vertex_colour_cubes(name):
    mesh = quietly(ASSIMP / name).mesh
    assert len(mesh.faces) == 12


def test_only_some_vertices_with_colours():
    mesh = quietly(ASSIMP / "only_a_part_of_vertexcolors.obj").mesh
    assert len(mesh.positions) == 5 and len(mesh.faces) == 3


@pytest.mark.parametrize("name", ["point_cloud.obj", "testpoints.obj", "testline.obj"])
def test_points_and_lines_have_no_faces(name):
    # assimp loads these as point/line meshes; we render triangles only
    expect_error(ASSIMP / name, "faces", "mesh has no faces")


def test_groups_sharing_vertices():
    obj = read_obj(ASSIMP / "regr_3429812.obj")
    assert obj.groups == ["rectangle", "triangle1", "triangle2"]
    assert len(obj.mesh.positions) == 4 and len(obj.mesh.faces) == 4


def test_spider_with_windows_texture_paths():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # one vn is 0 0 0
        obj = read_obj(ASSIMP / "spider.obj")
    assert len(obj.material_records) == 5
    texture = obj.material_records["Skin"].textures["map_kd"]
    assert texture.filename.startswith(".\\") and texture.path.exists()
    np.testing.assert_allclose(np.linalg.norm(obj.mesh.normals, axis=1), 1.0)


# inline cases from assimp's utObjImportExport.cpp (no data file)

def test_relative_indices(tmp_path):
    path = write(tmp_path, "v -0.5 0 0.4\nv -0.5 0 -0.8\nv -0.5 1 -0.8\nv -0.5 1 0.4\nf -4 -3 -2 -1\n")
    mesh = load_obj(path)
    assert len(mesh.positions) == 4
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2], [0, 2, 3]])


def test_homogeneous_coordinates(tmp_path):
    path = write(tmp_path, "v -0.5 0 0.4 0.5\nv -0.5 0 -0.8 1.0\nv 0.5 1 -0.8 0.5\nf 1 2 3\n")
    np.testing.assert_allclose(load_obj(path).positions[0], [-1.0, 0.0, 0.8])


def test_homogeneous_w_zero_fails(tmp_path):
    path = write(tmp_path, "v -0.5 0 0.4 0.\nv -0.5 0 -0.8 1.0\nv 0.5 1 -0.8 0.5\nf 1 2 3\n")
    expect_error(path, "line 1", "w = 0")


def test_zero_based_index_fails(tmp_path):
    path = write(tmp_path, "v -0.5 0 0.4\nv -0.5 0 -0.8\nv -0.5 1 -0.8\nf 0 1 2\n")
    expect_error(path, "line 4", "index 0")


def test_line_continuation(tmp_path):
    path = write(tmp_path, "v -0.5 -0.5 0.5\nv -0.5 \\\n  -0.5 -0.5\nv -0.5 \\\n   0.5 \\\n   -0.5\nf 1 2 3\n")
    mesh = load_obj(path)
    np.testing.assert_allclose(mesh.positions, [[-0.5, -0.5, 0.5], [-0.5, -0.5, -0.5], [-0.5, 0.5, -0.5]])
    assert len(mesh.faces) == 1


def test_error_lines_count_physical_lines_after_a_continuation(tmp_path):
    path = write(tmp_path, "v 0 0 \\\n 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    expect_error(path, "line 5", "out of range")


def test_texture_slot_in_a_file_without_vt(tmp_path):
    text = "v 0 0 0\n" * 10 + "v 10 0 0\nv 0 10 0\n" + "vn 0 0 1\n" * 12 + "f 10/10 11/11 12/12\n"
    with pytest.warns(UserWarning, match="no texture coordinates"):
        mesh = load_obj(write(tmp_path, text))
    assert len(mesh.faces) == 1 and mesh.uvs is None


def test_out_of_range_normal_and_uv_fail(tmp_path):
    # assimp's invalid_normals_uvs loads this; an index out of range is an error for us
    path = write(tmp_path, "v -0.5 0 0.4\nv -0.5 0 -0.8\nv -0.5 1 -0.8\nvt 0 0\nvn 0 1 0\nf 1/1/1 1/1/1 2/2/2\n")
    expect_error(path, "line 6", "out of range")


def test_garbage_line_after_vertices_only(tmp_path):
    path = write(tmp_path, "v 0 0 0\nv 0 0 1\nv 0 1 0\nv 0 1 1\nB")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expect_error(path, "faces", "mesh has no faces")


def test_trailing_garbage_token_on_a_face_fails(tmp_path):
    path = write(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 B\n")
    expect_error(path, "line 4", "'B'")


def test_out_of_range_positive_index_fails(tmp_path):
    path = write(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n")
    expect_error(path, "line 5", "vertex index 4", "3 defined")


@pytest.mark.parametrize("face", ["1/1/1 2/2/2 3/3/3", "-3/-3/-3 -2/-2/-2 -1/-1/-1", "1/1/1 -2/-2/-2 3/3/3",
                                  "1/1/1\t2/2/2  3/3/3 # comment"])
def test_face_forms_agree(tmp_path, face):
    header = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n"
    mesh = load_obj(write(tmp_path, header + f"f {face}\n"))
    assert mesh.faces.tolist() == [[0, 1, 2]]
    np.testing.assert_array_equal(mesh.uvs, [[0, 0], [1, 0], [0, 1]])


def test_unknown_statement_warns(tmp_path):
    path = write(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nB\nf 1 2 3\n")
    with pytest.warns(UserWarning, match="'B' \\(line 4\\)"):
        assert len(load_obj(path).faces) == 1


# ------------------------------------------------------------------ trimesh

def test_joined_tetrahedra_reindexing():
    obj = quietly(TRIMESH / "joined_tetrahedra.obj")
    mesh = obj.mesh
    assert len(mesh.positions) == 15 and len(mesh.faces) == 8  # every position×normal pair used
    assert obj.groups == ["", "bottom"]
    for group in range(2):
        assert len(np.unique(mesh.faces[obj.face_groups == group])) == 9
    # each vertex carries its normal, unchanged
    normals = {tuple(n) for n in np.round(mesh.normals, 7)}
    assert normals == {(1.0, 0.0, 0.0), (-0.5, 0.8660254, 0.0), (-0.5, -0.8660254, 0.0)}


def test_negative_indices_cube():
    mesh = quietly(TRIMESH / "negative_indices.obj").mesh
    assert len(mesh.faces) == 12 and mesh.uvs is not None and mesh.normals is not None
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)


def test_nan_colours_are_ignored():
    mesh = quietly(TRIMESH / "nancolor.obj").mesh
    assert len(mesh.positions) == 8 and np.isfinite(mesh.positions).all()


def test_two_corner_face_is_dropped():
    obj, messages = with_warnings(TRIMESH / "notenoughindices.obj")
    assert any("dropped 1 face(s) with fewer than 3 corners" in m for m in messages)
    assert len(obj.mesh.faces) == 1


def test_pentagon_and_octagon():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert len(load_obj(TRIMESH / "polygonfaces.obj").faces) == 3
        wallhole = load_obj(TRIMESH / "wallhole.obj")
    assert (wallhole.face_areas > 0).all()


def test_single_shared_normal():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_obj(TRIMESH / "singlevn.obj")
    assert np.allclose(mesh.normals, mesh.normals[0])


def test_group_without_faces_is_not_listed():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        obj = read_obj(TRIMESH / "obj_with_no_face_in_chunk.obj")
    assert obj.groups == ["group2"]


def test_group_names_containing_f():
    expect_error(TRIMESH / "face_in_group_name.obj", "faces", "mesh has no faces")  # one vertex, no face
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        obj = read_obj(TRIMESH / "face_in_group_name_mid_file.obj")
    assert len(obj.mesh.faces) == 2 and any(" f " in f" {g} " for g in obj.groups)


def test_two_objects():
    obj = quietly(TRIMESH / "two_objects.obj")
    assert obj.groups == ["cube", "tetra"]


def test_missing_mtl_is_not_fatal_unless_strict():
    obj, messages = with_warnings(TRIMESH / "jacked.obj")
    assert any("nonexistent.mtl" in m for m in messages)
    assert any("'material0' are not defined" in m for m in messages)
    assert obj.mesh.materials[0].name == "material0"
    expect_error(TRIMESH / "jacked.obj", "line 2", "nonexistent.mtl", strict_materials=True)


@pytest.mark.parametrize("name", ["empty.obj", "emptyIO/obj_empty.obj", "emptyIO/obj_points.obj",
                                  "emptyIO/obj_wireframe.obj"])
def test_empty_obj_files(name):
    expect_error(TRIMESH / name, "faces", "mesh has no faces")


@pytest.mark.parametrize("name", ["box.obj", "cube_compressed.obj", "cubevt.obj", "textured_tetrahedron.obj",
                                  "tube.obj", "not_convex.obj"])
def test_other_trimesh_files_load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = load_obj(TRIMESH / name)
    assert len(mesh.faces) > 0


# ------------------------------------------------------------------ McGuire Cornell box

def test_mcguire_cornell_box():
    path = MCGUIRE / "akuna" / "CornellBox-Original.obj"
    assert b"\r\n" in path.read_bytes() and b"\t" in path.read_bytes()
    obj = quietly(path, strict_materials=True)
    mesh = obj.mesh
    names = [m.name for m in mesh.materials]
    assert names == ["floor", "ceiling", "backWall", "rightWall", "leftWall", "shortBox", "tallBox", "light"]
    group_lines = [line for line in path.read_text().splitlines() if line.startswith("g ")]
    assert len(group_lines) == 8
    # the file puts each box's faces before its g line, so g tallBox holds no faces
    assert obj.groups == ["floor", "ceiling", "backWall", "rightWall", "leftWall", "shortBox", "light"]
    assert len(mesh.faces) == 36  # 18 quads
    light = mesh.materials[names.index("light")]
    assert light.emission == (17.0, 12.0, 4.0) and light.diffuse == (0.78, 0.78, 0.78)
    red = mesh.materials[names.index("leftWall")]
    assert red.diffuse == (0.63, 0.065, 0.05)
    light_faces = mesh.faces[mesh.face_materials == names.index("light")]
    np.testing.assert_allclose(mesh.positions[light_faces][..., 1], 1.98)
    assert (mesh.face_normals[mesh.face_materials == names.index("light")][:, 1] < 0).all()  # faces down
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    assert low[1] == 0.0 and high[1] == pytest.approx(1.99) and -1.1 < low[0] < high[0] < 1.1


def test_glossy_cornell_box_mtllib_relative_to_another_root():
    path = MCGUIRE / "pathed" / "scenes" / "cornell-glossy" / "CornellBox-Glossy.obj"
    _, messages = with_warnings(path)
    assert any("cornell-glossy/CornellBox-Glossy.mtl" in m and "not found" in m for m in messages)  # cut to 40
    obj = quietly(path, search_paths=[MCGUIRE / "pathed"])
    assert [m.name for m in obj.mesh.materials] == ["floor", "ceiling", "backWall", "rightWall", "leftWall", "light"]
    sphere = obj.material_records["sphere"].material  # defined, though this copy has no sphere faces
    assert sphere.shininess == 40.0 and sphere.specular == (0.9, 0.9, 0.9) and sphere.ior == 1.5


# ------------------------------------------------------------------ encodings and line endings

@pytest.mark.parametrize("encoding, bom", [("utf-8", b""), ("utf-8", b"\xef\xbb\xbf"),
                                           ("utf-16-le", b"\xff\xfe"), ("utf-16-be", b"\xfe\xff")])
@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_encodings_and_newlines(tmp_path, encoding, bom, newline):
    text = newline.join(["# é", "v 0 0 0", "v\t1 0 0", "v 0 1 0 ", "f 1 2 3", ""])
    path = tmp_path / "enc.obj"
    path.write_bytes(bom + text.encode(encoding))
    mesh = load_obj(path)
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


def test_utf16_without_bom_is_rejected_clearly(tmp_path):
    path = tmp_path / "nobom.obj"
    path.write_bytes("v 0 0 0\n".encode("utf-16-le"))
    expect_error(path, "encoding", "byte-order mark")


def test_missing_file(tmp_path):
    expect_error(tmp_path / "absent.obj", "mesh", "file not found")


# ------------------------------------------------------------------ hostile indices and contents

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


@pytest.mark.parametrize("corner", ["18446744073709551617", "-18446744073709551617", "9" * 5000,
                                    "1/" + "9" * 30, "1//" + "9" * 5000])
def test_indices_beyond_64_bits_are_out_of_range(tmp_path, corner):
    error = expect_error(write(tmp_path, TRIANGLE + f"f 1 2 {corner}\n"), "line 4", "out of range")
    assert len(error.line()) < 200  # the 5000 digits are not quoted


def test_index_zero_and_past_the_end(tmp_path):
    expect_error(write(tmp_path, TRIANGLE + "f 1 2 0\n"), "line 4", "index 0")
    expect_error(write(tmp_path, TRIANGLE + "f 1 2 4\n"), "line 4", "out of range")


def test_a_file_that_is_not_obj_is_not_quoted(tmp_path):
    path = write(tmp_path, "root:x:0:0:secret-password:/root:/bin/bash\nexport TOKEN=secret\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(InputError) as info:
            read_obj(path)
    assert info.value.problem == "mesh has no faces" and not caught
    assert "secret" not in str(info.value)


def test_a_non_mtl_library_is_read_without_quoting_it(tmp_path):
    (tmp_path / "shadow").write_text("root:$6$secret-hash:19000:0:99999:7:::\nbin:*:19000:0:99999:7:::\n")
    obj, messages = with_warnings(write(tmp_path, "mtllib shadow\n" + TRIANGLE + "f 1 2 3\n"))
    assert len(obj.mesh.faces) == 1
    assert any("shadow: line 1: not a material library" in m for m in messages)
    assert not any("secret" in m or "99999" in m for m in messages), messages


def test_unknown_statements_are_listed_briefly(tmp_path):
    unknown = "".join(f"keyword{k} {'x' * 100}\n" for k in range(20))
    _, messages = with_warnings(write(tmp_path, unknown + TRIANGLE + "f 1 2 3\n"))
    (message,) = messages
    assert "'keyword0' (line 1)" in message and "and 15 more" in message and "x" * 41 not in message


def test_a_polygon_past_the_ear_clipping_bound_becomes_a_fan_with_a_warning(tmp_path):
    corners = 20_000
    angles = np.linspace(0, 2 * np.pi, corners, endpoint=False)
    radius = np.where(np.arange(corners) % 2 == 0, 1.0, 0.5)  # a star: concave at every other corner
    vertices = "".join(f"v {r * np.cos(a):.6f} {r * np.sin(a):.6f} 0\n" for a, r in zip(angles, radius))
    path = write(tmp_path, vertices + "f " + " ".join(map(str, range(1, corners + 1))) + "\n")
    mesh, messages = with_warnings(path)
    assert len(mesh.mesh.faces) == corners - 2
    assert any(str(path) in m and "split as fans" in m for m in messages)
