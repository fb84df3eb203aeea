"""Triangle meshes: the one geometry type every loader and primitive produces."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..errors import InputError


def _frozen(array: np.ndarray) -> np.ndarray:
    """A read-only view: the compiled kernels index with these arrays, so they may not change under them."""
    view = array.view()
    view.setflags(write=False)
    return view


def index_problem(mesh: "TriangleMesh", material_count: int) -> str | None:
    """What makes ``mesh`` unsafe to hand to a kernel (an index out of range, a wrong shape), or None.

    Checked where meshes enter the renderers (:func:`inei.geometry.merge.merge_objects`):
    a kernel reads ``positions[faces]`` and ``materials[face_materials]`` without bounds checks.
    """
    vertex_count = len(mesh.positions)
    faces, face_materials = np.asarray(mesh.faces), np.asarray(mesh.face_materials)
    if faces.ndim != 2 or faces.shape[1] != 3:
        return f"faces must be an (F, 3) array, got shape {faces.shape}"
    if len(faces) and (faces.min() < 0 or faces.max() >= vertex_count):
        return f"face indices must lie in [0, {vertex_count}), got [{faces.min()}, {faces.max()}]"
    if face_materials.shape != (len(faces),):
        return f"face_materials must have one entry per face, got shape {face_materials.shape}"
    if len(faces) and (face_materials.min() < 0 or face_materials.max() >= max(material_count, 1)):
        return f"face material indices must lie in [0, {max(material_count, 1)})"
    for name in ("normals", "uvs", "tangents"):
        values = getattr(mesh, name)
        if values is not None and len(values) != vertex_count:
            return f"{name} must have one row per vertex ({vertex_count}), got {len(values)}"
    return None


def face_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) unit geometric normals of counter-clockwise ``faces``; zero for degenerate faces."""
    a, b, c = (positions[faces[:, k]] for k in range(3))
    cross = np.cross(b - a, c - a)
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    return np.divide(cross, length, out=np.zeros_like(cross), where=length > 0)


@dataclass
class TriangleMesh:
    """An indexed triangle mesh.

    Attributes
    ----------
    positions : (V, 3) float64
        Vertex positions.
    faces : (F, 3) int32
        Counter-clockwise vertex indices (front face by the right-hand rule).
    normals : (V, 3) float64 or None
        Unit vertex normals for smooth shading; ``None`` computes them from the faces.
    uvs : (V, 2) float64 or None
        Texture coordinates.
    face_materials : (F,) int32
        Index into ``materials`` per face.
    materials : list of Material
        Materials the faces refer to. Empty for a bare shape (a primitive): a scene
        object without materials is given the default ``Material()``.
    name : str
        Name for messages.
    tangents : (V, 4) float64 or None
        Tangents with handedness, (T, w) with bitangent w (N × T) (MikkTSpace's convention,
        :mod:`.tangents`), where the file gives them; ``None`` computes them from the UVs.

    The arrays are read-only views (a new mesh is made to change them), and face indices
    are checked against the vertex count: the renderers' compiled kernels index with them.
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: Optional[np.ndarray] = None
    uvs: Optional[np.ndarray] = None
    face_materials: Optional[np.ndarray] = None
    materials: list = field(default_factory=list)
    name: str = "mesh"
    tangents: Optional[np.ndarray] = None

    def __post_init__(self):
        self.positions = _frozen(np.ascontiguousarray(self.positions, dtype=np.float64).reshape(-1, 3))
        faces = np.asarray(self.faces)
        if faces.size and not (faces.min() >= 0 and faces.max() < len(self.positions)):  # before int32 can wrap
            raise InputError(None, "faces", f"vertex indices must lie in [0, {len(self.positions)})")
        self.faces = _frozen(np.ascontiguousarray(faces, dtype=np.int32).reshape(-1, 3))
        if self.face_materials is None:
            self.face_materials = np.zeros(len(self.faces), dtype=np.int32)
        self.face_materials = _frozen(np.ascontiguousarray(self.face_materials, dtype=np.int32))
        if self.normals is not None:
            self.normals = _frozen(np.ascontiguousarray(self.normals, dtype=np.float64).reshape(-1, 3))
        if self.uvs is not None:
            self.uvs = _frozen(np.ascontiguousarray(self.uvs, dtype=np.float64))
        if self.tangents is not None:
            self.tangents = _frozen(np.ascontiguousarray(self.tangents, dtype=np.float64).reshape(-1, 4))

    @property
    def face_normals(self) -> np.ndarray:
        """(F, 3) unit geometric normals; zero for degenerate faces."""
        return face_normals(self.positions, self.faces)

    @property
    def face_areas(self) -> np.ndarray:
        """(F,) triangle areas."""
        a, b, c = (self.positions[self.faces[:, k]] for k in range(3))
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)

    def vertex_normals(self) -> np.ndarray:
        """(V, 3) unit vertex normals: ``normals`` if given, else area-weighted face normals."""
        if self.normals is not None:
            return self.normals
        a, b, c = (self.positions[self.faces[:, k]] for k in range(3))
        weighted = np.cross(b - a, c - a)  # length = 2 × area
        summed = np.zeros_like(self.positions)
        for k in range(3):
            np.add.at(summed, self.faces[:, k], weighted)
        length = np.linalg.norm(summed, axis=1, keepdims=True)
        return np.divide(summed, length, out=np.zeros_like(summed), where=length > 0)

    def transformed(self, matrix: np.ndarray) -> "TriangleMesh":
        """This mesh under a 4×4 affine ``matrix`` (normals by its inverse transpose)."""
        matrix = np.asarray(matrix, dtype=np.float64)
        positions = self.positions @ matrix[:3, :3].T + matrix[:3, 3]
        normals = None
        if self.normals is not None:
            normal_matrix = np.linalg.inv(matrix[:3, :3]).T
            normals = self.normals @ normal_matrix.T
            length = np.linalg.norm(normals, axis=1, keepdims=True)
            normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
        tangents = None
        if self.tangents is not None:  # T as a direction on the surface; w flips with a mirror
            directions = self.tangents[:, :3] @ matrix[:3, :3].T
            length = np.linalg.norm(directions, axis=1, keepdims=True)
            directions = np.divide(directions, length, out=np.zeros_like(directions), where=length > 0)
            tangents = np.concatenate([directions, self.tangents[:, 3:] * np.sign(np.linalg.det(matrix[:3, :3]))],
                                      axis=1)
        faces = self.faces
        if np.linalg.det(matrix[:3, :3]) < 0:  # a mirroring transform flips winding
            faces = faces[:, ::-1]
        return TriangleMesh(positions, faces, normals, self.uvs, self.face_materials, list(self.materials), self.name,
                            tangents)

    def without_degenerate_faces(self) -> "TriangleMesh":
        """A copy without zero-area faces (they can be neither seen nor shaded)."""
        keep = self.face_areas > 0
        if keep.all():
            return self
        return TriangleMesh(self.positions, self.faces[keep], self.normals, self.uvs,
                            self.face_materials[keep], list(self.materials), self.name, self.tangents)
