"""Tangent frames from UVs: along increasing u, orthogonal to N, with MikkTSpace's handedness."""
import numpy as np
import pytest

from inei.geometry import primitives
from inei.geometry.mesh import TriangleMesh
from inei.geometry.tangents import vertex_tangents

QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
FACES = np.array([[0, 1, 2], [0, 2, 3]])
UP = np.tile([0, 0, 1.0], (4, 1))


@pytest.mark.parametrize("uvs, tangent, handedness", [
    (QUAD[:, :2], [1, 0, 0], 1.0),                        # u along x, v along y
    (np.stack([1 - QUAD[:, 0], QUAD[:, 1]], 1), [-1, 0, 0], -1.0),   # u mirrored
    (np.stack([QUAD[:, 1], QUAD[:, 0]], 1), [0, 1, 0], -1.0),        # u along y, v along x
    (np.stack([QUAD[:, 1], 1 - QUAD[:, 0]], 1), [0, 1, 0], 1.0),     # rotated a quarter turn
])
def test_tangent_follows_u_and_w_gives_the_bitangent_along_v(uvs, tangent, handedness):
    tangents = vertex_tangents(QUAD, FACES, UP, uvs)
    np.testing.assert_allclose(tangents[:, :3], np.tile(tangent, (4, 1)), atol=1e-12)
    np.testing.assert_array_equal(tangents[:, 3], handedness)
    bitangent = tangents[:, 3:] * np.cross(UP, tangents[:, :3])
    # The UVs are affine in (x, y): uv = A (x, y) + b, so ∂p/∂v is the second column of A⁻¹.
    A = np.linalg.lstsq(np.c_[QUAD[:, :2], np.ones(4)], uvs, rcond=None)[0][:2].T
    dp_dv = np.linalg.inv(A)[:, 1]
    np.testing.assert_allclose(bitangent[:, :2], np.tile(dp_dv / np.linalg.norm(dp_dv), (4, 1)), atol=1e-12)


def test_tangents_are_orthogonal_unit_vectors_on_a_curved_mesh():
    sphere = primitives.sphere(segments=16, rings=8)
    uvs = sphere.uvs if sphere.uvs is not None else np.random.default_rng(0).uniform(0, 1, (len(sphere.positions), 2))
    normals = sphere.vertex_normals()
    tangents = vertex_tangents(sphere.positions, sphere.faces, normals, uvs)
    np.testing.assert_allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0, atol=1e-9)
    assert np.abs(np.einsum("vc,vc->v", tangents[:, :3], normals)).max() < 1e-9
    assert set(np.unique(tangents[:, 3])) <= {-1.0, 1.0}


def test_vertices_without_uv_area_still_get_a_tangent():
    tangents = vertex_tangents(QUAD, FACES, UP, np.zeros((4, 2)))
    np.testing.assert_allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0)
    np.testing.assert_allclose(tangents[:, 2], 0.0, atol=1e-12)


def test_given_tangents_follow_transforms_and_mirrors_flip_w():
    tangents = np.tile([1.0, 0, 0, 1.0], (4, 1))
    mesh = TriangleMesh(QUAD, FACES, UP, QUAD[:, :2], tangents=tangents)
    rotated = mesh.transformed(np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    np.testing.assert_allclose(rotated.tangents, np.tile([0, 1.0, 0, 1.0], (4, 1)), atol=1e-12)
    mirrored = mesh.transformed(np.diag([-1.0, 1, 1, 1]))
    np.testing.assert_allclose(mirrored.tangents, np.tile([-1.0, 0, 0, -1.0], (4, 1)), atol=1e-12)
    # The mirrored frame still points along u: recomputing from the mirrored mesh agrees.
    recomputed = vertex_tangents(mirrored.positions, mirrored.faces, mirrored.normals, mirrored.uvs)
    np.testing.assert_allclose(recomputed, mirrored.tangents, atol=1e-12)
