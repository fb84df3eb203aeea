"""An emissive mesh: a material's emission L_emi (MTL ``Ke``) on the front faces of its triangles.

Front faces are those wound counter-clockwise. A point is sampled by choosing a triangle
in proportion to its area (the mesh's run of ``mesh_cdf``), then a uniform point on it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..inlined import inlined
from ..sampling import rescale_in_step, search_cdf, square_to_triangle
from ..vecmath import FASTMATH, dot, row3, sub
from .area import area_sample
from .kinds import MESH


@dataclass(frozen=True)
class MeshEmitter:
    """The emissive triangles of one (object, material) pair.

    Attributes
    ----------
    triangles : (K,) int
        Rows of the scene's triangle arrays.
    areas : (K,) float
        Their areas.
    radiance : RGB
        L_emi, W/(m² sr).
    """

    triangles: np.ndarray
    areas: np.ndarray
    radiance: tuple

    @property
    def area(self) -> float:
        return float(np.sum(self.areas))


def pack(light: MeshEmitter, rows, e: int) -> None:
    areas = np.asarray(light.areas, float)
    total = float(areas.sum())
    cdf = np.cumsum(areas) / total
    cdf[-1] = 1.0
    rows.kind[e] = MESH
    rows.first_triangle[e] = sum(len(triangles) for triangles, _ in rows.mesh_runs)
    rows.triangle_count[e] = len(areas)
    rows.area[e] = total
    rows.radiance[e] = np.broadcast_to(np.asarray(light.radiance, float), (3,))
    rows.mesh_runs.append((np.asarray(light.triangles, np.int64), cdf))


@inlined(fastmath=FASTMATH)
def pdf(lights, e, ref, x, d, n_light):
    """Solid-angle density of :func:`sample` at ``x`` (normal ``n_light``): d² / (A_total |cos θ_l|)."""
    to_x = sub(x, ref)
    cos_light = abs(dot(d, n_light))
    if cos_light == 0.0:
        return 0.0
    return dot(to_x, to_x) / (cos_light * lights.area[e])


@inlined(fastmath=FASTMATH)
def sample(lights, triangles, triangle_normals, e, ref, u1, u2):
    """(ω_i, distance, L, pdf): a triangle ∝ area, then a uniform point on it.

    ``triangles`` and ``triangle_normals`` are the scene's (T, 3, 3) v0/e1/e2 and (T, 3)
    unit geometric normals.
    """
    first, count = lights.first_triangle[e], lights.triangle_count[e]
    k = search_cdf(lights.mesh_cdf, first, count, u1)
    u1 = rescale_in_step(u1, lights.mesh_cdf, k, first)
    tri = lights.mesh_triangle[k]
    b1, b2 = square_to_triangle(u1, u2)
    y = (triangles[tri, 0, 0] + b1 * triangles[tri, 1, 0] + b2 * triangles[tri, 2, 0],
         triangles[tri, 0, 1] + b1 * triangles[tri, 1, 1] + b2 * triangles[tri, 2, 1],
         triangles[tri, 0, 2] + b1 * triangles[tri, 1, 2] + b2 * triangles[tri, 2, 2])
    n_light = (float(triangle_normals[tri, 0]), float(triangle_normals[tri, 1]), float(triangle_normals[tri, 2]))
    return area_sample(y, n_light, ref, False, row3(lights.radiance, e), lights.area[e])
