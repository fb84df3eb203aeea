"""A bounding volume hierarchy over triangles, built and traversed in numba.

The path tracer's megakernel (:mod:`inei.integrators.path`) follows whole paths inside one
compiled loop, so its ray queries must be callable from numba: this module provides them.

Build
    Binned surface area heuristic (SAH, Wald 2007 "On fast construction of SAH-based
    bounding volume hierarchies"): at every node the triangle centroids are put into
    :data:`SAH_BINS` bins along each axis and the split plane minimising

        C = C_trav + (A_L N_L + A_R N_R) / A × C_isect

    is taken, unless a leaf (N × C_isect) is cheaper. Nodes are stored flat; the two
    children of an interior node are adjacent.
Traversal
    Stack-based, nearer child first, with the slab test for boxes and the Möller–Trumbore
    test for triangles (barycentrics ``u``, ``v`` weight the second and third corner,
    as in Embree). :func:`closest_hit` finds the nearest hit in (t_min, t_max),
    :func:`any_hit` stops at the first one (shadow rays).

Arrays (see :class:`BVH`) hold triangles in leaf order; ``primitive_index`` maps them back
to the caller's face indices.
"""
from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..inlined import inlined
from ..vecmath import FASTMATH  # without "nnan"/"ninf": the slab test relies on IEEE infinities (1/0)

SAH_BINS = 16
TRAVERSAL_COST = 1.0          # C_trav, relative to one triangle test
INTERSECTION_COST = 1.0       # C_isect
MAX_LEAF_SIZE = 8             # a leaf never holds more triangles than this (unless depth runs out)
MAX_TREE_DEPTH = 60           # deeper nodes become leaves, so traversal stacks stay small
TRAVERSAL_STACK_SIZE = 2 * MAX_TREE_DEPTH + 4
PARALLEL_DETERMINANT_EPSILON = 1e-14   # |det| below this: ray parallel to the triangle
NO_HIT = -1
NODE_DTYPE = np.float32       # boxes and triangles are stored in float32 (half the memory traffic)

BVHArrays = namedtuple("BVHArrays", ["node_bounds", "node_child", "node_count", "triangles"])
BVHArrays.__doc__ = """The flat arrays a numba kernel traverses.

node_bounds : (N, 2, 3) float32
    Box minimum and maximum of each node.
node_child : (N,) int32
    Interior node: index of its first child (the second follows). Leaf: first triangle.
node_count : (N,) int32
    Number of triangles of a leaf; 0 for interior nodes.
triangles : (T, 3, 3) float32
    Per triangle in leaf order: corner v0 and the edges e1 = v1 − v0, e2 = v2 − v0.
"""


# --- build ------------------------------------------------------------------------------

@njit(cache=True)
def _surface_area(lo0, lo1, lo2, hi0, hi1, hi2):
    dx, dy, dz = hi0 - lo0, hi1 - lo1, hi2 - lo2
    if dx < 0.0 or dy < 0.0 or dz < 0.0:
        return 0.0
    return 2.0 * (dx * dy + dy * dz + dz * dx)


@njit(cache=True)
def _build(box_min, box_max, centroid):
    """Binned-SAH build over primitive boxes; returns (bounds, child, count, order, node count)."""
    n = box_min.shape[0]
    max_nodes = max(2 * n - 1, 1)
    node_bounds = np.empty((max_nodes, 2, 3))
    node_child = np.zeros(max_nodes, np.int32)
    node_count = np.zeros(max_nodes, np.int32)
    order = np.arange(n).astype(np.int64)
    bin_of = np.empty(n, np.int32)

    stack_node = np.empty(TRAVERSAL_STACK_SIZE, np.int64)
    stack_start = np.empty(TRAVERSAL_STACK_SIZE, np.int64)
    stack_end = np.empty(TRAVERSAL_STACK_SIZE, np.int64)
    stack_depth = np.empty(TRAVERSAL_STACK_SIZE, np.int64)
    top = 0
    stack_node[0], stack_start[0], stack_end[0], stack_depth[0] = 0, 0, n, 0
    top = 1
    node_total = 1

    bin_count = np.zeros((3, SAH_BINS), np.int64)
    bin_bounds = np.empty((3, SAH_BINS, 2, 3))
    right_area = np.empty(SAH_BINS)
    right_count = np.empty(SAH_BINS, np.int64)

    while top > 0:
        top -= 1
        node, start, end, depth = stack_node[top], stack_start[top], stack_end[top], stack_depth[top]
        count = end - start
        # Bounds of the node's primitives and of their centroids
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        c_lo = np.full(3, np.inf)
        c_hi = np.full(3, -np.inf)
        for i in range(start, end):
            p = order[i]
            for k in range(3):
                lo[k] = min(lo[k], box_min[p, k])
                hi[k] = max(hi[k], box_max[p, k])
                c_lo[k] = min(c_lo[k], centroid[p, k])
                c_hi[k] = max(c_hi[k], centroid[p, k])
        for k in range(3):
            node_bounds[node, 0, k] = lo[k]
            node_bounds[node, 1, k] = hi[k]

        make_leaf = count <= 1 or depth >= MAX_TREE_DEPTH
        best_axis, best_split = -1, -1
        if not make_leaf:
            # Bin the centroids along every axis
            bin_count[:, :] = 0
            bin_bounds[:, :, 0, :] = np.inf
            bin_bounds[:, :, 1, :] = -np.inf
            for i in range(start, end):
                p = order[i]
                for axis in range(3):
                    extent = c_hi[axis] - c_lo[axis]
                    b = 0
                    if extent > 0.0:
                        b = int(SAH_BINS * (centroid[p, axis] - c_lo[axis]) / extent)
                        b = min(max(b, 0), SAH_BINS - 1)
                    bin_count[axis, b] += 1
                    for k in range(3):
                        bin_bounds[axis, b, 0, k] = min(bin_bounds[axis, b, 0, k], box_min[p, k])
                        bin_bounds[axis, b, 1, k] = max(bin_bounds[axis, b, 1, k], box_max[p, k])
            # Sweep the split planes: C = C_trav + (A_L N_L + A_R N_R) / A C_isect
            parent_area = _surface_area(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
            best_cost = np.inf
            for axis in range(3):
                if c_hi[axis] - c_lo[axis] <= 0.0:
                    continue
                r_lo = np.full(3, np.inf)
                r_hi = np.full(3, -np.inf)
                r_n = 0
                for b in range(SAH_BINS - 1, 0, -1):
                    r_n += bin_count[axis, b]
                    for k in range(3):
                        r_lo[k] = min(r_lo[k], bin_bounds[axis, b, 0, k])
                        r_hi[k] = max(r_hi[k], bin_bounds[axis, b, 1, k])
                    right_count[b] = r_n
                    right_area[b] = _surface_area(r_lo[0], r_lo[1], r_lo[2], r_hi[0], r_hi[1], r_hi[2])
                l_lo = np.full(3, np.inf)
                l_hi = np.full(3, -np.inf)
                l_n = 0
                for b in range(0, SAH_BINS - 1):
                    l_n += bin_count[axis, b]
                    for k in range(3):
                        l_lo[k] = min(l_lo[k], bin_bounds[axis, b, 0, k])
                        l_hi[k] = max(l_hi[k], bin_bounds[axis, b, 1, k])
                    if l_n == 0 or right_count[b + 1] == 0:
                        continue
                    left_area = _surface_area(l_lo[0], l_lo[1], l_lo[2], l_hi[0], l_hi[1], l_hi[2])
                    cost = TRAVERSAL_COST + INTERSECTION_COST * (
                        left_area * l_n + right_area[b + 1] * right_count[b + 1]) / max(parent_area, 1e-300)
                    if cost < best_cost:
                        best_cost, best_axis, best_split = cost, axis, b + 1
            leaf_cost = INTERSECTION_COST * count
            if best_axis < 0:
                make_leaf = count <= MAX_LEAF_SIZE   # all centroids coincide
            elif count <= MAX_LEAF_SIZE and leaf_cost <= best_cost:
                make_leaf = True

        if make_leaf:
            node_child[node] = start
            node_count[node] = count
            continue

        # Partition the primitives at the chosen plane (or, failing that, at the median)
        mid = start
        if best_axis >= 0:
            extent = c_hi[best_axis] - c_lo[best_axis]
            for i in range(start, end):
                p = order[i]
                b = int(SAH_BINS * (centroid[p, best_axis] - c_lo[best_axis]) / extent)
                b = min(max(b, 0), SAH_BINS - 1)
                if b < best_split:
                    order[i], order[mid] = order[mid], order[i]
                    mid += 1
        if mid == start or mid == end:
            mid = start + count // 2

        child = node_total
        node_total += 2
        node_child[node] = child
        node_count[node] = 0
        stack_node[top], stack_start[top], stack_end[top], stack_depth[top] = child + 1, mid, end, depth + 1
        top += 1
        stack_node[top], stack_start[top], stack_end[top], stack_depth[top] = child, start, mid, depth + 1
        top += 1
    return node_bounds[:node_total].copy(), node_child[:node_total].copy(), node_count[:node_total].copy(), order, node_total


@njit(cache=True, parallel=True)
def triangle_records(positions, faces, order):
    """The triangles as the ray queries read them: first corner and two edges, in ``order``.

    Parameters
    ----------
    positions : (V, 3) float64
    faces : (F, 3) int64
    order : (T,) int64
        Face index of each record: a BVH's leaf order, or ``arange(F)`` (face order, as Embree keeps).

    Returns
    -------
    (T, 3, 3) float64
        Per record ``v0``, ``e1 = v1 - v0`` and ``e2 = v2 - v0`` of face ``order[i]``.
    """
    n = order.shape[0]
    triangles = np.empty((n, 3, 3))
    for i in prange(n):
        f = order[i]
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        for k in range(3):
            triangles[i, 0, k] = positions[a, k]
            triangles[i, 1, k] = positions[b, k] - positions[a, k]
            triangles[i, 2, k] = positions[c, k] - positions[a, k]
    return triangles


@njit(cache=True, parallel=True)
def _triangle_boxes(positions, faces):
    n = faces.shape[0]
    box_min = np.empty((n, 3))
    box_max = np.empty((n, 3))
    centroid = np.empty((n, 3))
    for i in prange(n):
        for k in range(3):
            a, b, c = positions[faces[i, 0], k], positions[faces[i, 1], k], positions[faces[i, 2], k]
            box_min[i, k] = min(a, min(b, c))
            box_max[i, k] = max(a, max(b, c))
            centroid[i, k] = (a + b + c) / 3.0
    return box_min, box_max, centroid


def conservative_float32(bounds: np.ndarray) -> np.ndarray:
    """(N, 2, 3) boxes rounded outwards to float32, so they still contain their triangles."""
    lo, hi = bounds[:, 0], bounds[:, 1]
    lo32, hi32 = lo.astype(np.float32), hi.astype(np.float32)
    lo32 = np.where(lo32 > lo, np.nextafter(lo32, np.float32(-np.inf)), lo32)
    hi32 = np.where(hi32 < hi, np.nextafter(hi32, np.float32(np.inf)), hi32)
    return np.ascontiguousarray(np.stack([lo32, hi32], axis=1))


@dataclass
class BVH:
    """A triangle BVH.

    Attributes
    ----------
    arrays : BVHArrays
        What the numba traversal functions take.
    primitive_index : (T,) int64
        Face index (in the caller's ``faces``) of each triangle in leaf order.
    """

    arrays: BVHArrays
    primitive_index: np.ndarray

    @classmethod
    def build(cls, positions: np.ndarray, faces: np.ndarray) -> "BVH":
        """Build over triangles ``faces`` (F, 3) int of ``positions`` (V, 3) float."""
        positions = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1, 3)
        faces = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
        if len(faces) == 0:
            bounds = np.array([[[np.inf] * 3, [-np.inf] * 3]], NODE_DTYPE)
            return cls(BVHArrays(bounds, np.zeros(1, np.int32), np.zeros(1, np.int32), np.zeros((0, 3, 3), NODE_DTYPE)),
                       np.zeros(0, np.int64))
        box_min, box_max, centroid = _triangle_boxes(positions, faces)
        bounds, child, count, order, _ = _build(box_min, box_max, centroid)
        return cls(BVHArrays(conservative_float32(bounds), child, count,
                             triangle_records(positions, faces, order).astype(NODE_DTYPE)), order)

    @property
    def node_count(self) -> int:
        return len(self.arrays.node_count)

    def intersect(self, origins, directions, t_max=np.inf):
        """Closest hits of rays ``(R, 3)``: ``t`` (R,) (inf: none), ``face`` (R,) (−1: none), ``u``, ``v``."""
        origins = np.ascontiguousarray(origins, dtype=np.float64).reshape(-1, 3)
        directions = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 3)
        t, prim, u, v = _intersect_batch(self.arrays, origins, directions, float(t_max))
        face = np.full(len(prim), NO_HIT, np.int64)
        face[prim >= 0] = self.primitive_index[prim[prim >= 0]]
        return t, face, u, v

    def occluded(self, origins, directions, t_max=np.inf) -> np.ndarray:
        """Whether each ray ``(R, 3)`` hits anything in (0, t_max) (scalar or (R,))."""
        origins = np.ascontiguousarray(origins, dtype=np.float64).reshape(-1, 3)
        directions = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 3)
        t_max = np.ascontiguousarray(np.broadcast_to(np.asarray(t_max, np.float64), (len(origins),)))
        return _occluded_batch(self.arrays, origins, directions, t_max)


# --- traversal --------------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def _box_entry(bounds, node, ox, oy, oz, inv_x, inv_y, inv_z, t_max):
    """Slab test: the ray's entry distance into the node's box, or inf when it misses."""
    t0x = (bounds[node, 0, 0] - ox) * inv_x
    t1x = (bounds[node, 1, 0] - ox) * inv_x
    t0y = (bounds[node, 0, 1] - oy) * inv_y
    t1y = (bounds[node, 1, 1] - oy) * inv_y
    t0z = (bounds[node, 0, 2] - oz) * inv_z
    t1z = (bounds[node, 1, 2] - oz) * inv_z
    t_near = max(max(min(t0x, t1x), min(t0y, t1y)), max(min(t0z, t1z), 0.0))
    t_far = min(min(max(t0x, t1x), max(t0y, t1y)), min(max(t0z, t1z), t_max))
    if t_near <= t_far:
        return t_near
    return np.inf


@inlined(fastmath=FASTMATH)
def intersect_triangle(triangles, i, ox, oy, oz, dx, dy, dz):
    """Möller–Trumbore: (t, u, v) of the ray against triangle ``i``; t = inf when it misses."""
    e1x, e1y, e1z = triangles[i, 1, 0], triangles[i, 1, 1], triangles[i, 1, 2]
    e2x, e2y, e2z = triangles[i, 2, 0], triangles[i, 2, 1], triangles[i, 2, 2]
    # P = D × e2, det = e1 · P
    px, py, pz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if abs(det) < PARALLEL_DETERMINANT_EPSILON:
        return np.inf, 0.0, 0.0
    inv_det = 1.0 / det
    sx, sy, sz = ox - triangles[i, 0, 0], oy - triangles[i, 0, 1], oz - triangles[i, 0, 2]
    u = (sx * px + sy * py + sz * pz) * inv_det
    if u < 0.0 or u > 1.0:
        return np.inf, 0.0, 0.0
    # Q = S × e1
    qx, qy, qz = sy * e1z - sz * e1y, sz * e1x - sx * e1z, sx * e1y - sy * e1x
    v = (dx * qx + dy * qy + dz * qz) * inv_det
    if v < 0.0 or u + v > 1.0:
        return np.inf, 0.0, 0.0
    t = (e2x * qx + e2y * qy + e2z * qz) * inv_det
    return t, u, v


@inlined(fastmath=FASTMATH)
def _safe_inverse(d):
    if d == 0.0:
        return np.inf
    return 1.0 / d


@njit(fastmath=FASTMATH, cache=True)
def closest_hit(bvh, ox, oy, oz, dx, dy, dz, t_min, t_max, stack):
    """Nearest triangle hit with t in (t_min, t_max).

    Returns ``(t, triangle, u, v)``; ``triangle`` indexes ``bvh.triangles`` (leaf order) and
    is :data:`NO_HIT` when nothing is hit. ``stack`` is scratch space of
    :data:`TRAVERSAL_STACK_SIZE` int32.
    """
    bounds, child, count, triangles = bvh.node_bounds, bvh.node_child, bvh.node_count, bvh.triangles
    if triangles.shape[0] == 0:
        return np.inf, NO_HIT, 0.0, 0.0
    inv_x, inv_y, inv_z = _safe_inverse(dx), _safe_inverse(dy), _safe_inverse(dz)
    best_t, best_tri, best_u, best_v = t_max, NO_HIT, 0.0, 0.0
    if _box_entry(bounds, 0, ox, oy, oz, inv_x, inv_y, inv_z, best_t) == np.inf:
        return np.inf, NO_HIT, 0.0, 0.0
    top = 0
    node = 0
    while True:
        n = count[node]
        if n > 0:
            # Leaf: test its triangles
            first = child[node]
            for i in range(first, first + n):
                t, u, v = intersect_triangle(triangles, i, ox, oy, oz, dx, dy, dz)
                if t_min < t < best_t:
                    best_t, best_tri, best_u, best_v = t, i, u, v
        else:
            # Interior: visit the nearer child first, remember the other
            left = child[node]
            right = left + 1
            t_left = _box_entry(bounds, left, ox, oy, oz, inv_x, inv_y, inv_z, best_t)
            t_right = _box_entry(bounds, right, ox, oy, oz, inv_x, inv_y, inv_z, best_t)
            if t_left != np.inf:
                if t_right != np.inf:
                    if t_left <= t_right:
                        stack[top] = right
                        node = left
                    else:
                        stack[top] = left
                        node = right
                    top += 1
                    continue
                node = left
                continue
            if t_right != np.inf:
                node = right
                continue
        # Pop the next node that may still hold a nearer hit
        if top == 0:
            break
        top -= 1
        node = stack[top]
    if best_tri == NO_HIT:
        return np.inf, NO_HIT, 0.0, 0.0
    return best_t, best_tri, best_u, best_v


@njit(fastmath=FASTMATH, cache=True)
def any_hit(bvh, ox, oy, oz, dx, dy, dz, t_min, t_max, stack):
    """Whether any triangle is hit with t in (t_min, t_max) (shadow rays)."""
    bounds, child, count, triangles = bvh.node_bounds, bvh.node_child, bvh.node_count, bvh.triangles
    if triangles.shape[0] == 0:
        return False
    inv_x, inv_y, inv_z = _safe_inverse(dx), _safe_inverse(dy), _safe_inverse(dz)
    if _box_entry(bounds, 0, ox, oy, oz, inv_x, inv_y, inv_z, t_max) == np.inf:
        return False
    top = 0
    node = 0
    while True:
        n = count[node]
        if n > 0:
            first = child[node]
            for i in range(first, first + n):
                t, u, v = intersect_triangle(triangles, i, ox, oy, oz, dx, dy, dz)
                if t_min < t < t_max:
                    return True
        else:
            left = child[node]
            right = left + 1
            hit_left = _box_entry(bounds, left, ox, oy, oz, inv_x, inv_y, inv_z, t_max) != np.inf
            hit_right = _box_entry(bounds, right, ox, oy, oz, inv_x, inv_y, inv_z, t_max) != np.inf
            if hit_left:
                if hit_right:
                    stack[top] = right
                    top += 1
                node = left
                continue
            if hit_right:
                node = right
                continue
        if top == 0:
            return False
        top -= 1
        node = stack[top]


@njit(fastmath=FASTMATH, cache=True, parallel=True)
def _intersect_batch(bvh, origins, directions, t_max):
    n = origins.shape[0]
    t_out = np.empty(n)
    prim_out = np.empty(n, np.int64)
    u_out = np.empty(n)
    v_out = np.empty(n)
    chunk = 1024
    for c in prange((n + chunk - 1) // chunk):
        stack = np.empty(TRAVERSAL_STACK_SIZE, np.int32)
        for r in range(c * chunk, min(n, (c + 1) * chunk)):
            t, prim, u, v = closest_hit(bvh, origins[r, 0], origins[r, 1], origins[r, 2],
                                        directions[r, 0], directions[r, 1], directions[r, 2], 0.0, t_max, stack)
            t_out[r], prim_out[r], u_out[r], v_out[r] = t, prim, u, v
    return t_out, prim_out, u_out, v_out


@njit(fastmath=FASTMATH, cache=True, parallel=True)
def _occluded_batch(bvh, origins, directions, t_max):
    n = origins.shape[0]
    out = np.empty(n, np.bool_)
    chunk = 1024
    for c in prange((n + chunk - 1) // chunk):
        stack = np.empty(TRAVERSAL_STACK_SIZE, np.int32)
        for r in range(c * chunk, min(n, (c + 1) * chunk)):
            out[r] = any_hit(bvh, origins[r, 0], origins[r, 1], origins[r, 2],
                             directions[r, 0], directions[r, 1], directions[r, 2], 0.0, t_max[r], stack)
    return out
