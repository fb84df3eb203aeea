"""STL meshes (inei.io.stl): binary and ASCII read the same triangles, welded; bad files are one line."""
import numpy as np
import pytest

from inei.errors import InputError
from inei.geometry import primitives
from inei.io.meshes import load_mesh
from inei.io.stl import BINARY_TRIANGLE


def write_binary(path, corners, header=b"binary STL"):
    triangles = np.zeros(len(corners) // 3, BINARY_TRIANGLE)
    triangles["corners"] = corners.reshape(-1, 3, 3)
    path.write_bytes(header.ljust(80, b" ") + len(triangles).to_bytes(4, "little") + triangles.tobytes())


def write_ascii(path, corners):
    facets = "".join("facet normal 0 0 0\n outer loop\n" + "".join(f"  vertex {x!r} {y!r} {z!r}\n" for x, y, z in tri)
                     + " endloop\nendfacet\n" for tri in corners.reshape(-1, 3, 3).tolist())
    path.write_text(f"solid box\n{facets}endsolid box\n")


def triangles_of(mesh):
    return sorted(map(tuple, mesh.positions[mesh.faces].reshape(-1, 9).tolist()))


@pytest.fixture
def box_corners():
    box = primitives.box(size=(1.0, 2.0, 3.0))
    return box.positions[box.faces].reshape(-1, 3).astype(np.float32).astype(np.float64)


@pytest.mark.parametrize("writer", [write_binary, write_ascii, lambda p, c: write_binary(p, c, b"solid but binary")],
                         ids=["binary", "ascii", "binary-saying-solid"])
def test_stl_reads_the_triangles_and_welds_the_corners(tmp_path, box_corners, writer):
    path = tmp_path / "box.STL"
    writer(path, box_corners)
    mesh = load_mesh(path)
    assert len(mesh.faces) == 12 and len(mesh.positions) == 8   # a box's 8 corners, shared
    assert triangles_of(mesh) == sorted(map(tuple, box_corners.reshape(-1, 9).tolist()))
    assert len(mesh.materials) == 1


@pytest.mark.parametrize("text, problem", [
    (b"not a mesh at all", "neither binary STL"),
    (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n", "three each"),
    (b"solid x\nvertex 0 0 0\nvertex 1 0 zero\nvertex 0 1 0\nendsolid\n", "not a number"),
    (b"solid x\nvertex 0 0 0\nvertex 1 0 nan\nvertex 0 1 0\nendsolid\n", "not a finite number"),
    (b"solid empty\nendsolid empty\n", "no facets"),
])
def test_bad_stl_is_one_line(tmp_path, text, problem):
    path = tmp_path / "bad.stl"
    path.write_bytes(text)
    with pytest.raises(InputError, match=problem) as error:
        load_mesh(path)
    assert error.value.file == str(path) and "\n" not in str(error.value)
