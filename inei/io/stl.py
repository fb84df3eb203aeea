"""STL meshes, binary and ASCII: a soup of triangles, welded into shared vertices.

Binary STL is an 80-byte header, a little-endian ``uint32`` triangle count and 50 bytes a
triangle (a facet normal, three corners as ``float32``, a 2-byte attribute); a file whose
size is exactly that is binary, even when its header starts with ``solid``. Any other file
must be ASCII STL (``solid … facet normal … vertex x y z … endsolid``). Facet normals are
ignored (the winding gives the face normal); corners at the same position become one
vertex, so smooth shading interpolates across the faces. STL has no materials: the mesh gets
the default :class:`~inei.materials.Material`.
"""
from __future__ import annotations

import re
from os import PathLike
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry.mesh import TriangleMesh
from ..materials import Material
from .inputs import read_input_bytes

BINARY_HEADER_BYTES = 84
BINARY_TRIANGLE = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
FILE_EXPANSION = 4.0
"""Bytes in memory per byte of file while it is read (the text, the parsed corners, the welding)."""
_ASCII_VERTEX = re.compile(rb"^\s*vertex\s+(\S+)\s+(\S+)\s+(\S+)\s*$", re.MULTILINE)


def _binary_corners(data: bytes) -> np.ndarray | None:
    """The (3 T, 3) corners of a binary STL, or ``None`` if its size is not a binary file's."""
    if len(data) < BINARY_HEADER_BYTES:
        return None
    count = int.from_bytes(data[80:84], "little")
    if len(data) != BINARY_HEADER_BYTES + count * BINARY_TRIANGLE.itemsize:
        return None
    triangles = np.frombuffer(data, BINARY_TRIANGLE, count, BINARY_HEADER_BYTES)
    return triangles["corners"].reshape(-1, 3).astype(np.float64)


def _ascii_corners(data: bytes, path: Path) -> np.ndarray:
    if not data.lstrip().startswith(b"solid"):
        raise InputError(path, "stl", "neither binary STL (its size does not match its triangle count) "
                                      "nor ASCII STL (it does not start with 'solid')")
    try:
        corners = np.array([[float(x) for x in match.groups()] for match in _ASCII_VERTEX.finditer(data)],
                           dtype=np.float64).reshape(-1, 3)
    except ValueError:
        raise InputError(path, "stl", "a vertex line holds something that is not a number") from None
    if len(corners) % 3:
        raise InputError(path, "stl", f"{len(corners)} vertex lines: facets need three each")
    return corners


def load_stl(path: str | PathLike, strict_materials: bool = False, textures=None, root=None) -> TriangleMesh:
    """Read an STL mesh (binary or ASCII; see the module docstring).

    Parameters
    ----------
    path : path-like
        The ``.stl`` file.
    strict_materials, textures, root
        Accepted so all mesh loaders share one signature: STL names no materials and no files.

    Raises
    ------
    InputError
        ``(path, "stl", problem)``: not STL, no facets, or corners that are not finite.
    """
    path = Path(path)
    data = read_input_bytes(path, "mesh", expansion=FILE_EXPANSION)
    corners = _binary_corners(data)
    if corners is None:
        corners = _ascii_corners(data, path)
    if len(corners) == 0:
        raise InputError(path, "stl", "no facets")
    if not np.all(np.isfinite(corners)):
        raise InputError(path, "stl", "a corner is not a finite number")
    positions, faces = np.unique(corners, axis=0, return_inverse=True)   # weld corners at one position
    return TriangleMesh(positions, faces.reshape(-1, 3), materials=[Material()], name=path.stem)
