"""All of a scene's objects as one indexed triangle soup with a global material table."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Optional

import numpy as np

from ..errors import InputError
from .mesh import face_normals, index_problem
from .tangents import vertex_tangents


@dataclass
class MergedGeometry:
    """Every object's world-space triangles in one set of arrays.

    Attributes
    ----------
    positions : (V, 3) float64
    normals : (V, 3) float64
        Unit shading normals per vertex (flat objects carry their face normals).
    faces : (F, 3) int32
    face_materials : (F,) int32
        Index into ``materials``.
    face_objects : (F,) int32
        Index of the object each face came from.
    materials : list
        The meshes' materials, each once (by identity); empty when there are no objects.
    uvs : (V, 2) float64 or None
        Texture coordinates; 0 for the vertices of objects without them; ``None`` when no
        object has any.
    given_tangents : (V, 4) float64 or None
        Tangents the files gave (:mod:`.tangents`), w = 0 where they gave none; ``None``
        when none did.
    """

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    face_materials: np.ndarray
    face_objects: np.ndarray
    materials: list
    uvs: Optional[np.ndarray] = None
    given_tangents: Optional[np.ndarray] = None

    @property
    def triangle_count(self) -> int:
        return len(self.faces)

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(F, 3) unit geometric normals (counter-clockwise winding); zero for degenerate faces."""
        return face_normals(self.positions, self.faces)

    @cached_property
    def tangents(self) -> np.ndarray:
        """(V, 4) tangents with handedness: the files' where given, else from the UVs (:mod:`.tangents`)."""
        uvs = self.uvs if self.uvs is not None else np.zeros((len(self.positions), 2))
        tangents = vertex_tangents(self.positions, self.faces, self.normals, uvs)
        if self.given_tangents is not None:
            given = self.given_tangents[:, 3] != 0
            tangents[given] = self.given_tangents[given]
        return tangents


def merge_objects(objects) -> MergedGeometry:
    """Concatenate the meshes of ``objects`` (each with ``.mesh``), sharing equal materials."""
    positions, normals, faces, face_materials, face_objects, uvs, tangents = [], [], [], [], [], [], []
    materials: list = []
    material_index: dict[int, int] = {}
    vertex_offset = 0
    for object_index, scene_object in enumerate(objects):
        mesh = scene_object.mesh
        problem = index_problem(mesh, len(mesh.materials))   # the kernels index without bounds checks
        if problem:
            raise InputError(None, f"objects[{object_index}]", problem)
        local_to_global = []
        for material in mesh.materials:
            key = id(material)
            if key not in material_index:
                material_index[key] = len(materials)
                materials.append(material)
            local_to_global.append(material_index[key])
        positions.append(mesh.positions)
        normals.append(mesh.vertex_normals())
        faces.append(mesh.faces + vertex_offset)
        face_materials.append(np.asarray(local_to_global, dtype=np.int32)[mesh.face_materials])
        face_objects.append(np.full(len(mesh.faces), object_index, dtype=np.int32))
        uvs.append(mesh.uvs)
        tangents.append(mesh.tangents)
        vertex_offset += len(mesh.positions)
    if not objects:
        empty3 = np.zeros((0, 3))
        return MergedGeometry(empty3, empty3, np.zeros((0, 3), np.int32), np.zeros(0, np.int32),
                              np.zeros(0, np.int32), [])
    return MergedGeometry(
        positions=np.concatenate(positions), normals=np.concatenate(normals),
        faces=np.concatenate(faces).astype(np.int32),
        face_materials=np.concatenate(face_materials), face_objects=np.concatenate(face_objects),
        materials=materials, uvs=_concatenated(uvs, positions, 2), given_tangents=_concatenated(tangents, positions, 4))


def _concatenated(parts, positions, width):
    """Per-vertex arrays of the objects that have them, zeros for the others; ``None`` if none has."""
    if all(part is None for part in parts):
        return None
    return np.concatenate([np.zeros((len(p), width)) if part is None else np.asarray(part, np.float64).reshape(-1, width)
                           for part, p in zip(parts, positions)])
