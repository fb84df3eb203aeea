"""The rasteriser against Embree's ray casting: same faces, same points, the near plane."""
import numpy as np
import pytest

from inei.camera import Camera, stratified_offsets
from inei.geometry import raster
from inei.geometry.primitives import box, plane, sphere_with_triangles
from inei.geometry.visibility import RayCaster, hit_points, primary_hits

# Samples on silhouettes and shared edges may resolve ties differently.
MIN_AGREEMENT = 0.999
POSITION_TOLERANCE = 1e-4


def both_methods(positions, faces, camera, offsets=((0.5, 0.5),)):
    return (primary_hits(positions, faces, camera, offsets, method="raster"),
            primary_hits(positions, faces, camera, offsets, method="embree"))


def assert_same_visibility(positions, faces, camera, offsets=((0.5, 0.5),), min_agreement=MIN_AGREEMENT):
    ours, embree = both_methods(positions, faces, camera, offsets)
    agreement = (ours.face_id == embree.face_id).mean()
    assert agreement >= min_agreement, f"faces agree on only {agreement:.5f} of the samples"
    same = np.flatnonzero((ours.face_id == embree.face_id).reshape(-1) & (ours.face_id.reshape(-1) >= 0))
    np.testing.assert_allclose(hit_points(ours, positions, faces, same), hit_points(embree, positions, faces, same),
                               atol=POSITION_TOLERANCE)
    np.testing.assert_allclose(ours.t.reshape(-1)[same], embree.t.reshape(-1)[same], rtol=1e-5)
    return ours, embree


def test_sphere_filling_the_frame_matches_embree():
    mesh = sphere_with_triangles(20_000)
    camera = Camera(position=(0.3, 0.2, 3.0), look_at=(0, 0, 0), fov=40, width=200, height=160)
    ours, _ = assert_same_visibility(mesh.positions, mesh.faces, camera)
    assert 0.5 < (ours.face_id >= 0).mean() < 1.0


def test_several_samples_per_pixel_match_embree():
    mesh = sphere_with_triangles(5_000)
    camera = Camera(position=(0.0, 1.0, 2.5), look_at=(0, 0, 0), fov=50, width=96, height=64)
    assert_same_visibility(mesh.positions, mesh.faces, camera, stratified_offsets(4))


def test_overlapping_objects_take_the_nearest():
    small, big = sphere_with_triangles(2_000, radius=0.5), box((3.0, 3.0, 0.2))
    positions = np.concatenate([small.positions + [0.2, 0.0, 0.6], big.positions])
    faces = np.concatenate([small.faces, big.faces + len(small.positions)])
    camera = Camera(position=(0.5, 0.4, 4.0), look_at=(0, 0, 0), fov=45, width=128, height=128)
    ours, _ = assert_same_visibility(positions, faces, camera)
    assert (ours.face_id >= len(small.faces)).any() and ((ours.face_id >= 0) & (ours.face_id < len(small.faces))).any()


def test_a_ground_plane_through_the_near_plane_is_clipped():
    """Triangles reaching behind the camera are clipped, not projected through the eye."""
    ground = plane((40.0, 40.0), subdivisions=1)  # two triangles, most of them behind the camera
    thing = box((1.0, 1.0, 1.0))
    positions = np.concatenate([ground.positions - [0.0, 0.5, 0.0], thing.positions + [0.0, 0.0, -3.0]])
    faces = np.concatenate([ground.faces, thing.faces + len(ground.positions)])
    camera = Camera(position=(0.0, 0.5, 0.0), look_at=(0.0, 0.2, -3.0), fov=70, width=120, height=90)
    ours, _ = assert_same_visibility(positions, faces, camera)
    assert ((ours.face_id == 0) | (ours.face_id == 1)).mean() > 0.3


def test_triangles_behind_the_camera_are_invisible():
    positions = np.array([[-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [0.0, 1.0, 1.0]])
    camera = Camera(position=(0, 0, 0), look_at=(0, 0, -1), fov=60, width=32, height=32)
    assert (raster.rasterize(positions, [[0, 1, 2]], camera) == -1).all()


def test_inside_a_sphere_sees_all_around():
    mesh = sphere_with_triangles(8_000, radius=2.0)
    camera = Camera(position=(0.3, -0.2, 0.5), look_at=(1, 0.5, -1), fov=100, width=96, height=96)
    ours, _ = assert_same_visibility(mesh.positions, mesh.faces, camera)
    assert (ours.face_id >= 0).all()


def test_a_tessellated_wall_has_no_holes():
    """Shared edges: every sample of a wall covering the view is covered, whatever the offsets."""
    wall = plane((4.0, 4.0), subdivisions=60)
    positions = wall.positions @ np.array([[1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])  # face +z
    rng = np.random.default_rng(0)
    camera = Camera(position=(0.05, 0.02, 1.0), look_at=(0.1, 0.0, 0.0), fov=60, width=128, height=96)
    offsets = rng.random((3, 2))
    face_id = raster.rasterize(positions, wall.faces, camera, offsets)
    assert (face_id >= 0).all()


def test_nothing_to_draw():
    camera = Camera(width=8, height=6)
    assert (raster.rasterize(np.zeros((0, 3)), np.zeros((0, 3), int), camera) == -1).all()
    hits = primary_hits(np.zeros((0, 3)), np.zeros((0, 3), int), camera, stratified_offsets(2))
    assert hits.face_id.shape == (2, 6, 8) and (hits.face_id == -1).all() and np.isinf(hits.t).all()


def test_exact_hits_are_the_ray_casters():
    """t, u, v of the raster path are the camera ray's intersection with the chosen face."""
    mesh = sphere_with_triangles(3_000)
    camera = Camera(position=(0, 0, 3.0), look_at=(0, 0, 0), fov=40, width=64, height=48)
    face_id = raster.rasterize(mesh.positions, mesh.faces, camera)
    t, u, v = raster.exact_hits(face_id, mesh.positions, mesh.faces, camera)
    covered = face_id[0] >= 0
    directions = camera.ray_directions()[0][covered]
    corners = mesh.positions[mesh.faces[face_id[0][covered]]]
    from_ray = np.asarray(camera.position) + t[0][covered, None] * directions
    w = 1.0 - u[0][covered] - v[0][covered]
    from_barycentrics = (w[:, None] * corners[:, 0] + u[0][covered, None] * corners[:, 1]
                         + v[0][covered, None] * corners[:, 2])
    np.testing.assert_allclose(from_ray, from_barycentrics, atol=1e-5)
    assert (u[0][covered] > -1e-4).all() and (v[0][covered] > -1e-4).all() and (w > -1e-4).all()
    assert np.isinf(t[0][~covered]).all()


@pytest.mark.parametrize("method", ["raster", "embree"])
def test_a_known_pixel(method):
    """A quad facing the camera: the centre pixel's ray hits it at the known distance."""
    positions = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    camera = Camera(position=(0, 0, 2.0), look_at=(0, 0, 0), fov=30, width=33, height=33)
    hits = primary_hits(positions, faces, camera, method=method)
    assert hits.face_id[0, 16, 16] >= 0
    np.testing.assert_allclose(hits.t[0, 16, 16], 2.0, rtol=1e-6)
    caster = RayCaster(positions, faces)
    assert caster.intersect(camera.position, [[0.0, 0.0, -1.0]])[1][0] == pytest.approx(2.0)
