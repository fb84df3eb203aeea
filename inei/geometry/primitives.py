"""Built-in shapes: UV sphere, plane, box and Newell's teapot, as triangle meshes.

Every primitive is y-up, centred as stated, with counter-clockwise faces seen from
outside (so ``face_normals`` point out) and unit vertex normals.
"""
from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Optional

import numpy as np

from ..budget import require
from ..errors import InputError
from ..limits import MAX_COORDINATE, MAX_SUBDIVISIONS
from .mesh import TriangleMesh

TEAPOT_PATCHES = Path(__file__).resolve().parents[1] / "data" / "teapot.bpt"
"""Newell's 32 bicubic Bézier patches (1991 funet copy; see ``inei/data/SOURCES.md``)."""

Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0],
                         [0.0, 0.0, 1.0],
                         [0.0, -1.0, 0.0]])
"""Rotation by -90° about x: (x, y, z) -> (x, z, -y); the teapot data is z-up."""

WELD_TOLERANCE = 1e-9
"""Patch corners closer than this fraction of the model's size are one vertex."""

WELD_CREASE_DEGREES = 30.0
"""Coincident patch corners whose analytic normals differ by more are not welded: where
the handle's end meets a body seam, the two surfaces only touch."""

POLE_NUDGE = 1e-3
"""Parameter step off a degenerate patch edge (a pole) to find a normal there."""

MESH_BYTES_PER_VERTEX = 256
"""Estimated bytes a built vertex takes: float64 position, normal and UV with the temporaries
of building, transforming and merging it."""
MESH_BYTES_PER_FACE = 128
"""Estimated bytes a built triangle takes (its indices and the temporaries around them)."""


def _length(value, name: str) -> float:
    """A finite length in (0, MAX_COORDINATE]."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(None, name, f"must be a number, got {value!r}") from None
    if not (math.isfinite(number) and 0 < number <= MAX_COORDINATE):
        raise InputError(None, name, f"must lie in (0, {MAX_COORDINATE:g}], got {value!r}")
    return number


def _components(size, count: int) -> list[float]:
    """A size as ``count`` numbers (a scalar is repeated)."""
    try:
        return [float(s) for s in np.broadcast_to(np.asarray(size, float), (count,))]
    except (TypeError, ValueError):
        raise InputError(None, "size", f"must be 1 or {count} lengths, got {size!r}") from None


def _count(value, name: str, minimum: int) -> int:
    """An integer in [minimum, MAX_SUBDIVISIONS] (not a bool, not a float)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not minimum <= value <= MAX_SUBDIVISIONS:
        raise InputError(None, name, f"must be an integer in [{minimum}, {MAX_SUBDIVISIONS}], got {value!r}")
    return int(value)


def require_mesh_memory(vertices: int, faces: int, what: str, field: str) -> None:
    """Refuse a mesh of ``vertices`` and ``faces`` before building it if it would pass the memory budget."""
    require(vertices * MESH_BYTES_PER_VERTEX + faces * MESH_BYTES_PER_FACE,
            f"{what} of {vertices} vertices and {faces} triangles", None, field)


# --------------------------------------------------------------------------------------
# sphere, plane, box


def sphere(radius: float = 1.0, segments: int = 64, rings: int = 32) -> TriangleMesh:
    """A UV sphere centred at the origin, poles on the y axis.

    Parameters
    ----------
    radius : float
        Sphere radius (> 0).
    segments : int
        Divisions around the y axis (longitude), >= 3.
    rings : int
        Divisions from pole to pole (latitude bands), >= 2.

    Returns
    -------
    TriangleMesh
        ``2 + segments (rings - 1)`` vertices, each on the sphere, with the exact normal
        position / radius; ``2 segments (rings - 1)`` triangles; closed (every edge is
        shared by two faces). No UVs (the seam is shared so the mesh stays closed).
    """
    radius = _length(radius, "radius")
    segments, rings = _count(segments, "segments", 3), _count(rings, "rings", 2)
    require_mesh_memory(2 + segments * (rings - 1), 2 * segments * (rings - 1), "a sphere", "rings")
    theta = np.pi * np.arange(1, rings) / rings  # polar angle of each inner ring
    phi = 2 * np.pi * np.arange(segments) / segments
    sin_theta = np.sin(theta)[:, None]
    ring_normals = np.stack([sin_theta * np.sin(phi), np.cos(theta)[:, None] + 0 * phi,
                             sin_theta * np.cos(phi)], axis=-1).reshape(-1, 3)
    normals = np.concatenate([[[0.0, 1.0, 0.0]], ring_normals, [[0.0, -1.0, 0.0]]])

    def ring_vertex(ring, segment):  # vertex index of ring ``ring`` (0 = first below the north pole)
        return 1 + ring * segments + segment % segments

    south = 1 + (rings - 1) * segments
    j = np.arange(segments)
    faces = [np.stack([np.zeros(segments, int), ring_vertex(0, j), ring_vertex(0, j + 1)], axis=1)]
    for ring in range(rings - 2):
        a, b = ring_vertex(ring, j), ring_vertex(ring, j + 1)
        c, d = ring_vertex(ring + 1, j), ring_vertex(ring + 1, j + 1)
        faces.append(np.stack([a, c, d], axis=1))
        faces.append(np.stack([a, d, b], axis=1))
    last = rings - 2
    faces.append(np.stack([np.full(segments, south), ring_vertex(last, j + 1), ring_vertex(last, j)], axis=1))
    return TriangleMesh(radius * normals, np.concatenate(faces), normals, name="sphere")


def sphere_with_triangles(triangles: int, radius: float = 1.0) -> TriangleMesh:
    """A UV sphere with about ``triangles`` triangles and square-ish cells.

    Takes ``segments = 2 rings`` (equal angular steps in both directions), so the count is
    ``4 rings (rings - 1)``, and picks the ``rings`` that comes closest.
    """
    if isinstance(triangles, bool) or not isinstance(triangles, (int, np.integer)) or triangles < 1:
        raise InputError(None, "triangles", f"must be an integer >= 1, got {triangles!r}")
    rings = max(2, round((1 + math.sqrt(1 + triangles)) / 2))
    return sphere(radius, segments=2 * rings, rings=rings)


def plane(size=(2.0, 2.0), subdivisions: int = 1) -> TriangleMesh:
    """A square grid in the xz plane centred at the origin, facing +y.

    Parameters
    ----------
    size : (float, float)
        Extent along x and z.
    subdivisions : int
        Cells along each side (>= 1): ``(n + 1)²`` vertices, ``2 n²`` triangles.

    Returns
    -------
    TriangleMesh
        Normals +y; UVs with u along +x and v along -z, both in [0, 1].
    """
    size_x, size_z = (_length(s, "size") for s in _components(size, 2))
    n = _count(subdivisions, "subdivisions", 1)
    require_mesh_memory((n + 1) ** 2, 2 * n * n, "a plane", "subdivisions")
    steps = np.linspace(0.0, 1.0, n + 1)
    u, w = np.meshgrid(steps, steps, indexing="xy")  # u across x, w across z (row = z step)
    positions = np.stack([(u - 0.5) * size_x, np.zeros_like(u), (w - 0.5) * size_z], axis=-1).reshape(-1, 3)
    uvs = np.stack([u, 1.0 - w], axis=-1).reshape(-1, 2)
    index = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()  # z row k, x columns i and i+1
    c, d = index[1:, :-1].ravel(), index[1:, 1:].ravel()  # z row k+1
    faces = np.concatenate([np.stack([a, c, d], axis=1), np.stack([a, d, b], axis=1)])
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    return TriangleMesh(positions, faces, normals, uvs, name="plane")


def box(size=(1.0, 1.0, 1.0)) -> TriangleMesh:
    """An axis-aligned box centred at the origin with flat faces.

    Parameters
    ----------
    size : float or (float, float, float)
        Extent along x, y and z.

    Returns
    -------
    TriangleMesh
        24 vertices (4 per face, each with the face's normal and UVs (0,0)-(1,1)) and
        12 triangles.
    """
    half = 0.5 * np.array([_length(s, "size") for s in _components(size, 3)])
    positions, normals, uvs, faces = [], [], [], []
    corner_uvs = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for axis in range(3):
        for sign in (1.0, -1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            tangent = np.zeros(3)
            tangent[(axis + 1) % 3] = 1.0
            bitangent = np.cross(normal, tangent)  # (tangent, bitangent, normal) is right-handed
            centre = normal * half
            corners = [centre + (s * tangent + t * bitangent) * half for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            start = len(positions)
            positions.extend(corners)
            normals.extend([normal] * 4)
            uvs.extend(corner_uvs)
            faces.extend([[start, start + 1, start + 2], [start, start + 2, start + 3]])
    return TriangleMesh(np.array(positions), np.array(faces), np.array(normals), np.array(uvs), name="box")


# --------------------------------------------------------------------------------------
# Bézier patches and the teapot


def read_bezier_patches(path: str | PathLike = TEAPOT_PATCHES) -> np.ndarray:
    """Read Newell's patch format into control points.

    The format: the patch count; per patch one line of 16 comma-separated 1-based
    control-point indices (4 rows of 4); the point count; one ``x,y,z`` line per point.

    Returns
    -------
    (P, 4, 4, 3) float64
        Control points ``[patch, row (u), column (v)]``.
    """
    path = Path(path)
    try:
        lines = [line.strip() for line in path.read_text().splitlines() if line.strip()]
    except OSError as error:
        raise InputError(path, "patches", f"cannot read: {error.strerror}") from None
    try:
        count = int(lines[0])
        indices = np.array([[int(i) for i in line.split(",")] for line in lines[1:1 + count]])
        point_count = int(lines[1 + count])
        points = np.array([[float(c) for c in line.split(",")] for line in lines[2 + count:2 + count + point_count]])
    except (ValueError, IndexError) as error:
        raise InputError(path, "patches", f"not Newell's patch format ({error})") from None
    if indices.shape != (count, 16) or points.shape != (point_count, 3):
        raise InputError(path, "patches", "expected 16 indices per patch and 3 coordinates per point")
    if indices.min() < 1 or indices.max() > point_count:
        raise InputError(path, "patches", f"control-point index out of range 1..{point_count}")
    return points[indices - 1].reshape(count, 4, 4, 3)


def bernstein(t: np.ndarray) -> np.ndarray:
    """Cubic Bernstein polynomials B_i(t) = C(3, i) tⁱ (1 - t)³⁻ⁱ: (n,) -> (n, 4)."""
    s = 1.0 - t
    return np.stack([s ** 3, 3 * t * s ** 2, 3 * t ** 2 * s, t ** 3], axis=-1)


def bernstein_derivative(t: np.ndarray) -> np.ndarray:
    """dB_i/dt of :func:`bernstein`: (n,) -> (n, 4)."""
    s = 1.0 - t
    return np.stack([-3 * s ** 2, 3 * s ** 2 - 6 * t * s, 6 * t * s - 3 * t ** 2, 3 * t ** 2], axis=-1)


def bezier_surface(control: np.ndarray, u: np.ndarray, v: np.ndarray):
    """Points and partial derivatives of bicubic patches on a parameter grid.

    P(u, v) = Σ_i Σ_j B_i(u) B_j(v) C_ij, and its partials ∂P/∂u, ∂P/∂v.

    Parameters
    ----------
    control : (P, 4, 4, 3) float
    u, v : (n,) float
        Parameters in [0, 1].

    Returns
    -------
    points, d_du, d_dv : (P, n_u, n_v, 3) float
    """
    B_u, B_v = bernstein(u), bernstein(v)
    dB_u, dB_v = bernstein_derivative(u), bernstein_derivative(v)
    points = np.einsum("ai,pijk,bj->pabk", B_u, control, B_v)
    d_du = np.einsum("ai,pijk,bj->pabk", dB_u, control, B_v)
    d_dv = np.einsum("ai,pijk,bj->pabk", B_u, control, dB_v)
    return points, d_du, d_dv


def _patch_normals(control: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit normals ∂P/∂v × ∂P/∂u (outward for Newell's data), with poles handled.

    Where a patch edge collapses to a point (the lid's knob, the bottom's centre) one
    partial vanishes and the cross product is zero; there the normal is taken a step
    ``POLE_NUDGE`` into the patch. Averaging those around the pole (when seams are
    welded) gives the axis direction.
    """
    points, d_du, d_dv = bezier_surface(control, u, v)
    normal = np.cross(d_dv, d_du)
    length = np.linalg.norm(normal, axis=-1)
    scale = np.linalg.norm(d_du, axis=-1) * np.linalg.norm(d_dv, axis=-1) + np.linalg.norm(d_du, axis=-1) ** 2
    degenerate = length <= 1e-9 * np.maximum(scale, 1e-300)
    if degenerate.any():
        patch, a, b = np.nonzero(degenerate)
        u_in = np.where(u[a] < 0.5, u[a] + POLE_NUDGE, u[a] - POLE_NUDGE)
        v_in = np.where(v[b] < 0.5, v[b] + POLE_NUDGE, v[b] - POLE_NUDGE)
        for k in range(len(patch)):
            _, du, dv = bezier_surface(control[patch[k]][None], u_in[k:k + 1], v_in[k:k + 1])
            normal[patch[k], a[k], b[k]] = np.cross(dv, du)[0, 0, 0]
        length = np.linalg.norm(normal, axis=-1)
    return normal / length[..., None]


def _weld(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Label points so that points closer than about ``tolerance`` share a label.

    Rounds on two grids offset by half a cell and joins the classes of both, so two
    nearly equal points on either side of one grid's cell boundary still meet.

    Returns
    -------
    (N,) int64
        Labels 0..K-1, numbered in order of first appearance.
    """
    cells = points / tolerance
    _, first = np.unique(np.round(cells).astype(np.int64), axis=0, return_inverse=True)
    _, second = np.unique(np.round(cells + 0.5).astype(np.int64), axis=0, return_inverse=True)
    first, second = first.reshape(-1), second.reshape(-1)
    label = np.arange(len(points))
    while True:  # propagate the smallest index through both groupings
        previous = label
        for groups in (first, second):
            smallest = np.full(groups.max() + 1, len(points))
            np.minimum.at(smallest, groups, label)
            label = smallest[groups]
        if np.array_equal(label, previous):
            break
    _, compact = np.unique(label, return_inverse=True)
    return compact.reshape(-1)


def _weld_smooth(points: np.ndarray, normals: np.ndarray, tolerance: float, min_cos: float) -> np.ndarray:
    """:func:`_weld`, but a point joins a class only if its normal is within the crease
    angle of the normal of the class's first point; the others are welded among
    themselves in turn."""
    label = np.zeros(len(points), np.int64)
    pending = np.arange(len(points))
    next_label = 0
    while len(pending):
        local = _weld(points[pending], tolerance)
        first = np.full(local.max() + 1, len(pending))
        np.minimum.at(first, local, np.arange(len(pending)))
        reference = normals[pending[first[local]]]
        joins = np.einsum("ij,ij->i", normals[pending], reference) >= min_cos
        label[pending[joins]] = next_label + local[joins]
        next_label += local.max() + 1
        pending = pending[~joins]
    _, compact = np.unique(label, return_inverse=True)
    return compact.reshape(-1)


def tessellate_bezier(control: np.ndarray, subdivisions: int = 8, name: str = "bezier") -> TriangleMesh:
    """Triangulate bicubic Bézier patches on a uniform grid and weld their seams.

    Parameters
    ----------
    control : (P, 4, 4, 3) float
        Control points (rows follow u, columns v); faces are wound so that
        ∂P/∂v × ∂P/∂u is the front.
    subdivisions : int
        Grid cells per patch side: each patch gives ``2 n²`` triangles before the
        zero-area ones at poles are dropped.

    Returns
    -------
    TriangleMesh
        Seam vertices are shared (so smooth normals are continuous); a vertex normal is
        the normalised mean of the analytic normals of the patch corners welded into it.
    """
    n = _count(subdivisions, "subdivisions", 1)
    # Before welding: (n + 1)² points per patch, twice over for the welding's temporaries
    require_mesh_memory(2 * len(control) * (n + 1) ** 2, 2 * len(control) * n * n, f"a {name}", "subdivisions")
    t = np.linspace(0.0, 1.0, n + 1)
    points, _, _ = bezier_surface(control, t, t)
    normals = _patch_normals(control, t, t)
    points, normals = points.reshape(-1, 3), normals.reshape(-1, 3)

    size = np.ptp(points, axis=0).max()
    vertex = _weld_smooth(points, normals, WELD_TOLERANCE * size, math.cos(math.radians(WELD_CREASE_DEGREES)))
    count = vertex.max() + 1
    positions = np.zeros((count, 3))
    positions[vertex] = points  # any representative will do: welded points agree to the tolerance
    summed = np.zeros((count, 3))
    np.add.at(summed, vertex, normals)
    vertex_normals = summed / np.linalg.norm(summed, axis=1, keepdims=True)

    grid = np.arange(len(control) * (n + 1) ** 2).reshape(len(control), n + 1, n + 1)
    a, b = grid[:, :-1, :-1].ravel(), grid[:, :-1, 1:].ravel()  # (u_i, v_j), (u_i, v_j+1)
    c, d = grid[:, 1:, :-1].ravel(), grid[:, 1:, 1:].ravel()  # (u_i+1, v_j), (u_i+1, v_j+1)
    # counter-clockwise about ∂P/∂v × ∂P/∂u: u_i,v_j -> u_i,v_j+1 -> u_i+1,v_j+1 -> u_i+1,v_j
    faces = vertex[np.concatenate([np.stack([a, b, d], axis=1), np.stack([a, d, c], axis=1)])]
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    return TriangleMesh(positions, faces[distinct], vertex_normals, name=name)


def teapot(subdivisions: int = 8, patches: Optional[str | PathLike] = None) -> TriangleMesh:
    """Newell's teapot from his original 32 bicubic Bézier patches.

    Parameters
    ----------
    subdivisions : int
        Grid cells per patch side (the triangle count is about ``64 n²``).
    patches : path-like, optional
        Another file in Newell's format (e.g. the teacup or teaspoon); the packaged
        teapot by default.

    Returns
    -------
    TriangleMesh
        In Newell's units, rotated from his z-up data to y-up (``Z_UP_TO_Y_UP``): it
        stands on y = 0, is 3.15 tall and its spout points to +x. The surface is open
        where Newell's is: at the spout's mouth, at the rim's inner edge and the lid's
        outer edge (the lid rests loosely in the opening), and where the handle and spout
        meet the body (they pass through it). The bottom is closed.
    """
    control = read_bezier_patches(TEAPOT_PATCHES if patches is None else patches)
    mesh = tessellate_bezier(control @ Z_UP_TO_Y_UP.T, subdivisions, name="teapot")
    return mesh
