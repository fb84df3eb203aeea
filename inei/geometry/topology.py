"""Mesh topology checks: is a triangle mesh closed (watertight)?

A random walk inside a medium needs a boundary it cannot slip through: every edge must be
shared by exactly two faces. Vertices are compared by position (welded at a tolerance
relative to the mesh size), so that meshes whose vertices were split for flat shading,
texture seams or per-face normals still count as closed.
"""
from __future__ import annotations

import numpy as np

WELD_TOLERANCE = 1e-7   # relative to the bounding-box diagonal


def welded_faces(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``faces`` with indices of positions merged when they agree within :data:`WELD_TOLERANCE`."""
    positions = np.asarray(positions, dtype=np.float64)
    if len(positions) == 0:
        return np.asarray(faces)
    diagonal = float(np.linalg.norm(positions.max(0) - positions.min(0))) or 1.0
    keys = np.round((positions - positions.min(0)) / (diagonal * WELD_TOLERANCE)).astype(np.int64)
    _, index = np.unique(keys, axis=0, return_inverse=True)
    return index.reshape(-1)[np.asarray(faces)]


def open_edge_count(positions: np.ndarray, faces: np.ndarray) -> int:
    """Number of (undirected) edges not shared by exactly two faces (0: the mesh is closed)."""
    faces = welded_faces(positions, faces)
    if len(faces) == 0:
        return 0
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.sort(edges, axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]          # collapsed by welding
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int(np.count_nonzero(counts != 2))


def is_closed(positions: np.ndarray, faces: np.ndarray) -> bool:
    """Whether every edge of the mesh is shared by exactly two faces."""
    return open_edge_count(positions, faces) == 0


def subsurface_problem(mesh) -> str | None:
    """Why ``mesh`` cannot hold its subsurface materials (``None`` when it can).

    The faces of each subsurface material must form a closed surface.
    """
    for index, material in enumerate(mesh.materials):
        if getattr(material, "subsurface", None) is None:
            continue
        faces = mesh.faces[mesh.face_materials == index]
        if len(faces) == 0:
            continue
        open_edges = open_edge_count(mesh.positions, faces)
        if open_edges:
            name = f" {material.name!r}" if material.name else ""
            return (f"the subsurface material{name} needs a closed mesh, but {open_edges} edges "
                    f"are not shared by exactly two faces")
    return None
