"""PLY reader: the assimp, trimesh and Mitsuba files, plus written-here edge cases."""
import warnings
from pathlib import Path

import numpy as np
import pytest

from inei.errors import InputError
from inei.io.ply import load_ply, read_ply_elements
from tests.paths import ASSETS

ASSIMP = ASSETS / "assimp" / "test" / "models" / "PLY"
TRIMESH = ASSETS / "trimesh" / "models"
MITSUBA = ASSETS / "mitsuba-data" / "common" / "meshes"
SUZANNE = ASSETS / "mitsuba-tutorials" / "scenes" / "meshes" / "suzanne.ply"

needs_assets = pytest.mark.skipif(not ASSETS.exists(), reason="shared assets not present")

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]], float)
POLYGONS = [[0, 1, 2, 3], [1, 4, 2]]  # a quad and a triangle


def expect_error(path, field, *words):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError) as info:
            load_ply(path)
    error = info.value
    assert error.file == str(path) and error.field == field
    text = str(error)
    assert str(path) in text and field in text
    for word in words:
        assert word in text, text
    return error


def write_ply(path: Path, fmt: str = "ascii", positions=SQUARE, polygons=POLYGONS, count_type="uchar",
              index_type="int", extra_vertex=(), before_faces="", newline="\n") -> Path:
    """Write a PLY file; ``extra_vertex`` adds float properties filled with 0.5."""
    header = ["ply", f"format {fmt} 1.0", "comment written by test_ply.py", f"element vertex {len(positions)}",
              "property float x", "property float y", "property float z"]
    header += [f"property float {name}" for name in extra_vertex]
    header += [before_faces] if before_faces else []
    header += [f"element face {len(polygons)}", f"property list {count_type} {index_type} vertex_indices",
               "end_header"]
    head = newline.join(line for line in header if line) + newline
    vertices = np.concatenate([positions, np.full((len(positions), len(extra_vertex)), 0.5)], axis=1)
    if fmt == "ascii":
        body = "".join(" ".join(f"{v:g}" for v in row) + "\n" for row in vertices)
        body += "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in polygons)
        path.write_bytes(head.encode() + body.encode())
        return path
    order = "<" if fmt == "binary_little_endian" else ">"
    codes = {"uchar": "u1", "int": "i4", "uint": "u4", "ushort": "u2", "int32": "i4", "uint8": "u1"}
    body = vertices.astype(order + "f4").tobytes()
    for polygon in polygons:
        body += np.array([len(polygon)], order + codes[count_type]).tobytes()
        body += np.array(polygon, order + codes[index_type]).tobytes()
    path.write_bytes(head.encode() + body)
    return path


# ------------------------------------------------------------------ assimp

@needs_assets
def test_ascii_cube_with_sized_type_names_and_trailing_spaces():
    mesh = load_ply(ASSIMP / "cube.ply")
    assert len(mesh.positions) == 8 and len(mesh.faces) == 12  # 6 quads


@needs_assets
@pytest.mark.parametrize("name", ["cube_binary.ply", "cube_binary_header_with_RN_newline.ply"])
def test_binary_cubes(name):
    mesh = load_ply(ASSIMP / name)
    assert len(mesh.positions) == 8 and len(mesh.faces) == 12
    assert mesh.faces[0].tolist() == [0, 1, 2]
    assert set(np.unique(mesh.positions)) <= {0.0, 1.0}


@needs_assets
def test_binary_payload_starting_with_a_newline_byte():
    mesh = load_ply(ASSIMP / "cube_binary_starts_with_nl.ply")
    assert len(mesh.positions) == 8 and len(mesh.faces) == 12  # 6 quads
    assert mesh.faces[0].tolist() == [0, 1, 2]
    assert mesh.positions[0, 0] == pytest.approx(5.9675341)  # bytes 0a f6 be 40: the 0x0A belongs to x
    np.testing.assert_array_equal(mesh.positions[0, 1:], [0.0, 0.0])


@needs_assets
def test_uvs_normals_and_polygons():
    mesh = load_ply(ASSIMP / "cube_uv.ply")
    assert len(mesh.faces) == 12 and mesh.uvs is not None and mesh.uvs.shape == (24, 2)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)


@needs_assets
def test_float_colours_are_skipped():
    mesh = load_ply(ASSIMP / "float-color.ply")
    assert len(mesh.faces) == 1 and mesh.positions[2, 0] == 200.0


@needs_assets
@pytest.mark.parametrize("name", ["issue623.ply", "points.ply"])
def test_assimp_point_clouds_have_no_faces(name):
    expect_error(ASSIMP / name, "faces", "mesh has no faces")


# ------------------------------------------------------------------ trimesh

@needs_assets
@pytest.mark.parametrize("name", ["empty.ply", "emptyIO/ply_empty_ascii.ply", "emptyIO/ply_empty_bin.ply",
                                  "emptyIO/ply_empty_header.ply", "emptyIO/ply_points_ascii.ply",
                                  "emptyIO/ply_points_bin.ply", "points_ascii.ply", "points_bin.ply",
                                  "points_emptyascii.ply", "points_ascii_with_lists.ply"])
def test_trimesh_empty_files_and_point_clouds(name):
    expect_error(TRIMESH / name, "faces", "mesh has no faces")


@needs_assets
def test_custom_element_with_two_lists_is_read_past():
    elements, values = read_ply_elements(TRIMESH / "points_ascii_with_lists.ply")
    assert [e.name for e in elements] == ["vertex", "point_list"]
    items, counts = values["point_list"]["point_indices1"]
    assert len(counts) == 2 and len(items) == counts.sum()
    assert values["point_list"]["some_float"].shape == (2,)


@needs_assets
def test_extra_face_property_after_the_index_list():
    mesh = load_ply(TRIMESH / "metadata.ply")
    assert mesh.faces.tolist() == [[0, 2, 1], [1, 2, 3]]


@needs_assets
def test_blender_43_uv_and_colours():
    mesh = load_ply(TRIMESH / "multi.ply")
    assert len(mesh.faces) == 2 and mesh.uvs.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]


@needs_assets
@pytest.mark.parametrize("name, vertices, faces", [("tet.ply", 4, 4), ("mirror.ply", 143, 286), ("plane.ply", 4, 2),
                                                   ("plane_tri.ply", 4, 2), ("BoxTextured.ply", 24, 12),
                                                   ("cube_blender_uv.ply", 24, 12)])
def test_small_trimesh_meshes(name, vertices, faces):
    mesh = load_ply(TRIMESH / name)
    assert (len(mesh.positions), len(mesh.faces)) == (vertices, faces)


@needs_assets
def test_meshlab_texture_u_v():
    mesh = load_ply(TRIMESH / "cube_blender_uv_meshlab.ply")
    assert mesh.uvs is not None and mesh.normals is None and len(mesh.faces) == 12


# ------------------------------------------------------------------ Mitsuba meshes

@needs_assets
def test_stanford_bunny_binary():
    mesh = load_ply(MITSUBA / "bunny.ply")
    assert (len(mesh.positions), len(mesh.faces)) == (35947, 69451)


@needs_assets
def test_suzanne_normals_and_uv():
    mesh = load_ply(SUZANNE)
    assert (len(mesh.positions), len(mesh.faces)) == (35258, 62976)
    assert mesh.uvs.shape == (35258, 2) and np.isfinite(mesh.normals).all()


@needs_assets
def test_face_element_with_per_face_colours():
    mesh = load_ply(ASSETS / "mitsuba-data" / "docs" / "scenes" / "meshes" / "bunny_attribute_color.ply")
    assert len(mesh.faces) == 12000 and mesh.normals is not None


# ------------------------------------------------------------------ written here

@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("count_type, index_type", [("uchar", "int"), ("uint", "uint"), ("int32", "int32"),
                                                    ("uint8", "int")])
def test_formats_and_list_types_agree(tmp_path, fmt, count_type, index_type):
    mesh = load_ply(write_ply(tmp_path / "m.ply", fmt, count_type=count_type, index_type=index_type))
    np.testing.assert_array_equal(mesh.positions, SQUARE)
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 2]]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_uniform_lists_take_the_fast_path_and_agree(tmp_path, fmt):
    triangles = [[0, 1, 2], [0, 2, 3], [1, 4, 2]]
    mesh = load_ply(write_ply(tmp_path / "t.ply", fmt, polygons=triangles))
    assert mesh.faces.tolist() == triangles


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_crlf_header(tmp_path, fmt):
    mesh = load_ply(write_ply(tmp_path / "crlf.ply", fmt, newline="\r\n"))
    np.testing.assert_array_equal(mesh.positions, SQUARE)


@pytest.mark.parametrize("names", [("nx", "ny", "nz", "u", "v"), ("nx", "ny", "nz", "texture_u", "texture_v"),
                                   ("s", "t")])
def test_normal_and_uv_property_names(tmp_path, names):
    mesh = load_ply(write_ply(tmp_path / "n.ply", "binary_little_endian", extra_vertex=names))
    assert mesh.uvs is not None and np.all(mesh.uvs == 0.5)
    if "nx" in names:
        np.testing.assert_allclose(mesh.normals, 1 / np.sqrt(3))


@pytest.mark.parametrize("fmt", ["ascii", "binary_big_endian"])
def test_custom_element_before_the_faces_is_skipped(tmp_path, fmt):
    path = tmp_path / "custom.ply"
    header = ("ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element edge 2\nproperty list uchar int ends\nproperty float weight\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n").format(fmt=fmt)
    if fmt == "ascii":
        body = b"0 0 0\n1 0 0\n0 1 0\n2 0 1 0.5\n3 0 1 2 0.25\n3 0 1 2\n"
    else:
        body = np.array([0, 0, 0, 1, 0, 0, 0, 1, 0], ">f4").tobytes()
        body += b"\x02" + np.array([0, 1], ">i4").tobytes() + np.array([0.5], ">f4").tobytes()
        body += b"\x03" + np.array([0, 1, 2], ">i4").tobytes() + np.array([0.25], ">f4").tobytes()
        body += b"\x03" + np.array([0, 1, 2], ">i4").tobytes()
    path.write_bytes(header.encode() + body)
    assert load_ply(path).faces.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_truncated_payload_fails(tmp_path, fmt):
    path = write_ply(tmp_path / "cut.ply", fmt)
    data = path.read_bytes()
    path.write_bytes(data[:-6])
    expect_error(path, "face", "ends early")


def test_truncated_vertices_fail(tmp_path):
    path = write_ply(tmp_path / "cut.ply", "binary_little_endian")
    data = path.read_bytes()
    path.write_bytes(data[:data.index(b"end_header") + 11 + 20])
    expect_error(path, "vertex", "ends early")


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_index_out_of_range_fails(tmp_path, fmt):
    expect_error(write_ply(tmp_path / "oob.ply", fmt, polygons=[[0, 1, 9]]), "face", "vertex index 9", "5 vertices")


def test_negative_index_fails(tmp_path):
    expect_error(write_ply(tmp_path / "neg.ply", "ascii", polygons=[[0, -1, 2]]), "face", "-1")


def test_non_finite_vertex_fails(tmp_path):
    positions = SQUARE.copy()
    positions[3, 1] = np.nan
    expect_error(write_ply(tmp_path / "nan.ply", "binary_little_endian", positions=positions), "vertex", "not finite")


def test_degenerate_faces_are_dropped_with_a_warning(tmp_path):
    path = write_ply(tmp_path / "deg.ply", "ascii", polygons=[[0, 1], [0, 1, 2]])
    with pytest.warns(UserWarning, match="fewer than 3"):
        assert load_ply(path).faces.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize("data, field, words", [
    (b"obj\n", "header", "not a PLY"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\n", "header", "no end_header"),
    (b"ply\nformat binary_middle_endian 1.0\nend_header\n", "header line 2", "unknown format"),
    (b"ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n", "header line 4",
     "count type"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "header line 4", "property"),
])
def test_bad_headers_fail(tmp_path, data, field, words):
    path = tmp_path / "bad.ply"
    path.write_bytes(data)
    expect_error(path, field, words)


def test_garbage_in_an_ascii_payload_fails(tmp_path):
    path = write_ply(tmp_path / "junk.ply", "ascii")
    path.write_bytes(path.read_bytes().replace(b"\n1 0 0\n", b"\n1 zero 0\n", 1))
    expect_error(path, "payload", "'zero'")


def test_missing_file(tmp_path):
    expect_error(tmp_path / "absent.ply", "mesh", "file not found")


# ------------------------------------------------------------------ hostile counts, indices and types

HEADER = "ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" \
         "element face {faces}\nproperty list {count} {index} vertex_indices\nend_header\n"
TRIANGLE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "<f4").tobytes()


def binary_ply(tmp_path, body: bytes, faces=1, count="uchar", index="int") -> Path:
    path = tmp_path / "hostile.ply"
    path.write_bytes(HEADER.format(fmt="binary_little_endian", faces=faces, count=count, index=index).encode()
                     + TRIANGLE + body)
    return path


def ascii_ply(tmp_path, faces_text: str, faces=1, index="int") -> Path:
    path = tmp_path / "hostile.ply"
    path.write_text(HEADER.format(fmt="ascii", faces=faces, count="uchar", index=index)
                    + "0 0 0\n1 0 0\n0 1 0\n" + faces_text)
    return path


def test_a_negative_binary_list_count_names_the_row(tmp_path):
    path = binary_ply(tmp_path, np.array([-3], "i1").tobytes() + np.arange(3, dtype="<i4").tobytes(), count="char")
    expect_error(path, "face", "row 0", "negative list length -3")


def test_a_list_count_past_the_end_of_the_file(tmp_path):
    body = np.array([3], "u1").tobytes() + np.arange(3, dtype="<i4").tobytes()
    body += np.array([2**31 - 1], "<i4").tobytes()  # the second face claims two billion corners
    path = binary_ply(tmp_path, body, faces=2, count="int")
    expect_error(path, "face", "row 1", "payload ends early")


def test_a_header_count_the_file_cannot_hold_is_refused_before_reading(tmp_path):
    path = binary_ply(tmp_path, np.array([3], "u1").tobytes() + np.arange(3, dtype="<i4").tobytes(),
                      faces=10**15)
    expect_error(path, "face", "declares 1000000000000000 rows")


def test_a_header_count_with_too_many_digits(tmp_path):
    path = tmp_path / "digits.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex " + "9" * 5000 + "\nend_header\n")
    expect_error(path, "header line 3", "whole-number COUNT")


@pytest.mark.parametrize("index", ["-9223372036854775808", "1e300", "nan", "inf", "1.5", "-1", "3"])
def test_bad_ascii_indices_name_the_face(tmp_path, index):
    expect_error(ascii_ply(tmp_path, f"3 0 1 {index}\n"), "face", "face 0", "is not one of the 3 vertices")


@pytest.mark.parametrize("count", ["nan", "inf", "-1", "2.5", "1e30"])
def test_bad_ascii_list_counts(tmp_path, count):
    expect_error(ascii_ply(tmp_path, f"{count} 0 1 2\n"), "face", "row 0")


@pytest.mark.parametrize("value", [np.nan, np.inf, -1.0, 1e30, 2.5])
def test_float_indices_that_are_not_vertex_numbers(tmp_path, value):
    body = np.array([3], "u1").tobytes() + np.array([0, 1, value], "<f4").tobytes()
    expect_error(binary_ply(tmp_path, body, index="float"), "face", "face 0")


def test_float_indices_that_are_whole_numbers_load(tmp_path):
    body = np.array([3], "u1").tobytes() + np.array([0, 1, 2], "<f4").tobytes()
    assert load_ply(binary_ply(tmp_path, body, index="float")).faces.tolist() == [[0, 1, 2]]


def test_messages_quote_no_more_than_a_short_token(tmp_path):
    path = tmp_path / "long.ply"
    path.write_text("ply\nformat ascii 1.0\n" + "secret" * 50 + " x\nend_header\n")
    with pytest.raises(InputError) as info:
        load_ply(path)
    assert "secret" * 7 not in str(info.value) and "header line 3" in str(info.value)
    path.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                    "end_header\n" + "secret" * 50 + "\n")
    with pytest.raises(InputError) as info:
        read_ply_elements(path)
    assert "secret" * 7 not in str(info.value) and "value 1" in str(info.value)
