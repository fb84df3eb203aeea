"""Primary visibility's API: Hits, the per-sample helpers, and the RayCaster."""
import numpy as np
import pytest

from inei.camera import Camera, stratified_offsets
from inei.geometry import visibility
from inei.geometry.primitives import sphere_with_triangles
from inei.geometry.visibility import RayCaster, back_facing, hit_points, interpolate_normals, primary_hits


@pytest.fixture(scope="module")
def sphere():
    return sphere_with_triangles(4_000)


@pytest.fixture(scope="module")
def camera():
    return Camera(position=(0.2, 0.1, 3.0), look_at=(0, 0, 0), fov=40, width=80, height=60)


def test_hits_have_the_grid_shape(sphere, camera):
    hits = primary_hits(sphere.positions, sphere.faces, camera, stratified_offsets(2))
    assert hits.shape == (2, 60, 80)
    assert hits.face_id.dtype == np.int32 and hits.t.dtype == np.float32
    index = hits.covered()
    assert np.array_equal(index, np.flatnonzero(hits.face_id.reshape(-1) >= 0))
    assert np.isinf(hits.t.reshape(-1)[hits.face_id.reshape(-1) < 0]).all()


def test_unknown_method(sphere, camera):
    with pytest.raises(ValueError):
        primary_hits(sphere.positions, sphere.faces, camera, method="magic")


def test_hit_points_lie_on_the_sphere_along_the_rays(sphere, camera):
    hits = primary_hits(sphere.positions, sphere.faces, camera)
    index = hits.covered()
    points = hit_points(hits, sphere.positions, sphere.faces, index)
    assert points.shape == (len(index), 3) and points.dtype == np.float32
    # On the tessellated sphere: within the chord error of the unit sphere.
    assert np.abs(np.linalg.norm(points, axis=1) - 1.0).max() < 5e-3
    directions = camera.ray_directions().reshape(-1, 3)[index]
    along_ray = np.asarray(camera.position) + hits.t.reshape(-1)[index, None] * directions
    np.testing.assert_allclose(points, along_ray, atol=1e-5)
    assert np.array_equal(hit_points(hits, sphere.positions, sphere.faces), points)  # default: covered()


def test_interpolated_normals_and_facing(sphere, camera):
    hits = primary_hits(sphere.positions, sphere.faces, camera)
    points = hit_points(hits, sphere.positions, sphere.faces)
    normals = interpolate_normals(hits, sphere.vertex_normals(), sphere.faces)
    unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    np.testing.assert_allclose(unit, points / np.linalg.norm(points, axis=1, keepdims=True), atol=5e-3)
    # Seen from outside, every visible face of the sphere faces the camera...
    assert not back_facing(hits, sphere.positions, sphere.faces, points, camera.position).any()
    # ...and with the winding reversed, every one is seen from behind.
    assert back_facing(hits, sphere.positions, sphere.faces[:, ::-1], points, camera.position).all()



def test_the_numpy_back_face_rule_is_the_kernels(sphere, camera):
    """visibility.seen_from_behind (NumPy, for the one-sided lighting check) agrees with back_facing's
    kernel sample for sample, on a mesh wound half one way and half the other, seen from inside and out."""
    faces = sphere.faces.copy()
    faces[::2] = faces[::2, ::-1]
    for eye in (camera.position, (0.1, -0.2, 0.3)):
        inside = Camera(position=eye, look_at=(0, 0, -1) if eye != camera.position else (0, 0, 0), fov=70,
                        width=60, height=40)
        hits = primary_hits(sphere.positions, faces, inside)
        points = hit_points(hits, sphere.positions, faces)
        compiled = back_facing(hits, sphere.positions, faces, points, inside.position)
        readable = visibility.seen_from_behind(sphere.positions, faces, hits.face_id.reshape(-1)[hits.covered()],
                                               points, inside.position)
        assert 0.2 < compiled.mean() < 0.8 and np.array_equal(readable, compiled)

def test_ray_caster_intersect_and_occluded(sphere):
    caster = RayCaster(sphere.positions, sphere.faces)
    origins = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]])
    directions = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    face_id, t, u, v = caster.intersect(origins, directions)
    assert face_id[0] >= 0 and face_id[1] == -1 and face_id[2] >= 0
    np.testing.assert_allclose(t[[0, 2]], [2.0, 1.0], atol=2e-3)
    assert np.isinf(t[1]) and u[1] == 0 and v[1] == 0
    corners = sphere.positions[sphere.faces[face_id[0]]]
    point = (1 - u[0] - v[0]) * corners[0] + u[0] * corners[1] + v[0] * corners[2]
    np.testing.assert_allclose(point, origins[0] + t[0] * directions[0], atol=1e-5)
    np.testing.assert_array_equal(caster.occluded(origins, directions), [True, False, True])
    np.testing.assert_array_equal(caster.occluded(origins, directions, tmax=[1.5, 10.0, 0.5]), [False, False, False])
    assert caster.intersect(origins[0], directions[:1], tmax=1.5)[0][0] == -1


def test_ray_caster_chunks_over_threads(sphere):
    """More rays than a chunk: split over the pool, same answers as one call."""
    rng = np.random.default_rng(1)
    count = visibility.RAYS_PER_CHUNK * 2 + 123
    origins = rng.normal(size=(count, 3)) * 3.0
    directions = -origins + rng.normal(size=(count, 3)) * 0.3
    pooled, single = RayCaster(sphere.positions, sphere.faces, threads=2), RayCaster(sphere.positions, sphere.faces,
                                                                                      threads=1)
    for a, b in zip(pooled.intersect(origins, directions), single.intersect(origins, directions)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(pooled.occluded(origins, directions, 2.0), single.occluded(origins, directions, 2.0))
    pooled.close()
