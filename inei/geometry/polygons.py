"""Polygons to triangles: fans for triangles and quads, ear clipping for n-gons.

Ear clipping takes time quadratic in the corners, so it is bounded: a polygon of more than
:data:`EAR_CLIP_MAX_CORNERS` corners, or any polygon once the file's ear clipping has
used :data:`EAR_CLIP_MAX_WORK` (n (n + :data:`EAR_CLIP_OVERHEAD_CORNERS`) per polygon of n
corners), becomes a fan instead, in linear time. A convex polygon's fan is exact; for a concave one the fan may overlap
itself, and one warning says how many polygons were so treated.

Every routine works on points moved to the polygon's centroid first, so coordinates far
from the origin (14678 in tinyobjloader issue 295) keep their precision. The polygon's
plane comes from Newell's normal, which is the area-weighted normal of any simple
polygon, convex or not, and stays meaningful when some corners are collinear.
"""
from __future__ import annotations

import warnings

import numpy as np

AREA_TOLERANCE = 1e-12
"""Signed areas below this fraction of the polygon's squared extent count as zero."""
EAR_CLIP_MAX_CORNERS = 1000
"""Largest polygon that is ear clipped (about half a second); larger ones become fans."""
EAR_CLIP_OVERHEAD_CORNERS = 400
"""Ear clipping's fixed cost per corner, counted as this many corners of work (n (n + 400))."""
EAR_CLIP_MAX_WORK = 3 * 10**7
"""Most ear-clipping work (about 10 s) for one call; later polygons become fans."""


def newell_normal(points: np.ndarray) -> np.ndarray:
    """Newell's normal of polygons: twice the vector area, pointing by the right-hand rule.

    Parameters
    ----------
    points : (..., n, 3) float
        Corners in order (ideally centred on their mean).

    Returns
    -------
    (..., 3) float
    """
    following = np.roll(points, -1, axis=-2)
    return np.cross(points, following).sum(axis=-2)


def _cross_2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _fan(count: int) -> np.ndarray:
    return np.stack([np.zeros(count - 2, int), np.arange(1, count - 1), np.arange(2, count)], axis=1)


def _plane_coordinates(points: np.ndarray):
    """(n, 2) coordinates of the corners in their plane (counter-clockwise), or None if it has no area."""
    local = points - points.mean(axis=0)
    normal = newell_normal(local)
    length = np.linalg.norm(normal)
    if not np.isfinite(length) or length == 0:
        return None
    normal = normal / length
    helper = np.eye(3)[np.argmin(np.abs(normal))]
    axis_u = np.cross(normal, helper)
    axis_u /= np.linalg.norm(axis_u)
    axis_v = np.cross(normal, axis_u)
    return np.stack([local @ axis_u, local @ axis_v], axis=1)


def is_convex(points: np.ndarray) -> bool:
    """Whether a polygon turns the same way at every corner (collinear corners allowed), in O(n)."""
    xy = _plane_coordinates(points)
    if xy is None:
        return False
    extent = np.ptp(xy, axis=0).max()
    edges = np.roll(xy, -1, axis=0) - xy
    turn = _cross_2d(np.roll(edges, 1, axis=0), edges)
    return bool((turn >= -AREA_TOLERANCE * extent * extent).all())


def ear_clip(points: np.ndarray) -> np.ndarray:
    """Triangulate one simple polygon (convex or concave) by ear clipping.

    Parameters
    ----------
    points : (n, 3) float
        Corners in order, n >= 3.

    Returns
    -------
    (n - 2, 3) int
        Corner indices of the triangles, wound like the polygon.

    Notes
    -----
    An ear is a convex corner whose triangle holds no other remaining corner; clipping it
    leaves a simple polygon with one corner fewer. Self-intersecting or degenerate input
    has no ear at some step; then the most convex corner is clipped anyway, so there are
    always n - 2 triangles.
    """
    count = len(points)
    if count == 3:
        return np.array([[0, 1, 2]])
    xy = _plane_coordinates(points)  # counter-clockwise in (u, v)
    if xy is None:
        return _fan(count)
    extent = np.ptp(xy, axis=0).max()
    epsilon = AREA_TOLERANCE * extent * extent

    remaining = list(range(count))
    triangles = []
    while len(remaining) > 3:
        ring = np.array(remaining)
        a, b, c = xy[np.roll(ring, 1)], xy[ring], xy[np.roll(ring, -1)]
        turn = _cross_2d(b - a, c - b)  # > 0 at convex corners
        chosen = None
        for k in np.flatnonzero(turn > epsilon):
            others = np.delete(ring, [(k - 1) % len(ring), k, (k + 1) % len(ring)])
            p = xy[others]
            inside = ((_cross_2d(b[k] - a[k], p - a[k]) >= -epsilon)
                      & (_cross_2d(c[k] - b[k], p - b[k]) >= -epsilon)
                      & (_cross_2d(a[k] - c[k], p - c[k]) >= -epsilon))
            # a repeated corner position touches the triangle without blocking the ear
            touching = np.zeros(len(p), bool)
            for corner in (a[k], b[k], c[k]):
                touching |= np.einsum("ij,ij->i", p - corner, p - corner) <= epsilon
            if not (inside & ~touching).any():
                chosen = int(k)
                break
        if chosen is None:
            chosen = int(np.argmax(turn))
        triangles.append((remaining[chosen - 1], remaining[chosen], remaining[(chosen + 1) % len(remaining)]))
        del remaining[chosen]
    triangles.append(tuple(remaining))
    return np.array(triangles)


def triangulate_polygons(points: np.ndarray, counts: np.ndarray, source=None) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate polygons stored one after another.

    Parameters
    ----------
    points : (C, 3) float
        Corner positions of all polygons, polygon after polygon.
    counts : (P,) int
        Corners per polygon; polygons with fewer than 3 give no triangles.
    source : str or path-like, optional
        The file the polygons came from, named in the warning about fans.

    Returns
    -------
    triangles : (T, 3) int64
        Indices into ``points`` (corner indices), counter-clockwise like the polygons.
    polygon : (T,) int64
        The polygon each triangle came from, in increasing order.
    """
    counts = np.asarray(counts, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    pieces, owners = [], []

    triangle = np.flatnonzero(counts == 3)
    pieces.append(starts[triangle, None] + np.arange(3))
    owners.append(triangle)

    quad = np.flatnonzero(counts == 4)
    if len(quad):
        corners = starts[quad, None] + np.arange(4)
        q = points[corners]
        q = q - q.mean(axis=1, keepdims=True)
        normal = newell_normal(q)
        edges = np.roll(q, -1, axis=1) - q  # edge k runs from corner k to k + 1
        turn = np.einsum("qkj,qj->qk", np.cross(np.roll(edges, 1, axis=1), edges), normal)
        # a simple quad has at most one reflex corner; the diagonal must start there
        reflex_odd = (turn[:, 1] < 0) | (turn[:, 3] < 0)
        split = np.where(reflex_odd[:, None, None], [[1, 2, 3], [1, 3, 0]], [[0, 1, 2], [0, 2, 3]])
        pieces.append(np.take_along_axis(corners[:, None, :].repeat(2, axis=1), split, axis=2).reshape(-1, 3))
        owners.append(quad.repeat(2))

    work, fanned = 0, 0
    for index in np.flatnonzero(counts > 4):
        start, count = starts[index], counts[index]
        corners = points[start:start + count]
        cost = count * (count + EAR_CLIP_OVERHEAD_CORNERS)
        if count <= EAR_CLIP_MAX_CORNERS and work + cost <= EAR_CLIP_MAX_WORK:
            work += cost
            pieces.append(start + ear_clip(corners))
        else:
            fanned += not is_convex(corners)
            pieces.append(start + _fan(count))
        owners.append(np.full(count - 2, index))
    if fanned:
        warnings.warn(f"{source}: " * (source is not None) + f"{fanned} concave polygon(s) past the ear-clipping bound ({EAR_CLIP_MAX_CORNERS} corners, "
                      "or the work bound in all) were split as fans and may overlap",
                      stacklevel=2)

    triangles = np.concatenate(pieces).astype(np.int64).reshape(-1, 3)
    polygon = np.concatenate(owners).astype(np.int64)
    order = np.argsort(polygon, kind="stable")
    return triangles[order], polygon[order]
