"""numba's BVH and the Embree scene: both find exactly the triangles a brute-force test finds."""
from __future__ import annotations

import numpy as np
import pytest

from inei.geometry.bvh import BVH, MAX_LEAF_SIZE, MAX_TREE_DEPTH
from inei.geometry.topology import is_closed, open_edge_count, subsurface_problem


def brute_force(positions, faces, origins, directions, t_max=np.inf):
    """Nearest Möller–Trumbore hit of every ray against every triangle (NumPy reference)."""
    a, b, c = (positions[faces[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    t_best = np.full(len(origins), np.inf)
    face_best = np.full(len(origins), -1)
    for f in range(len(faces)):
        p = np.cross(directions, e2[f])
        det = p @ e1[f]
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = origins - a[f]
        u = np.sum(s * p, axis=1) * inv
        q = np.cross(s, e1[f])
        v = np.sum(directions * q, axis=1) * inv
        t = (q @ e2[f]) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < t_best) & (t < t_max)
        t_best = np.where(hit, t, t_best)
        face_best = np.where(hit, f, face_best)
    return t_best, face_best


def random_soup(count, rng):
    centres = rng.uniform(-1, 1, (count, 1, 3))
    positions = (centres + rng.normal(scale=0.15, size=(count, 3, 3))).reshape(-1, 3)
    return positions, np.arange(3 * count).reshape(-1, 3)


def random_rays(count, rng):
    origins = rng.uniform(-2.5, 2.5, (count, 3))
    targets = rng.uniform(-1, 1, (count, 3))
    directions = targets - origins
    return origins, directions / np.linalg.norm(directions, axis=1, keepdims=True)


@pytest.mark.parametrize("triangles", [1, 7, 300])
def test_closest_hit_matches_brute_force(triangles):
    rng = np.random.default_rng(triangles)
    positions, faces = random_soup(triangles, rng)
    origins, directions = random_rays(3000, rng)
    bvh = BVH.build(positions, faces)
    t, face, u, v = bvh.intersect(origins, directions)
    t_ref, face_ref = brute_force(positions, faces, origins, directions)
    # float32 storage moves near-grazing hits by ~1e-7: compare where the reference is clear-cut
    np.testing.assert_array_equal(face >= 0, face_ref >= 0)
    agree = face == face_ref
    assert agree.mean() > 0.999
    np.testing.assert_allclose(t[agree & (face >= 0)], t_ref[agree & (face_ref >= 0)], rtol=1e-5)
    hits = face >= 0
    points = origins[hits] + t[hits, None] * directions[hits]
    a, b, c = (positions[faces[face[hits], k]] for k in range(3))
    np.testing.assert_allclose((1 - u[hits] - v[hits])[:, None] * a + u[hits, None] * b + v[hits, None] * c,
                               points, atol=1e-5)


def test_any_hit_respects_t_max():
    rng = np.random.default_rng(5)
    positions, faces = random_soup(200, rng)
    origins, directions = random_rays(2000, rng)
    bvh = BVH.build(positions, faces)
    t, face, _, _ = bvh.intersect(origins, directions)
    limit = np.where(np.isfinite(t), t, 10.0)
    assert np.array_equal(bvh.occluded(origins, directions, limit * 1.001), face >= 0)
    assert not bvh.occluded(origins, directions, limit * 0.999)[face >= 0].any()


def test_tree_shape_is_bounded():
    rng = np.random.default_rng(9)
    positions, faces = random_soup(5000, rng)
    bvh = BVH.build(positions, faces)
    counts = bvh.arrays.node_count
    assert counts.sum() == 5000
    assert counts.max() <= MAX_LEAF_SIZE
    assert sorted(bvh.primitive_index) == list(range(5000))
    # boxes contain their triangles (after rounding to float32)
    leaves = np.flatnonzero(counts > 0)
    for node in leaves[:200]:
        first, n = bvh.arrays.node_child[node], counts[node]
        tris = positions[faces[bvh.primitive_index[first:first + n]]].reshape(-1, 3)
        assert np.all(tris >= bvh.arrays.node_bounds[node, 0]) and np.all(tris <= bvh.arrays.node_bounds[node, 1])


def test_degenerate_inputs():
    empty = BVH.build(np.zeros((0, 3)), np.zeros((0, 3), int))
    t, face, _, _ = empty.intersect(np.zeros((3, 3)), np.tile([0.0, 0.0, 1.0], (3, 1)))
    assert np.all(face == -1) and np.all(np.isinf(t))
    assert not empty.occluded(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])).any()
    # many triangles at one place: the build stops splitting instead of recursing forever
    same = np.tile(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), (100, 1))
    bvh = BVH.build(same, np.arange(300).reshape(-1, 3))
    t, face, _, _ = bvh.intersect(np.array([[0.2, 0.2, -1.0]]), np.array([[0.0, 0.0, 1.0]]))
    assert face[0] >= 0 and t[0] == pytest.approx(1.0)
    assert MAX_TREE_DEPTH < 100


def test_rays_parallel_to_axes():
    positions = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], float)
    bvh = BVH.build(positions, np.array([[0, 1, 2]]))
    t, face, _, _ = bvh.intersect(np.array([[0, 0, 5.0], [0.0, -5.0, 0.0]]), np.array([[0, 0, -1.0], [0, 1.0, 0]]))
    assert face[0] == 0 and t[0] == pytest.approx(5.0)
    assert face[1] == -1      # in the triangle's plane: no hit


@pytest.mark.slow
def test_embree_scene_agrees_with_the_bvh():
    from inei.geometry import embree
    assert embree.available(), "embreex is a dependency: its Embree library must load"
    from inei.integrators.kernels import EmbreeTracer, closest_triangle, new_scratch
    from numba import njit

    rng = np.random.default_rng(11)
    positions, faces = random_soup(400, rng)
    origins, directions = random_rays(2000, rng)
    scene = embree.EmbreeScene.build(positions, faces)
    intersect, occlude = embree.query_functions()
    tracer = EmbreeTracer(scene.handle, intersect, occlude)

    @njit
    def trace_all(tracer, origins, directions):
        stack, words, floats = new_scratch()
        face = np.empty(origins.shape[0], np.int64)
        t = np.empty(origins.shape[0])
        for i in range(origins.shape[0]):
            o = (origins[i, 0], origins[i, 1], origins[i, 2])
            d = (directions[i, 0], directions[i, 1], directions[i, 2])
            t[i], face[i], _, _ = closest_triangle(tracer, o, d, np.inf, stack, words, floats)
        return t, face

    t_embree, face_embree = trace_all(tracer, origins, directions)
    t_bvh, face_bvh, _, _ = BVH.build(positions, faces).intersect(origins, directions)
    assert np.mean(face_embree == face_bvh) > 0.999
    both = (face_embree == face_bvh) & (face_bvh >= 0)
    np.testing.assert_allclose(t_embree[both], t_bvh[both], rtol=1e-5)


# --- topology --------------------------------------------------------------------------------

def test_closedness():
    from inei.geometry import primitives

    sphere = primitives.sphere(segments=16, rings=8)
    assert is_closed(sphere.positions, sphere.faces)             # seam and poles are welded
    box = primitives.box()
    assert is_closed(box.positions, box.faces)                   # 24 split vertices, closed surface
    plane = primitives.plane()
    assert open_edge_count(plane.positions, plane.faces) == 4    # a quad's border
    open_box = box.faces[:-2]
    assert not is_closed(box.positions, open_box)


def test_subsurface_problem_names_the_material():
    from inei.geometry import primitives
    from inei.materials import Material, Subsurface

    plane = primitives.plane()
    plane.materials = [Material(name="wax", subsurface=Subsurface())]
    assert "'wax'" in subsurface_problem(plane)
    sphere = primitives.sphere(segments=12, rings=6)
    sphere.materials = [Material(subsurface=Subsurface())]
    assert subsurface_problem(sphere) is None
