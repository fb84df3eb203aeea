"""Primary visibility by rasterisation: a z-buffer over triangles, then exact ray hits.

The image plane is the camera's (:class:`inei.camera.Camera`): pixel (x, y) covers
[x, x+1) × [y, y+1) in raster space, y down, and a sample at offset (o_x, o_y) lies at
(x + o_x, y + o_y). For every sample the rasteriser finds the nearest triangle; then the
sample's ray (the one :meth:`Camera.ray_directions` gives) is intersected with that one
triangle (Möller–Trumbore), so t and the barycentrics (u, v) are exactly a ray caster's.

Steps
-----
1. Eye space: x right, y up, the camera looking down −z; eye depth w = −z.
2. Clipping, in eye space, against the near plane w = near and a guard band
   |x| <= G·tan(fov/2)·aspect·w, |y| <= G·tan(fov/2)·w (``GUARD_BAND``). Triangles wholly
   inside keep their projected vertices; those crossing a plane are clipped
   (Sutherland–Hodgman) and fanned into triangles of the same face; wholly outside: dropped.
3. Projection to raster space, snapped to a grid of 1/``SUBPIXEL`` pixel. Edge functions
   are then exact int64 arithmetic, so a sample on an edge shared by two triangles belongs
   to exactly one of them (fill rule: an edge owns its samples when it runs upward, or
   rightward if horizontal, with the triangle wound clockwise on screen).
4. Depth test on 1/w, which is affine in raster space (the perspective-correct depth).
   Rows are split into bands of ``BAND_ROWS``; triangles are binned by band and the bands
   shared among the cores.
5. Exact hits: Möller–Trumbore of each covered sample's ray against its face.

An orthographic camera is rasterised as a perspective one after a projective map of eye
space that keeps triangles triangles (:func:`orthographic_as_perspective`): (x, y, w) ↦
(x w′, y w′, w′) with w′ = 1/(D − w), so x′/w′ = x and 1/w′ = D − w is the affine depth
of the orthographic view, still increasing with w.

The kernels take a handful of named bundles: the :class:`View`, the
:class:`ProjectedVertices`, the :class:`ScreenTriangles`, the :class:`Bands`, the
:class:`SampleOffsets`, the camera's :class:`RayBasis` and the :class:`HitBuffers`.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..inlined import inlined
from ..workers import run_workers, share

# Raster positions are snapped to 1/SUBPIXEL pixel (8 bits of sub-pixel precision).
SUBPIXEL = 256
# Clip against a guard band GUARD_BAND times the view frustum, so snapped coordinates stay
# small enough for exact int64 edge functions.
GUARD_BAND = 4.0
# Near plane, as a fraction of the distance from the eye to the farthest vertex.
NEAR_FRACTION = 1e-7
# Rows per band: the unit of work shared among the cores.
BAND_ROWS = 32
# Most vertices a triangle clipped by 5 planes can have.
MAX_CLIPPED_VERTICES = 8

KERNEL_OPTIONS = dict(fastmath=False, cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
# Kernels are called from Python only (no C callback wrapper); helpers that only compiled code
# calls have no CPython wrapper either, and those in inner loops are @inlined (inei.inlined):
# compiled once and inlined by LLVM. The kernels are workers run on threads (inei.workers): a
# prange would compile each of them twice.
HELPER_OPTIONS = dict(KERNEL_OPTIONS, no_cpython_wrapper=True)
INLINE_OPTIONS = dict(error_model="numpy")   # of the @inlined helpers (KERNEL_OPTIONS' maths)

# The kernels read their bundles' arrays into locals, one plain assignment per field
# (``x = bundle.x``): inside a prange loop, numba (0.68) loses writes to an array reached
# through a NamedTuple, or tuple-unpacked from one (numba issues #5872, #7135, #10338).


# --- bundles -------------------------------------------------------------------------------

class View(NamedTuple):
    """The eye-space frustum and the raster it projects onto.

    Attributes
    ----------
    near : float
        Eye depth w of the near plane.
    tan_x, tan_y : float
        tan(fov/2)·aspect and tan(fov/2): half the frustum's width and height at w = 1.
    width, height : int
        The raster, in pixels.
    """

    near: float
    tan_x: float
    tan_y: float
    width: int
    height: int


class ProjectedVertices(NamedTuple):
    """Every vertex's outcode and, when inside every clip plane, where it projects.

    Attributes
    ----------
    outcode : (V,) int64
        Bit p set where the vertex lies outside clip plane p.
    x, y : (V,) int64
        Snapped raster position, in 1/SUBPIXEL pixels (0 where the outcode is not 0).
    inverse_w : (V,) float64
        1/w (0 where the outcode is not 0).
    """

    outcode: np.ndarray
    x: np.ndarray
    y: np.ndarray
    inverse_w: np.ndarray


class ScreenTriangles(NamedTuple):
    """The clipped, projected triangles (T of them), each keeping the face it came from.

    Attributes
    ----------
    face : (T,) int32
        Index of the mesh face.
    x, y : (T, 3) int64
        Snapped raster positions of the corners, in 1/SUBPIXEL pixels.
    inverse_w : (T, 3) float64
        1/w at the corners.
    """

    face: np.ndarray
    x: np.ndarray
    y: np.ndarray
    inverse_w: np.ndarray


class Bands(NamedTuple):
    """Screen triangles binned by band of ``BAND_ROWS`` rows (B bands).

    Attributes
    ----------
    start : (B + 1,) int64
        Band b's triangles are ``items[start[b]:start[b + 1]]``.
    items : (N,) int64
        Screen-triangle indices.
    """

    start: np.ndarray
    items: np.ndarray


class SampleOffsets(NamedTuple):
    """The S sub-pixel sample positions: float in [0, 1) for rays, int64 in 1/SUBPIXEL
    pixels for the rasteriser.

    Attributes
    ----------
    x, y : (S,)
    """

    x: np.ndarray
    y: np.ndarray


class RayBasis(NamedTuple):
    """The camera's rays, as :meth:`Camera.ray_directions` builds them.

    Attributes
    ----------
    origin : (3,) float64
        The eye.
    right, up, backward : (3,) float64
        The camera's unit axes (it looks down −backward).
    half_width, half_height : float
        Half the image plane at unit distance (tan(fov/2)·aspect, tan(fov/2)), or in scene
        units for an orthographic camera.
    orthographic : bool
        Rays start on the image plane and run along −backward.
    """

    origin: np.ndarray
    right: np.ndarray
    up: np.ndarray
    backward: np.ndarray
    half_width: float
    half_height: float
    orthographic: bool


class HitBuffers(NamedTuple):
    """Where the exact hits go, per sample.

    Attributes
    ----------
    t, u, v : (S, H, W) float32
        Distance along the unit ray and barycentrics (inf, 0, 0 for no hit).
    """

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray


# --- clipping and projection --------------------------------------------------------------

@inlined(**INLINE_OPTIONS)
def _plane_distance(plane, x, y, w, near, guard_x, guard_y):
    """Signed distance-like value of eye point (x, y, w) to clip plane ``plane``; >= 0 is inside."""
    if plane == 0:
        return w - near
    if plane == 1:
        return guard_x * w - x
    if plane == 2:
        return guard_x * w + x
    if plane == 3:
        return guard_y * w - y
    return guard_y * w + y


@njit(**HELPER_OPTIONS)
def _clip_polygon(polygon, count, scratch, near, guard_x, guard_y):
    """Sutherland–Hodgman: clip the (count, 3) eye-space polygon (x, y, w) in place against
    the near plane and the guard band; returns the new vertex count (0: nothing left).

    New vertices are interpolated from the inside vertex toward the outside one, so an
    edge shared by two triangles is cut at bit-identical points in both.
    """
    for plane in range(5):
        if count == 0:
            return 0
        kept = 0
        for i in range(count):
            j = (i + 1) % count
            d_i = _plane_distance(plane, polygon[i, 0], polygon[i, 1], polygon[i, 2], near, guard_x, guard_y)
            d_j = _plane_distance(plane, polygon[j, 0], polygon[j, 1], polygon[j, 2], near, guard_x, guard_y)
            if d_i >= 0.0:
                scratch[kept, 0], scratch[kept, 1], scratch[kept, 2] = polygon[i, 0], polygon[i, 1], polygon[i, 2]
                kept += 1
            if (d_i >= 0.0) != (d_j >= 0.0):
                inside, outside, d_in, d_out = (i, j, d_i, d_j) if d_i >= 0.0 else (j, i, d_j, d_i)
                s = d_in / (d_in - d_out)
                for c in range(3):
                    scratch[kept, c] = polygon[inside, c] + s * (polygon[outside, c] - polygon[inside, c])
                kept += 1
        for i in range(kept):
            polygon[i, 0], polygon[i, 1], polygon[i, 2] = scratch[i, 0], scratch[i, 1], scratch[i, 2]
        count = kept
    return count


@inlined(**INLINE_OPTIONS)
def _smaller(a, b):
    """min(a, b). numba compiles its own min and max once per arity and argument types."""
    return b if b < a else a


@inlined(**INLINE_OPTIONS)
def _larger(a, b):
    """max(a, b)."""
    return b if b > a else a


@inlined(**INLINE_OPTIONS)
def _smallest(a, b, c):
    """min(a, b, c)."""
    return _smaller(_smaller(a, b), c)


@inlined(**INLINE_OPTIONS)
def _largest(a, b, c):
    """max(a, b, c)."""
    return _larger(_larger(a, b), c)


@inlined(**INLINE_OPTIONS)
def _project(x, y, w, tan_x, tan_y, width, height):
    """Eye point (x, y, w) to snapped raster coordinates (X, Y) in 1/SUBPIXEL pixels, and 1/w."""
    raster_x = (x / (w * tan_x) + 1.0) * 0.5 * width
    raster_y = (1.0 - y / (w * tan_y)) * 0.5 * height
    return (np.int64(np.floor(raster_x * SUBPIXEL + 0.5)), np.int64(np.floor(raster_y * SUBPIXEL + 0.5)),
            1.0 / w)


@inlined(**INLINE_OPTIONS)
def _outcode(x, y, w, near, guard_x, guard_y):
    """Bit p set where eye point (x, y, w) lies outside clip plane p (0: inside all five)."""
    code = 0
    for plane in range(5):
        if _plane_distance(plane, x, y, w, near, guard_x, guard_y) < 0.0:
            code |= 1 << plane
    return code


def _to_eye_space(positions: np.ndarray, view: np.ndarray) -> tuple[np.ndarray, float]:
    """Eye-space positions (V, 3) under the 4×4 ``view``, and the largest distance from the eye.

    Each coordinate is one sum in a fixed order (a matrix product's order may vary).
    """
    x, y, z = positions[:, 0], positions[:, 1], positions[:, 2]
    eye_positions = np.empty_like(positions)
    for r in range(3):
        eye_positions[:, r] = view[r, 0] * x + view[r, 1] * y + view[r, 2] * z + view[r, 3]
    squared = eye_positions[:, 0] ** 2 + eye_positions[:, 1] ** 2 + eye_positions[:, 2] ** 2
    return eye_positions, float(np.sqrt(squared.max()))


@njit(**KERNEL_OPTIONS)
def _project_vertices(worker, worker_count, eye_positions, view, vertices):
    """Per vertex of ``eye_positions`` (V, 3), one worker's share: fill ``vertices``
    (:class:`ProjectedVertices`) with its outcode and, when inside every plane, its snapped
    raster position and 1/w."""
    near, tan_x, tan_y, width, height = view
    outcode = vertices.outcode
    vertex_x = vertices.x
    vertex_y = vertices.y
    vertex_inverse_w = vertices.inverse_w
    guard_x, guard_y = GUARD_BAND * tan_x, GUARD_BAND * tan_y
    start, stop = share(worker, worker_count, eye_positions.shape[0])
    for i in range(start, stop):
        x, y, w = eye_positions[i, 0], eye_positions[i, 1], -eye_positions[i, 2]
        outcode[i] = _outcode(x, y, w, near, guard_x, guard_y)
        if outcode[i] == 0:
            vertex_x[i], vertex_y[i], vertex_inverse_w[i] = _project(x, y, w, tan_x, tan_y, width, height)
        else:
            vertex_x[i], vertex_y[i], vertex_inverse_w[i] = 0, 0, 0.0


@njit(**HELPER_OPTIONS)
def _clipped_fan(eye_positions, face, view):
    """A face (3,) crossing a clip plane: its clipped polygon projected, as (count, X, Y, 1/w)."""
    near, tan_x, tan_y, width, height = view
    polygon = np.empty((MAX_CLIPPED_VERTICES + 2, 3))
    scratch = np.empty((MAX_CLIPPED_VERTICES + 2, 3))
    for k in range(3):
        v = face[k]
        polygon[k, 0], polygon[k, 1], polygon[k, 2] = eye_positions[v, 0], eye_positions[v, 1], -eye_positions[v, 2]
    count = _clip_polygon(polygon, 3, scratch, near, GUARD_BAND * tan_x, GUARD_BAND * tan_y)
    projected_x = np.empty(MAX_CLIPPED_VERTICES + 2, np.int64)
    projected_y = np.empty(MAX_CLIPPED_VERTICES + 2, np.int64)
    inverse_w = np.empty(MAX_CLIPPED_VERTICES + 2)
    for k in range(count):
        projected_x[k], projected_y[k], inverse_w[k] = _project(
            polygon[k, 0], polygon[k, 1], polygon[k, 2], tan_x, tan_y, width, height)
    return count, projected_x, projected_y, inverse_w


CROSSES_A_PLANE = -1
"""What the first pass of :func:`_setup_triangles` counts for a face that crosses a clip plane."""


@njit(**KERNEL_OPTIONS)
def _setup_triangles(worker, worker_count, faces, vertices, counts_only, offsets, triangles, counts):
    """Project the faces of ``faces`` (F, 3) that lie wholly inside the clip planes, one
    worker's share (every worker_count-th face), their ``vertices`` already projected
    (:class:`ProjectedVertices`). With ``counts_only`` write the number of screen triangles
    per face into ``counts`` (F,) int64 (0 outside a plane, 1 inside, ``CROSSES_A_PLANE``
    for :func:`_setup_clipped`); else write them at ``offsets[f]`` into ``triangles``
    (:class:`ScreenTriangles`)."""
    outcode = vertices.outcode
    vertex_x = vertices.x
    vertex_y = vertices.y
    vertex_inverse_w = vertices.inverse_w
    tri_face = triangles.face
    tri_x = triangles.x
    tri_y = triangles.y
    tri_inverse_w = triangles.inverse_w
    for f in range(worker, faces.shape[0], worker_count):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        if outcode[a] & outcode[b] & outcode[c]:  # wholly outside one plane
            continue
        if outcode[a] | outcode[b] | outcode[c]:  # crossing a plane
            if counts_only:
                counts[f] = CROSSES_A_PLANE
            continue
        # Wholly inside: as projected.
        if counts_only:
            counts[f] = 1
            continue
        slot = offsets[f]
        tri_face[slot] = f
        for corner in range(3):
            v = faces[f, corner]
            tri_x[slot, corner], tri_y[slot, corner] = vertex_x[v], vertex_y[v]
            tri_inverse_w[slot, corner] = vertex_inverse_w[v]


@njit(**KERNEL_OPTIONS)
def _setup_clipped(worker, worker_count, eye_positions, faces, crossing, view, counts_only, offsets, triangles,
                   counts):
    """Clip and project the faces ``crossing`` (indices into ``faces``) that cross a clip
    plane, one worker's share: a fan (0, i, i + 1) of triangles that all keep their face.
    Counts and writes as :func:`_setup_triangles` (compiled only for scenes that need it)."""
    tri_face = triangles.face
    tri_x = triangles.x
    tri_y = triangles.y
    tri_inverse_w = triangles.inverse_w
    for n in range(worker, crossing.shape[0], worker_count):
        f = crossing[n]
        count, projected_x, projected_y, inverse_w = _clipped_fan(eye_positions, faces[f], view)
        if counts_only:
            counts[f] = _larger(count - 2, 0)
            continue
        for t in range(count - 2):
            slot = offsets[f] + t
            tri_face[slot] = f
            for corner in range(3):
                k = 0 if corner == 0 else t + corner
                tri_x[slot, corner], tri_y[slot, corner] = projected_x[k], projected_y[k]
                tri_inverse_w[slot, corner] = inverse_w[k]


def _screen_triangles_of(eye_positions, faces, vertices, view) -> ScreenTriangles:
    """Every face clipped and projected: one screen triangle per face inside the clip planes,
    a fan per face crossing one (in face order)."""
    face_count = len(faces)
    counts = np.zeros(face_count, np.int64)
    no_triangles = _screen_triangles(0)
    run_workers(_setup_triangles, face_count, faces, vertices, True, counts, no_triangles, counts)
    crossing = np.flatnonzero(counts == CROSSES_A_PLANE)
    if len(crossing):
        run_workers(_setup_clipped, len(crossing), eye_positions, faces, crossing, view, True, counts, no_triangles,
                    counts)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    triangles = _screen_triangles(int(offsets[-1]))
    run_workers(_setup_triangles, face_count, faces, vertices, False, offsets[:-1], triangles, counts)
    if len(crossing):
        run_workers(_setup_clipped, len(crossing), eye_positions, faces, crossing, view, False, offsets[:-1],
                    triangles, counts)
    return triangles


# --- binning and the z-buffer -------------------------------------------------------------

@njit(**KERNEL_OPTIONS)
def _bin_by_band(triangles, width, height, band_count):
    """The :class:`ScreenTriangles` per band of rows, as (band_start, items) of :class:`Bands`:
    items[band_start[b]:band_start[b+1]]."""
    tri_x, tri_y = triangles.x, triangles.y
    triangle_count = tri_x.shape[0]
    first_band = np.empty(triangle_count, np.int64)
    last_band = np.empty(triangle_count, np.int64)
    counts = np.zeros(band_count + 1, np.int64)
    for t in range(triangle_count):
        min_x = _smallest(tri_x[t, 0], tri_x[t, 1], tri_x[t, 2])
        max_x = _largest(tri_x[t, 0], tri_x[t, 1], tri_x[t, 2])
        min_y = _smallest(tri_y[t, 0], tri_y[t, 1], tri_y[t, 2])
        max_y = _largest(tri_y[t, 0], tri_y[t, 1], tri_y[t, 2])
        # Conservative in pixels (samples lie within their pixel); off-screen: no band.
        if max_x < 0 or min_x >= width * SUBPIXEL or max_y < 0 or min_y >= height * SUBPIXEL:
            first_band[t], last_band[t] = 0, -1
            continue
        row_lo = _larger(min_y // SUBPIXEL - 1, 0)
        row_hi = _smaller(max_y // SUBPIXEL + 1, height - 1)
        first_band[t], last_band[t] = row_lo // BAND_ROWS, row_hi // BAND_ROWS
        for b in range(first_band[t], last_band[t] + 1):
            counts[b + 1] += 1
    band_start = counts  # prefix sums, in place: band b's items start at band_start[b]
    for b in range(band_count):
        band_start[b + 1] += band_start[b]
    fill = band_start[:-1].copy()
    items = np.empty(band_start[-1], np.int64)
    for t in range(triangle_count):
        for b in range(first_band[t], last_band[t] + 1):
            items[fill[b]] = t
            fill[b] += 1
    return band_start, items


@njit(cache=True, inline="always")
def _ceil_div(a, b):
    return -((-a) // b)


@njit(**KERNEL_OPTIONS)
def _rasterize_bands(worker, worker_count, triangles, bands, samples, width, height, face_id):
    """The z-buffer, one worker's share (every worker_count-th band from ``worker``, so that
    the load evens out): for each sample offset s (``samples``, :class:`SampleOffsets` in
    1/SUBPIXEL pixels), face_id[s, y, x] (S, H, W) int32 = the nearest covering face of the
    :class:`ScreenTriangles` binned in ``bands``."""
    band_start, items = bands.start, bands.items
    sample_x, sample_y = samples.x, samples.y
    band_count = band_start.shape[0] - 1
    sample_count = sample_x.shape[0]
    inverse_depth = np.empty((BAND_ROWS, width))
    nearest = np.empty((BAND_ROWS, width), np.int32)
    for band in range(worker, band_count, worker_count):
        row_lo = band * BAND_ROWS
        row_hi = _smaller(row_lo + BAND_ROWS, height) - 1
        for s in range(sample_count):
            offset_x, offset_y = sample_x[s], sample_y[s]
            inverse_depth[:, :] = 0.0  # 1/w = 0: infinitely far
            nearest[:, :] = -1
            for n in range(band_start[band], band_start[band + 1]):
                _rasterize_triangle(items[n], triangles, offset_x, offset_y, row_lo, row_hi, width,
                                    inverse_depth, nearest)
            for y in range(row_lo, row_hi + 1):
                for x in range(width):
                    face_id[s, y, x] = nearest[y - row_lo, x]


@njit(cache=True, inline="always")
def _owns_edge(dx, dy):
    """Fill rule: which of an edge's two directions owns the samples exactly on it."""
    return dy < 0 or (dy == 0 and dx > 0)


@inlined(**INLINE_OPTIONS)
def _rasterize_triangle(t, triangles, offset_x, offset_y, row_lo, row_hi, width, inverse_depth, nearest):
    """Depth-test screen triangle ``t`` of ``triangles`` (:class:`ScreenTriangles`) into one
    band's buffers (rows row_lo..row_hi; ``inverse_depth`` and ``nearest`` are
    (BAND_ROWS, W)), for samples at (x·SUBPIXEL + offset_x, y·SUBPIXEL + offset_y)."""
    tri_x, tri_y, tri_inverse_w = triangles.x, triangles.y, triangles.inverse_w
    x0, y0, x1, y1, x2, y2 = tri_x[t, 0], tri_y[t, 0], tri_x[t, 1], tri_y[t, 1], tri_x[t, 2], tri_y[t, 2]
    w0, w1, w2 = tri_inverse_w[t, 0], tri_inverse_w[t, 1], tri_inverse_w[t, 2]
    # Twice the signed area; wind every triangle the same way (positive) on screen.
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if area == 0:
        return
    if area < 0:
        x1, y1, x2, y2, w1, w2 = x2, y2, x1, y1, w2, w1
        area = -area
    # Pixels whose sample can lie inside the bounding box.
    px_lo = _larger(_ceil_div(_smallest(x0, x1, x2) - offset_x, SUBPIXEL), 0)
    px_hi = _smaller((_largest(x0, x1, x2) - offset_x) // SUBPIXEL, width - 1)
    py_lo = _larger(_ceil_div(_smallest(y0, y1, y2) - offset_y, SUBPIXEL), row_lo)
    py_hi = _smaller((_largest(y0, y1, y2) - offset_y) // SUBPIXEL, row_hi)
    if px_lo > px_hi or py_lo > py_hi:
        return
    # Edge function of the edge opposite each vertex: E_i(P) = A_i P_x + B_i P_y + C_i, with
    # E_i = area at vertex i and 0 on the edge; +1 on owned edges makes "E >= 0" strict.
    A0, B0 = y1 - y2, x2 - x1
    A1, B1 = y2 - y0, x0 - x2
    A2, B2 = y0 - y1, x1 - x0
    bias0 = 0 if _owns_edge(x2 - x1, y2 - y1) else -1
    bias1 = 0 if _owns_edge(x0 - x2, y0 - y2) else -1
    bias2 = 0 if _owns_edge(x1 - x0, y1 - y0) else -1
    start_x = px_lo * SUBPIXEL + offset_x
    start_y = py_lo * SUBPIXEL + offset_y
    row_E0 = A0 * (start_x - x1) + B0 * (start_y - y1)
    row_E1 = A1 * (start_x - x2) + B1 * (start_y - y2)
    row_E2 = A2 * (start_x - x0) + B2 * (start_y - y0)
    step_x0, step_x1, step_x2 = A0 * SUBPIXEL, A1 * SUBPIXEL, A2 * SUBPIXEL
    step_y0, step_y1, step_y2 = B0 * SUBPIXEL, B1 * SUBPIXEL, B2 * SUBPIXEL
    # 1/w is affine in raster space: at the first sample, and its steps along x and y.
    inverse_area = 1.0 / area
    row_inverse_w = (row_E0 * w0 + row_E1 * w1 + row_E2 * w2) * inverse_area
    step_x_inverse_w = (step_x0 * w0 + step_x1 * w1 + step_x2 * w2) * inverse_area
    step_y_inverse_w = (step_y0 * w0 + step_y1 * w1 + step_y2 * w2) * inverse_area
    face = triangles.face[t]
    for py in range(py_lo, py_hi + 1):
        E0, E1, E2 = row_E0, row_E1, row_E2
        inverse_w = row_inverse_w
        row = py - row_lo
        for px in range(px_lo, px_hi + 1):
            # Branch-free: inside the three edges, and nearer.
            inside = (E0 + bias0 >= 0) & (E1 + bias1 >= 0) & (E2 + bias2 >= 0)
            nearer = inside & (inverse_w > inverse_depth[row, px])
            inverse_depth[row, px] = inverse_w if nearer else inverse_depth[row, px]
            nearest[row, px] = face if nearer else nearest[row, px]
            E0 += step_x0
            E1 += step_x1
            E2 += step_x2
            inverse_w += step_x_inverse_w
        row_E0 += step_y0
        row_E1 += step_y1
        row_E2 += step_y2
        row_inverse_w += step_y_inverse_w


# --- exact hits ----------------------------------------------------------------------------

@njit(cache=True, inline="always")
def moller_trumbore(o, d, a, b, c):
    """Ray o + t d against the plane of triangle (a, b, c), each a 3-tuple of floats:
    (t, u, v, ok).

    The hit is (1 − u − v) a + u b + v c (Embree's convention); ``ok`` is False only when
    the ray is parallel to the plane. u and v are not restricted to the triangle.
    """
    origin_x, origin_y, origin_z = o
    d_x, d_y, d_z = d
    a_x, a_y, a_z = a
    b_x, b_y, b_z = b
    c_x, c_y, c_z = c
    e1_x, e1_y, e1_z = b_x - a_x, b_y - a_y, b_z - a_z
    e2_x, e2_y, e2_z = c_x - a_x, c_y - a_y, c_z - a_z
    p_x, p_y, p_z = d_y * e2_z - d_z * e2_y, d_z * e2_x - d_x * e2_z, d_x * e2_y - d_y * e2_x
    determinant = e1_x * p_x + e1_y * p_y + e1_z * p_z
    if determinant == 0.0:
        return np.inf, 0.0, 0.0, False
    inverse = 1.0 / determinant
    s_x, s_y, s_z = origin_x - a_x, origin_y - a_y, origin_z - a_z
    u = (s_x * p_x + s_y * p_y + s_z * p_z) * inverse
    q_x, q_y, q_z = s_y * e1_z - s_z * e1_y, s_z * e1_x - s_x * e1_z, s_x * e1_y - s_y * e1_x
    v = (d_x * q_x + d_y * q_y + d_z * q_z) * inverse
    t = (e2_x * q_x + e2_y * q_y + e2_z * q_z) * inverse
    return t, u, v, True


@njit(fastmath=True, cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
def _exact_hits(worker, worker_count, face_id, positions, faces, rays, samples, hits):
    """Into ``hits`` (:class:`HitBuffers`), one worker's share (every worker_count-th row):
    t, u, v of each covered sample's ray (``rays``, :class:`RayBasis`, at the float
    ``samples``, :class:`SampleOffsets`) against its face ``face_id`` (S, H, W) of ``faces``
    (F, 3) over ``positions`` (V, 3)."""
    origin = rays.origin
    right = rays.right
    up = rays.up
    backward = rays.backward
    half_width = rays.half_width
    half_height = rays.half_height
    orthographic = rays.orthographic
    sample_x = samples.x
    sample_y = samples.y
    t_out = hits.t
    u_out = hits.u
    v_out = hits.v
    sample_count, height, width = face_id.shape
    inverse_width, inverse_height = 1.0 / width, 1.0 / height
    for row in range(worker, sample_count * height, worker_count):
        s, y = row // height, row % height
        ndc_y = (1.0 - (y + sample_y[s]) * inverse_height * 2.0) * half_height
        # The ray direction before normalising: ndc_x right + ndc_y up − backward (orthographic:
        # the ray's origin is eye + ndc_x right + ndc_y up, its direction −backward).
        base_x = ndc_y * up[0] - backward[0]
        base_y = ndc_y * up[1] - backward[1]
        base_z = ndc_y * up[2] - backward[2]
        for x in range(width):
            f = face_id[s, y, x]
            if f < 0:
                t_out[s, y, x], u_out[s, y, x], v_out[s, y, x] = np.inf, 0.0, 0.0
                continue
            ndc_x = ((x + sample_x[s]) * inverse_width * 2.0 - 1.0) * half_width
            d_x, d_y, d_z = ndc_x * right[0] + base_x, ndc_x * right[1] + base_y, ndc_x * right[2] + base_z
            o_x, o_y, o_z = origin[0], origin[1], origin[2]
            if orthographic:
                o_x, o_y, o_z = o_x + d_x + backward[0], o_y + d_y + backward[1], o_z + d_z + backward[2]
                d_x, d_y, d_z = -backward[0], -backward[1], -backward[2]
            inverse_length = 1.0 / np.sqrt(d_x * d_x + d_y * d_y + d_z * d_z)
            d_x, d_y, d_z = d_x * inverse_length, d_y * inverse_length, d_z * inverse_length
            a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
            t, u, v, ok = moller_trumbore((o_x, o_y, o_z), (d_x, d_y, d_z),
                                          (positions[a, 0], positions[a, 1], positions[a, 2]),
                                          (positions[b, 0], positions[b, 1], positions[b, 2]),
                                          (positions[c, 0], positions[c, 1], positions[c, 2]))
            if not ok:  # edge-on: nothing to see after all
                face_id[s, y, x] = -1
                t, u, v = np.inf, 0.0, 0.0
            t_out[s, y, x], u_out[s, y, x], v_out[s, y, x] = t, u, v


# --- entry point -------------------------------------------------------------------------

def readonly(value, dtype) -> np.ndarray:
    """A C-contiguous, read-only array of ``dtype`` (copied only when it must be): inputs
    reach the kernels read-only whatever the caller passed, so each kernel compiles (and
    caches) one signature."""
    view = np.ascontiguousarray(value, dtype).view()
    view.flags.writeable = False
    return view


def rasterize(positions, faces, camera, sample_offsets=((0.5, 0.5),)) -> np.ndarray:
    """The nearest face of every sample, by z-buffer rasterisation.

    Parameters
    ----------
    positions : (V, 3) float
        World-space vertex positions.
    faces : (F, 3) int
        Vertex indices per triangle (either winding: nothing is culled).
    camera : Camera
    sample_offsets : (S, 2) float
        Sub-pixel sample positions in [0, 1)², as for :meth:`Camera.ray_directions`.

    Returns
    -------
    (S, H, W) int32
        Face index per sample, −1 where no triangle covers it.
    """
    positions = readonly(positions, np.float64).reshape(-1, 3)
    faces = readonly(faces, np.int32).reshape(-1, 3)
    offsets = np.asarray(sample_offsets, np.float64).reshape(-1, 2)
    width, height = camera.width, camera.height
    if len(faces) == 0:
        return np.full((len(offsets), height, width), -1, np.int32)
    face_id = np.empty((len(offsets), height, width), np.int32)  # the bands write every sample
    eye_positions, farthest = _to_eye_space(positions, camera.view_matrix())
    near = NEAR_FRACTION * max(farthest, 1e-300)
    tan_x, tan_y = camera.half_extent
    if camera.orthographic:
        eye_positions, near = orthographic_as_perspective(eye_positions, farthest)
    view = View(float(near), float(tan_x), float(tan_y), int(width), int(height))
    vertex_count = len(positions)
    vertices = ProjectedVertices(np.empty(vertex_count, np.int64), np.empty(vertex_count, np.int64),
                                 np.empty(vertex_count, np.int64), np.empty(vertex_count))
    run_workers(_project_vertices, vertex_count, eye_positions, view, vertices)
    triangles = _screen_triangles_of(eye_positions, faces, vertices, view)
    band_count = (height + BAND_ROWS - 1) // BAND_ROWS
    bands = Bands(*_bin_by_band(triangles, width, height, band_count))
    samples = SampleOffsets(np.floor(offsets[:, 0] * SUBPIXEL + 0.5).astype(np.int64),
                            np.floor(offsets[:, 1] * SUBPIXEL + 0.5).astype(np.int64))
    run_workers(_rasterize_bands, band_count, triangles, bands, samples, width, height, face_id)
    return face_id


def orthographic_as_perspective(eye_positions: np.ndarray, farthest: float) -> tuple[np.ndarray, float]:
    """Eye-space positions of an orthographic view mapped for the perspective rasteriser, and its near plane.

    (x, y, w) ↦ (x w′, y w′, −w′) with w′ = 1/(D − w), D = 2·farthest + 1 > every w: a
    projective map, so triangles stay triangles; the projection x′/w′ = x is the
    orthographic one, and the depth 1/w′ = D − w is affine and keeps the order along w.
    The near plane w = 0 (the camera's plane) becomes w′ = 1/D.
    """
    D = 2.0 * farthest + 1.0
    w = -eye_positions[:, 2]
    w_prime = 1.0 / (D - w)
    mapped = np.empty_like(eye_positions)
    mapped[:, 0] = eye_positions[:, 0] * w_prime
    mapped[:, 1] = eye_positions[:, 1] * w_prime
    mapped[:, 2] = -w_prime
    return mapped, 1.0 / D


def _screen_triangles(count: int) -> ScreenTriangles:
    """Room for ``count`` screen triangles."""
    return ScreenTriangles(np.empty(count, np.int32), np.empty((count, 3), np.int64),
                           np.empty((count, 3), np.int64), np.empty((count, 3)))


def exact_hits(face_id, positions, faces, camera, sample_offsets=((0.5, 0.5),)):
    """:class:`HitBuffers` (t, u, v) float32 ``(S, H, W)`` of each sample's ray against its
    face (see :func:`moller_trumbore`).

    ``face_id`` is updated in place where a ray turns out parallel to its face (−1 then).
    Background samples get t = inf, u = v = 0.
    """
    positions = readonly(positions, np.float64).reshape(-1, 3)
    faces = readonly(faces, np.int32).reshape(-1, 3)
    offsets = np.asarray(sample_offsets, np.float64).reshape(-1, 2)
    right, up, backward = (readonly(axis, np.float64) for axis in camera.basis())
    hits = HitBuffers(*(np.empty(face_id.shape, np.float32) for _ in range(3)))
    half_width, half_height = camera.half_extent
    rays = RayBasis(readonly(camera.position, np.float64), right, up, backward, float(half_width),
                    float(half_height), bool(camera.orthographic))
    run_workers(_exact_hits, face_id.shape[0] * face_id.shape[1], face_id, positions, faces, rays,
                SampleOffsets(readonly(offsets[:, 0], np.float64), readonly(offsets[:, 1], np.float64)), hits)
    return hits
