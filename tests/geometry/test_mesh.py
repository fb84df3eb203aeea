"""TriangleMesh: read-only arrays and indices checked where they reach the compiled kernels."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from inei.errors import InputError
from inei.geometry.merge import merge_objects
from inei.geometry.mesh import TriangleMesh
from inei.geometry.primitives import box

TRIANGLE = dict(positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]])


def test_built_mesh_arrays_are_read_only():
    mesh = box()
    for name in ("positions", "faces", "normals", "uvs", "face_materials"):
        with pytest.raises(ValueError):
            getattr(mesh, name)[0] = 0


def test_the_callers_array_stays_writable():
    faces = np.array([[0, 1, 2]], np.int32)
    TriangleMesh(TRIANGLE["positions"], faces)
    faces[0, 0] = 1                       # a read-only view was taken, not the caller's array frozen


@pytest.mark.parametrize("faces", [[[0, 1, 3]], [[-1, 1, 2]], [[0, 1, 10**12]]])
def test_face_indices_out_of_range_are_refused(faces):
    with pytest.raises(InputError) as error:
        TriangleMesh(TRIANGLE["positions"], faces)
    assert error.value.field == "faces"


class _Object:
    def __init__(self, mesh):
        self.mesh = mesh


def test_merge_refuses_a_mesh_whose_arrays_were_replaced():
    mesh = TriangleMesh(**TRIANGLE, materials=[object()])
    mesh.faces = np.array([[0, 1, 10**8]], np.int32)        # bypassing the constructor
    with pytest.raises(InputError) as error:
        merge_objects([_Object(mesh)])
    assert error.value.field == "objects[0]" and "face indices" in error.value.problem
    mesh = TriangleMesh(**TRIANGLE, materials=[object()])
    mesh.face_materials = np.array([5], np.int32)
    with pytest.raises(InputError):
        merge_objects([_Object(mesh)])
    mesh = TriangleMesh(**TRIANGLE, normals=np.zeros((2, 3)), materials=[object()])
    with pytest.raises(InputError):
        merge_objects([_Object(mesh)])


def test_editing_a_built_meshs_faces_then_rendering_does_not_crash(tmp_path):
    """Once a segmentation fault: ``faces[0] = [10**8, ...]`` on a built scene, then render."""
    scene = tmp_path / "scene.toml"
    scene.write_text('[camera]\nresolution = [8, 8]\n[[lights]]\ntype = "point"\n[[objects]]\nprimitive = "box"\n')
    script = textwrap.dedent(f"""
        import inei
        scene = inei.load_scene({str(scene)!r})
        mesh = scene.objects[0].mesh
        try:
            mesh.faces[0] = [10**8, 0, 1]
        except ValueError:
            print("read-only")
        import numpy as np
        mesh.faces = np.array(mesh.faces); mesh.faces[0] = [10**8, 0, 1]
        for integrator in ("local", "whitted"):
            try:
                inei.render(scene, integrator=integrator)
            except inei.InputError as error:
                print("refused", error.field)
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split("\n")[:3] == ["read-only", "refused objects[0]", "refused objects[0]"]
