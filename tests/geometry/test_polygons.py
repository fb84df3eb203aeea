"""Polygon triangulation: ear clipping tiles concave polygons, far from the origin too."""
import warnings

import numpy as np
import pytest

from inei.geometry import polygons
from inei.geometry.polygons import ear_clip, newell_normal, triangulate_polygons

L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]  # area 3, reflex corner at (1, 1)
STAR = [(np.cos(a) * r, np.sin(a) * r) for a, r in
        zip(np.linspace(0, 2 * np.pi, 10, endpoint=False), [2, 0.7] * 5)]
COMB = [(0, 0), (5, 0), (5, 3), (4, 3), (4, 1), (3, 1), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]


def lift(points_2d, offset=(0.0, 0.0, 0.0), tilt=True):
    """Put 2D points on a tilted plane in 3D, moved by ``offset``."""
    points = np.array([(x, y, 0.0) for x, y in points_2d], dtype=float)
    if tilt:
        angle = 0.7
        rotation = np.array([[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]])
        points = points @ rotation.T
    return points + np.asarray(offset)


def polygon_area(points_2d):
    x, y = np.array(points_2d, float).T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.mark.parametrize("shape", [L_SHAPE, STAR, COMB], ids=["L", "star", "comb"])
@pytest.mark.parametrize("offset", [(0, 0, 0), (14678.0, -9605.0, 1e4), (1e7, 1e7, -1e7)])
@pytest.mark.parametrize("start", [0, 3])
def test_ear_clipping_tiles_the_polygon(shape, offset, start):
    shape = shape[start:] + shape[:start]
    points = lift(shape, offset)
    triangles = ear_clip(points)
    assert triangles.shape == (len(shape) - 2, 3)
    unit = newell_normal(points - points.mean(axis=0))
    unit /= np.linalg.norm(unit)
    local = points - points.mean(axis=0)
    a, b, c = (local[triangles[:, k]] for k in range(3))
    projected = np.cross(b - a, c - a) @ unit / 2
    assert (projected > 0).all()  # wound like the polygon: none flipped
    assert projected.sum() == pytest.approx(polygon_area(shape), rel=1e-6)  # no overlap, nothing missing


def test_collinear_and_repeated_corners_still_give_n_minus_2():
    square_with_extras = lift([(0, 0), (1, 0), (2, 0), (2, 2), (2, 2), (0, 2)], tilt=False)
    triangles = ear_clip(square_with_extras)
    assert len(triangles) == 4
    a, b, c = (square_with_extras[triangles[:, k]] for k in range(3))
    assert np.cross(b - a, c - a)[:, 2].sum() / 2 == pytest.approx(4.0)


def test_degenerate_polygon_falls_back_to_a_fan():
    points = np.zeros((5, 3))
    assert len(ear_clip(points)) == 3


def test_concave_quads_split_at_the_reflex_corner():
    # dart: reflex corner at index 1 or 3; a fan from corner 0 would overlap outside
    dart = lift([(0, 0), (1, 0.4), (2, 0), (1, 2)], tilt=False)
    for roll in range(4):
        quad = np.roll(dart, roll, axis=0)
        triangles, owner = triangulate_polygons(quad, [4])
        a, b, c = (quad[triangles[:, k]] for k in range(3))
        signed = np.cross(b - a, c - a)[:, 2]
        assert (signed > 0).all() and signed.sum() / 2 == pytest.approx(polygon_area(dart[:, :2]))
        assert owner.tolist() == [0, 0]


def test_mixed_polygons_keep_their_order():
    points = np.concatenate([lift([(0, 0), (1, 0), (0, 1)]), lift(L_SHAPE), lift([(5, 5), (6, 6)]),
                             lift([(0, 0), (1, 0), (1, 1), (0, 1)])])
    triangles, owner = triangulate_polygons(points, [3, 6, 2, 4])
    assert owner.tolist() == [0, 1, 1, 1, 1, 3, 3]
    assert triangles[0].tolist() == [0, 1, 2] and triangles[-2:].min() == 11  # the 2-gon gives nothing
    assert triangles.min() >= 0 and triangles.max() < len(points)


def star(corners: int) -> np.ndarray:
    """A star polygon in the z = 0 plane: concave at every other corner."""
    angles = np.linspace(0, 2 * np.pi, corners, endpoint=False)
    radius = np.where(np.arange(corners) % 2 == 0, 1.0, 0.5)
    return np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(corners)], axis=1)


def test_a_million_corner_polygon_becomes_a_fan_with_a_warning():
    corners = 10**6
    with pytest.warns(UserWarning, match="bunny.obj: 1 concave polygon"):
        triangles, polygon = triangulate_polygons(star(corners), np.array([corners]), "bunny.obj")
    assert triangles.shape == (corners - 2, 3) and (polygon == 0).all()
    assert (triangles[:, 0] == 0).all() and (triangles[:, 2] - triangles[:, 1] == 1).all()


def test_a_large_convex_polygon_is_fanned_without_a_warning():
    corners = polygons.EAR_CLIP_MAX_CORNERS + 1
    angles = np.linspace(0, 2 * np.pi, corners, endpoint=False)
    circle = np.stack([np.cos(angles), np.sin(angles), np.zeros(corners)], axis=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        triangles, _ = triangulate_polygons(circle, np.array([corners]))
    assert len(triangles) == corners - 2 and polygons.is_convex(circle) and not polygons.is_convex(star(12))


def test_the_work_bound_covers_many_polygons(monkeypatch):
    comb = lift(COMB)
    monkeypatch.setattr(polygons, "EAR_CLIP_MAX_WORK", 3 * len(COMB) * (len(COMB) + polygons.EAR_CLIP_OVERHEAD_CORNERS))
    points = np.concatenate([comb] * 5)
    with pytest.warns(UserWarning, match="2 concave polygon"):
        triangles, _ = triangulate_polygons(points, np.full(5, len(COMB)))
    first = ear_clip(comb)
    assert (triangles[:len(first)] == first).all()  # those within the bound are ear clipped as before
