"""Built-in primitives: closed forms (areas, normals), topology and orientation."""
import math

import numpy as np
import pytest

from inei.geometry import primitives
from inei.geometry.mesh import TriangleMesh
from tests.paths import ASSETS

TEAPOT_ORIGINAL = ASSETS / "common-3d-test-models" / "data" / "extracted" / "teaset" / "teapot"


def edge_use(mesh: TriangleMesh) -> np.ndarray:
    """How many faces use each undirected edge."""
    edges = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    _, counts = np.unique(np.sort(edges, axis=1), axis=0, return_counts=True)
    return counts


def directed_edges_unique(mesh: TriangleMesh) -> bool:
    """Consistent winding: no directed edge is used twice."""
    edges = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    return len(np.unique(edges, axis=0)) == len(edges)


def signed_volume(mesh: TriangleMesh) -> float:
    a, b, c = (mesh.positions[mesh.faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6)


def welded(mesh: TriangleMesh) -> TriangleMesh:
    """The mesh with equal positions merged (to check closedness of flat-shaded shapes)."""
    _, index = np.unique(np.round(mesh.positions, 12), axis=0, return_inverse=True)
    return TriangleMesh(mesh.positions, index.reshape(-1)[mesh.faces])


def check_unit_normals(mesh: TriangleMesh):
    assert mesh.normals is not None and np.isfinite(mesh.normals).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)


def check_outward(mesh: TriangleMesh, centre=(0.0, 0.0, 0.0)):
    """Every face's geometric normal agrees with its vertex normals and points away from ``centre``."""
    faces = mesh.faces
    face_normals = mesh.face_normals
    mean_vertex_normal = mesh.normals[faces].mean(axis=1)
    assert (np.einsum("ij,ij->i", face_normals, mean_vertex_normal) > 0).all()
    centroids = mesh.positions[faces].mean(axis=1) - np.asarray(centre)
    assert (np.einsum("ij,ij->i", face_normals, centroids) > 0).all()


# ----------------------------------------------------------------------------- sphere

@pytest.mark.parametrize("radius, segments, rings", [(1.0, 64, 32), (2.5, 8, 4), (0.1, 3, 2)])
def test_sphere_normals_are_normalised_positions(radius, segments, rings):
    mesh = primitives.sphere(radius, segments, rings)
    check_unit_normals(mesh)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), radius, rtol=1e-12)
    np.testing.assert_allclose(mesh.normals, mesh.positions / radius, atol=1e-12)
    assert len(mesh.positions) == 2 + segments * (rings - 1)
    assert len(mesh.faces) == 2 * segments * (rings - 1)
    check_outward(mesh)


def test_sphere_is_closed_and_consistently_wound():
    mesh = primitives.sphere(1.0, 32, 16)
    assert (edge_use(mesh) == 2).all()
    assert directed_edges_unique(mesh)
    vertices, edges, faces = len(mesh.positions), len(edge_use(mesh)), len(mesh.faces)
    assert vertices - edges + faces == 2  # Euler characteristic of a sphere


def test_sphere_area_and_volume_approach_the_analytic_values():
    radius = 1.7
    mesh = primitives.sphere(radius, 128, 64)
    assert mesh.face_areas.sum() == pytest.approx(4 * math.pi * radius ** 2, rel=2e-3)
    assert signed_volume(mesh) == pytest.approx(4 / 3 * math.pi * radius ** 3, rel=3e-3)
    assert mesh.face_areas.sum() < 4 * math.pi * radius ** 2  # inscribed polyhedron


@pytest.mark.parametrize("target", [20, 500, 10_000, 100_000])
def test_sphere_with_triangles_is_close_to_the_target(target):
    mesh = primitives.sphere_with_triangles(target)
    assert abs(len(mesh.faces) - target) <= max(0.15 * target, 8)


def test_sphere_rejects_bad_arguments():
    with pytest.raises(ValueError):
        primitives.sphere(0.0)
    with pytest.raises(ValueError):
        primitives.sphere(1.0, segments=2)


# ----------------------------------------------------------------------------- plane

def test_plane_faces_up_with_the_right_area():
    mesh = primitives.plane((3.0, 2.0), subdivisions=4)
    assert len(mesh.positions) == 25 and len(mesh.faces) == 32
    np.testing.assert_allclose(mesh.face_normals, np.tile([0.0, 1.0, 0.0], (32, 1)), atol=1e-15)
    np.testing.assert_array_equal(mesh.normals, np.tile([0.0, 1.0, 0.0], (25, 1)))
    assert mesh.face_areas.sum() == pytest.approx(6.0)
    np.testing.assert_allclose(mesh.positions.min(axis=0), [-1.5, 0.0, -1.0])
    np.testing.assert_allclose(mesh.positions.max(axis=0), [1.5, 0.0, 1.0])
    assert mesh.uvs.min() == 0.0 and mesh.uvs.max() == 1.0
    counts = edge_use(mesh)
    assert (counts == 1).sum() == 4 * 4  # the border


# ----------------------------------------------------------------------------- box

def test_box_has_flat_faces_and_encloses_its_volume():
    size = (1.0, 2.0, 3.0)
    mesh = primitives.box(size)
    assert len(mesh.positions) == 24 and len(mesh.faces) == 12
    check_unit_normals(mesh)
    np.testing.assert_allclose(mesh.normals[mesh.faces[:, 0]], mesh.face_normals, atol=1e-15)
    check_outward(mesh)
    assert mesh.face_areas.sum() == pytest.approx(2 * (1 * 2 + 2 * 3 + 1 * 3))
    assert signed_volume(mesh) == pytest.approx(6.0)
    np.testing.assert_allclose(mesh.positions.max(axis=0), np.array(size) / 2)
    closed = welded(mesh)
    assert (edge_use(closed) == 2).all() and directed_edges_unique(closed)


# ----------------------------------------------------------------------------- teapot

@pytest.fixture(scope="module")
def teapot():
    return primitives.teapot(8)


def test_teapot_uses_newells_32_patches(teapot):
    control = primitives.read_bezier_patches()
    assert control.shape == (32, 4, 4, 3)
    # 32 patches × 2 n² triangles, less those collapsed at the two poles
    # (the lid's knob and the bottom's centre: 4 patches × n each)
    n = 8
    assert len(teapot.faces) == 32 * 2 * n * n - 2 * 4 * n


def test_packaged_patches_equal_the_shared_original():
    if not TEAPOT_ORIGINAL.exists():
        pytest.skip("shared assets not present")
    np.testing.assert_array_equal(primitives.read_bezier_patches(TEAPOT_ORIGINAL), primitives.read_bezier_patches())


def test_teapot_normals_are_finite_unit_and_outward(teapot):
    check_unit_normals(teapot)
    faces = teapot.faces
    assert (np.einsum("ij,ij->i", teapot.face_normals, teapot.normals[faces].mean(axis=1)) > 0).all()
    assert directed_edges_unique(teapot)
    assert signed_volume(teapot) > 0


def test_teapot_poles_have_axis_normals(teapot):
    top = np.argmax(teapot.positions[:, 1])
    np.testing.assert_allclose(teapot.positions[top], [0.0, 3.15, 0.0], atol=1e-12)
    np.testing.assert_allclose(teapot.normals[top], [0.0, 1.0, 0.0], atol=1e-9)
    bottom = np.argmin(np.linalg.norm(teapot.positions, axis=1))
    np.testing.assert_allclose(teapot.positions[bottom], [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(teapot.normals[bottom], [0.0, -1.0, 0.0], atol=1e-9)


def test_teapot_is_y_up_with_the_spout_along_plus_x(teapot):
    low, high = teapot.positions.min(axis=0), teapot.positions.max(axis=0)
    assert low[1] == pytest.approx(0.0, abs=1e-12) and high[1] == pytest.approx(3.15)
    assert low[0] == pytest.approx(-3.0, abs=1e-3)  # handle
    assert 3.3 < high[0] < 3.525  # spout tip (inside the control hull)
    assert low[2] == pytest.approx(-2.0, abs=1e-9) and high[2] == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("n", [4, 8])
def test_teapot_seams_are_welded_and_only_newells_openings_remain(n):
    mesh = primitives.teapot(n)
    counts = edge_use(mesh)
    assert set(np.unique(counts)) == {1, 2}
    # open curves: rim inner edge and lid outer edge (4 patches each), spout mouth and base
    # (2 patches each), the handle's two ends (2 patches each): 16 patch edges of n segments
    assert (counts == 1).sum() == 16 * n


def test_teapot_seam_corners_are_shared(teapot):
    """Coincident patch corners are one vertex (so smooth normals are continuous), except
    the one point where the handle's end touches a body seam at a crease."""
    distinct_positions = len(np.unique(np.round(teapot.positions, 9), axis=0))
    assert distinct_positions == len(teapot.positions) - 1


def test_teapot_normals_vary_smoothly():
    mesh = primitives.teapot(16)
    edges = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    cosines = np.einsum("ij,ij->i", mesh.normals[edges[:, 0]], mesh.normals[edges[:, 1]])
    lip = (mesh.positions[edges][:, :, 0] > 3.2).any(axis=1)  # the spout's lip curls tighter than the grid
    assert cosines[~lip].min() > 0.5


def test_bernstein_partition_of_unity_and_derivative():
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(primitives.bernstein(t).sum(axis=1), 1.0)
    h = 1e-6
    numeric = (primitives.bernstein(t + h) - primitives.bernstein(t - h)) / (2 * h)
    np.testing.assert_allclose(primitives.bernstein_derivative(t), numeric, atol=1e-6)


# --- bad parameters (issue 13): one InputError naming the parameter, no warnings, no allocation first


@pytest.mark.parametrize("build, field", [
    (lambda: primitives.plane(size=0), "size"), (lambda: primitives.plane(size=(-1, 1)), "size"),
    (lambda: primitives.plane(size=math.inf), "size"), (lambda: primitives.plane(size=math.nan), "size"),
    (lambda: primitives.box(size=(1, 0, 1)), "size"), (lambda: primitives.box(size=math.nan), "size"),
    (lambda: primitives.sphere(radius=math.inf), "radius"), (lambda: primitives.sphere(radius=0), "radius"),
    (lambda: primitives.sphere(segments=2), "segments"), (lambda: primitives.sphere(rings=2.5), "rings"),
    (lambda: primitives.plane(subdivisions=True), "subdivisions"), (lambda: primitives.teapot(subdivisions=0), "subdivisions"),
])
def test_bad_primitive_parameters_are_input_errors_without_warnings(build, field):
    """An infinite radius once gave 'invalid value encountered in multiply' (inf × 0) before any check."""
    import warnings

    from inei.errors import InputError

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError) as error:
            build()
    assert error.value.field == field


@pytest.mark.parametrize("build, what", [
    (lambda: primitives.plane(subdivisions=20000), "a plane of"),
    (lambda: primitives.sphere(rings=20000, segments=20000), "a sphere of"),
    (lambda: primitives.teapot(subdivisions=2000), "a teapot of"),
])
def test_primitives_past_the_memory_budget_are_refused_before_building(build, what):
    from inei.budget import memory_limit
    from inei.errors import InputError

    with memory_limit(2**30), pytest.raises(InputError) as error:
        build()
    assert what in error.value.problem and "memory limit" in error.value.problem
