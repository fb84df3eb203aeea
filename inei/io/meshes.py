"""One registry of mesh file loaders, picked by file suffix.

Every loader takes ``(path, strict_materials=False, textures=None)`` (a
:class:`~inei.io.textures.TextureCache` for the materials' images) and returns one
:class:`~inei.geometry.mesh.TriangleMesh` (a glTF file: the triangles of its default scene).
"""
from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Callable

from ..errors import InputError
from ..geometry.mesh import TriangleMesh
from .gltf import load_gltf
from .obj import load_obj
from .ply import load_ply
from .stl import load_stl

MESH_LOADERS: dict[str, Callable[..., TriangleMesh]] = {
    ".obj": load_obj,
    ".ply": load_ply,
    ".stl": load_stl,
    ".gltf": load_gltf,
    ".glb": load_gltf,
}
"""Lower-case suffix -> loader."""


def load_mesh(path: str | PathLike, **options) -> TriangleMesh:
    """Load a mesh file with the loader registered for its suffix (any letter case).

    Parameters
    ----------
    path : path-like
        A mesh file (``cube.obj``, ``cube.OBJ``, ``bunny.ply``, ...).
    **options
        Passed to the loader, e.g. ``strict_materials=True``.

    Raises
    ------
    InputError
        ``(path, "mesh", "file not found")``, an unsupported suffix, or the loader's own.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "mesh", "file not found" if not path.exists() else "not a file")
    loader = MESH_LOADERS.get(path.suffix.lower())
    if loader is None:
        known = ", ".join(sorted(MESH_LOADERS))
        raise InputError(path, "mesh", f"unsupported mesh format {path.suffix or '(no suffix)'!r}; "
                                       f"supported: {known}")
    return loader(path, **options)
