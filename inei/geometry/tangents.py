"""Per-vertex tangent frames for normal maps, in the MikkTSpace convention.

A tangent is (T_x, T_y, T_z, w): T points along increasing u on the surface, orthogonal to
the vertex normal N, and the bitangent is B = w (N × T) with w = ±1 (the handedness of the
UV mapping). This is MikkTSpace's (and glTF's) convention: a normal map baked with
MikkTSpace tangents decodes as N' = normalize(x T + y B + z N).

Where a file gives no tangents they are computed as MikkTSpace starts (Lengyel's method):
each face's ∂p/∂u and ∂p/∂v from its UV derivatives, summed at its vertices weighted by
the face's area, then T orthogonalised against N (Gram-Schmidt) and w = sign((N × T) · ∂p/∂v).
MikkTSpace's further splitting of vertices at UV seams and its angle weights are not
reproduced, so frames agree with a baker's where the mesh is smooth in UV, which is where
normal maps look right at all.
"""
from __future__ import annotations

import numpy as np

FALLBACK_TANGENT = (1.0, 0.0, 0.0)  # for a vertex whose faces have no UV area


def face_uv_derivatives(positions, faces, uvs):
    """(F, 3) ∂p/∂u and ∂p/∂v of each face times twice its UV area (so degenerate UVs give 0)."""
    p0, p1, p2 = (positions[faces[:, k]] for k in range(3))
    t0, t1, t2 = (uvs[faces[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    du1, dv1 = (t1 - t0)[:, 0:1], (t1 - t0)[:, 1:2]
    du2, dv2 = (t2 - t0)[:, 0:1], (t2 - t0)[:, 1:2]
    # [e1 e2] = [∂p/∂u ∂p/∂v] [[du1 du2], [dv1 dv2]], solved with the determinant left out
    # (it only weights the faces), but its sign kept so that mirrored UVs point the right way.
    determinant = du1 * dv2 - du2 * dv1
    sign = np.where(determinant < 0, -1.0, 1.0)
    dp_du = (e1 * dv2 - e2 * dv1) * sign
    dp_dv = (e2 * du1 - e1 * du2) * sign
    return dp_du, dp_dv


def vertex_tangents(positions, faces, normals, uvs) -> np.ndarray:
    """(V, 4) float64 unit tangents with handedness w = ±1 (module docstring).

    Parameters
    ----------
    positions : (V, 3) float
    faces : (F, 3) int
    normals : (V, 3) float
        Unit vertex normals.
    uvs : (V, 2) float
    """
    positions = np.asarray(positions, np.float64)
    normals = np.asarray(normals, np.float64)
    uvs = np.asarray(uvs, np.float64)
    dp_du, dp_dv = face_uv_derivatives(positions, faces, uvs)
    tangent_sum = np.zeros_like(positions)
    bitangent_sum = np.zeros_like(positions)
    for k in range(3):
        np.add.at(tangent_sum, faces[:, k], dp_du)
        np.add.at(bitangent_sum, faces[:, k], dp_dv)
    # Gram-Schmidt: T = normalize(T − (N·T) N).
    tangent = tangent_sum - np.einsum("vc,vc->v", normals, tangent_sum)[:, None] * normals
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    missing = length[:, 0] <= 1e-30
    tangent = np.divide(tangent, length, out=np.zeros_like(tangent), where=~missing[:, None])
    if missing.any():  # any unit vector orthogonal to N will do
        fallback = np.cross(normals[missing], FALLBACK_TANGENT)
        small = np.linalg.norm(fallback, axis=1) < 1e-6
        fallback[small] = np.cross(normals[missing][small], (0.0, 1.0, 0.0))
        tangent[missing] = fallback / np.maximum(np.linalg.norm(fallback, axis=1, keepdims=True), 1e-30)
    handedness = np.where(np.einsum("vc,vc->v", np.cross(normals, tangent), bitangent_sum) < 0, -1.0, 1.0)
    return np.concatenate([tangent, handedness[:, None]], axis=1)
