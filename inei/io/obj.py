"""Wavefront OBJ -> one :class:`~inei.geometry.mesh.TriangleMesh`.

What is read, and how:

* ``v x y z [w]`` (divided by ``w``; ``w = 0`` is an error), ``v x y z r g b [a]``
  (colours are skipped, even ``nan`` ones), ``vt u [v [w]]``, ``vn x y z`` (normalised).
* ``f`` corners ``v``, ``v/vt``, ``v//vn``, ``v/vt/vn`` (empty slots such as ``1//`` allowed),
  1-based or negative (relative to the data defined so far). Polygons are triangulated:
  fans for triangles and convex quads, ear clipping otherwise (:mod:`inei.geometry.polygons`).
  Faces with fewer than 3 corners are dropped with a warning.
* Corners become unique ``(v, vt, vn)`` vertices. ``uvs``/``normals`` are kept only when
  every corner has them; otherwise they are ``None`` (and normals come from the faces).
  A ``vt`` (or ``vn``) slot in a file that defines no ``vt`` (``vn``) at all is an exporter
  slip (``f 10/10`` meant ``f 10//10``): it is ignored with a warning.
* All groups are merged; ``g``/``o`` names are kept per face in :class:`ObjFile`.
  Smoothing groups (``s``), lines (``l``), points (``p``), free-form geometry and other
  statements are ignored (unknown keywords with one warning).
* ``mtllib`` names resolve against the OBJ's folder, then ``search_paths``; several names
  may share a line (blanks inside a name escaped as ``\\ ``), ``./`` and Windows
  backslashes are fine. ``usemtl`` may come before ``mtllib``.
* Text: UTF-8 (with or without BOM), UTF-16/32 with a BOM, else Latin-1; LF, CRLF or CR;
  a trailing ``\\`` continues a line.

Materials. Faces without ``usemtl`` get the default :class:`Material`. When no name on an
``mtllib`` line can be found, or a ``usemtl`` name is defined by no library:

* ``strict_materials=False`` (default): a warning, and the default material (named after
  the ``usemtl``) is used;
* ``strict_materials=True`` (what the scene loader asks for): an :class:`InputError`
  naming the OBJ file, ``line N`` and the missing file or name.

A library that *is* found but is broken (negative ``Kd``, ...) is always an error.
A line offering several names where only some exist loads those (a warning for the rest).

Errors are :class:`InputError` ``(file, "line N", problem)``: index 0, an index out of range,
a malformed or non-finite number, a stray token on a face line; a file with no faces is
``(file, "faces", "mesh has no faces")``.
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError
from .inputs import quoted, read_input_bytes, resolve_inside
from ..geometry.mesh import TriangleMesh
from ..geometry.polygons import triangulate_polygons
from ..materials import Material
from ._text import FLOAT, FLOAT_TOKEN, NON_FINITE_TOKEN, decode_text, logical_lines, parse_floats, strip_comment
from .mtl import material_name, read_mtl
from .textures import TextureCache, cached

NUMBERS = re.compile(rf"{FLOAT}(?:\s+{FLOAT})*")
CORNER = r"[+-]?\d+(?:/[+-]?\d*){0,2}"
FACE = re.compile(rf"{CORNER}(?:\s+{CORNER})*")
FAST_FACES = (  # positive indices only, one corner form per line: (pattern, slots per corner, separator)
    (re.compile(r"\d+(?:[ \t]+\d+)*"), (True, False, False), None),
    (re.compile(r"\d+/\d+/\d+(?:[ \t]+\d+/\d+/\d+)*"), (True, True, True), "/"),
    (re.compile(r"\d+//\d+(?:[ \t]+\d+//\d+)*"), (True, False, True), "//"),
    (re.compile(r"\d+/\d+(?:[ \t]+\d+/\d+)*"), (True, True, False), "/"),
)
MAX_LISTED = 5  # names a warning lists before "and N more"
MTLLIB_NAME = re.compile(r"(?:\\\s|\S)+")  # a run of non-blanks, or backslash-escaped blanks

VERTEX_TOKEN_COUNTS = {3: "x y z", 4: "x y z w", 6: "x y z r g b", 7: "x y z r g b a"}
IGNORED_KEYWORDS = frozenset({
    "s", "l", "p", "vp", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim",
    "hole", "scrv", "sp", "end", "con", "mg", "lod", "usemap", "maplib", "shadow_obj", "trace_obj",
    "ctech", "stech", "bevel", "c_interp", "d_interp", "res", "call", "csh", "vw", "t",
})
MISSING = -1  # an empty vt or vn slot
MAX_INDEX_DIGITS = 18  # an index with more digits is out of range of any file (and of int64)
OBJ_MEMORY_PER_BYTE = 12  # Python lists of floats and ints hold about this much per byte of OBJ text
FALLBACK_NORMAL = (0.0, 0.0, 1.0)  # for a vertex that only zero-area faces use


@dataclass
class ObjFile:
    """An OBJ file as read: the merged mesh plus what the mesh cannot hold.

    Attributes
    ----------
    mesh : TriangleMesh
        All groups merged; ``face_materials`` index ``mesh.materials``.
    groups : list of str
        Names of the ``g``/``o`` groups that have faces, in order of appearance
        (``""`` for faces before any ``g``/``o``).
    face_groups : (F,) int32
        Index into ``groups`` per triangle.
    material_libraries : list of Path
        The MTL files that were found and read.
    material_records : dict of str to MtlRecord
        Every material those libraries define (the first definition of a name wins).
    """

    mesh: TriangleMesh
    groups: list
    face_groups: np.ndarray
    material_libraries: list = field(default_factory=list)
    material_records: dict = field(default_factory=dict)


class _Reader:
    """State while reading one file; methods handle one statement each."""

    def __init__(self, file: Path):
        self.file = file
        self.positions: list = []
        self.texcoords: list = []
        self.normals: list = []
        self.corner_v: list = []
        self.corner_vt: list = []
        self.corner_vn: list = []
        self.face_counts: list = []
        self.face_lines: list = []
        self.face_materials: list = []
        self.face_groups: list = []
        self.material_ids: dict = {None: 0}  # usemtl name -> id, in order of first use
        self.material_lines: dict = {}
        self.group_ids: dict = {}
        self.material = 0
        self.group = None
        self.libraries: list = []  # (line, [names])
        self.unknown: dict = {}  # keyword -> first line

    # numbers -------------------------------------------------------------------------
    def numbers(self, rest: str, where: str, what: str) -> list:
        text = strip_comment(rest).strip()
        if NUMBERS.fullmatch(text):
            values = [float(token) for token in text.split()]
            if all(map(math.isfinite, values)):
                return values
        return parse_floats(text.split(), self.file, where, what)

    def vertex(self, rest: str, where: str):
        tokens = strip_comment(rest).split()
        if len(tokens) not in VERTEX_TOKEN_COUNTS:
            raise InputError(self.file, where, f"a vertex needs {' or '.join(VERTEX_TOKEN_COUNTS.values())}, "
                                               f"got {len(tokens)} numbers")
        if len(tokens) >= 6:  # colours are skipped, but must still be numbers (nan allowed)
            for token in tokens[3:]:
                if not (FLOAT_TOKEN.fullmatch(token) or NON_FINITE_TOKEN.fullmatch(token)):
                    raise InputError(self.file, where, f"vertex colour {quoted(token)} is not a number")
            tokens = tokens[:3]
        values = self.numbers(" ".join(tokens), where, "vertex coordinate")
        if len(values) == 4:
            w = values.pop()
            if w == 0:
                raise InputError(self.file, where, "vertex w = 0: a point at infinity cannot be divided by w")
            values = [value / w for value in values]
            if not all(map(math.isfinite, values)):
                raise InputError(self.file, where, f"vertex divided by w = {w} is not finite")
        self.positions.append(values)

    def texcoord(self, rest: str, where: str):
        values = self.numbers(rest, where, "texture coordinate")
        if not 1 <= len(values) <= 3:
            raise InputError(self.file, where, f"vt needs 1 to 3 numbers, got {len(values)}")
        self.texcoords.append((values[0], values[1] if len(values) > 1 else 0.0))

    def normal(self, rest: str, where: str):
        values = self.numbers(rest, where, "normal component")
        if len(values) != 3:
            raise InputError(self.file, where, f"vn needs 3 numbers, got {len(values)}")
        self.normals.append(values)

    # faces ---------------------------------------------------------------------------
    def index(self, text: str, count: int, kind: str, corner: str, where: str) -> int:
        """A 1-based or negative OBJ index -> 0-based (positive ones are range-checked later)."""
        if text == "":
            if kind == "vertex":
                raise InputError(self.file, where, f"face corner {quoted(corner)} has no vertex index")
            return MISSING
        if len(text.lstrip("+-")) > MAX_INDEX_DIGITS:
            raise InputError(self.file, where, f"{kind} index in face corner {quoted(corner)} is out of range")
        value = int(text)
        if value > 0:
            return value - 1
        if value == 0:
            raise InputError(self.file, where, f"{kind} index 0 in face corner {quoted(corner)}: OBJ indices start at 1")
        if count + value < 0:
            raise InputError(self.file, where, f"relative {kind} index in face corner {quoted(corner)} "
                                               f"reaches before the first {kind} ({count} defined so far)")
        return count + value

    def fast_face(self, text: str) -> int:
        """Corners of the common forms with positive indices; 0 when the slow path must look."""
        for pattern, slots, separator in FAST_FACES:
            if pattern.fullmatch(text):
                tokens = (text.replace(separator, " ") if separator else text).split()
                if any(len(token) > MAX_INDEX_DIGITS for token in tokens):
                    return 0  # the slow path names the corner
                values = [int(token) for token in tokens]
                if 0 in values:
                    return 0
                width = sum(slots)
                columns = iter(range(width))
                for store, present in zip((self.corner_v, self.corner_vt, self.corner_vn), slots):
                    if present:
                        store.extend(value - 1 for value in values[next(columns)::width])
                    else:
                        store.extend([MISSING] * (len(values) // width))
                return len(values) // width
        return 0

    def face(self, rest: str, where: str, number: int):
        text = strip_comment(rest).strip()
        corner_count = self.fast_face(text)
        if corner_count:
            self.finish_face(corner_count, number)
            return
        if text and not FACE.fullmatch(text):
            for token in text.split():
                if not re.fullmatch(CORNER, token):
                    raise InputError(self.file, where, f"face corner {quoted(token)} is not v, v/vt, v//vn or v/vt/vn")
        corners = text.split()
        counts = (len(self.positions), len(self.texcoords), len(self.normals))
        for corner in corners:
            parts = corner.split("/") + ["", ""]
            self.corner_v.append(self.index(parts[0], counts[0], "vertex", corner, where))
            self.corner_vt.append(self.index(parts[1], counts[1], "texture coordinate", corner, where))
            self.corner_vn.append(self.index(parts[2], counts[2], "normal", corner, where))
        self.finish_face(len(corners), number)

    def finish_face(self, corner_count: int, number: int):
        self.face_counts.append(corner_count)
        self.face_lines.append(number)
        self.face_materials.append(self.material)
        if self.group is None:
            self.group = self.group_ids.setdefault("", len(self.group_ids))
        self.face_groups.append(self.group)

    # names ---------------------------------------------------------------------------
    def use_material(self, rest: str, number: int):
        name = material_name(rest)
        if name not in self.material_ids:
            self.material_ids[name] = len(self.material_ids)
            self.material_lines[name] = number
        self.material = self.material_ids[name]

    def group_statement(self, rest: str):
        name = " ".join(rest.split())
        self.group = self.group_ids.setdefault(name, len(self.group_ids))

    def mtllib(self, rest: str, number: int):
        names = [token.replace("\\ ", " ").replace("\\\t", "\t") for token in MTLLIB_NAME.findall(rest)]
        if names:
            self.libraries.append((number, names))

    def statement(self, number: int, line: str):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            return
        keyword, rest = (stripped.split(None, 1) + [""])[:2]
        where = f"line {number}"
        if keyword == "v":
            self.vertex(rest, where)
        elif keyword == "f" or keyword == "fo":
            self.face(rest, where, number)
        elif keyword == "vt":
            self.texcoord(rest, where)
        elif keyword == "vn":
            self.normal(rest, where)
        elif keyword == "usemtl":
            self.use_material(rest, number)
        elif keyword in ("g", "o"):
            self.group_statement(rest)
        elif keyword == "mtllib":
            self.mtllib(rest, number)
        elif keyword not in IGNORED_KEYWORDS:
            self.unknown.setdefault(keyword, number)


def _find_library(name: str, folders: list[Path], root, file, where: str):
    """The first folder's ``name`` that is a file; with ``root``, it must lie inside it."""
    for folder in folders:
        for candidate in dict.fromkeys((name, name.replace("\\", "/"))):
            path = folder / candidate
            if path.is_file():
                return resolve_inside(root, path, file, where, written=name)
    return None


def _materials(reader: _Reader, folders: list[Path], strict: bool, used, textures: TextureCache, root=None):
    """Read the libraries and resolve the ``usemtl`` names of faces.

    Returns the materials for the ids in ``used`` (in that order), the libraries read and
    their records.
    """
    file = reader.file
    libraries, records = [], {}
    for number, names in reader.libraries:
        found = [_find_library(name, folders, root, file, f"line {number}") for name in names]
        missing = [name for name, path in zip(names, found) if path is None]
        if len(missing) == len(names):
            looked = ", ".join(str(folder) for folder in folders)
            message = (f"material librar{'y' if len(names) == 1 else 'ies'} "
                       f"{', '.join((quoted(name, keep_end=True) for name in names))} not found (looked in {looked})")
            if strict:
                raise InputError(file, f"line {number}", message)
            warnings.warn(f"{file}: line {number}: {message}; using default materials", stacklevel=4)
        elif missing:
            warnings.warn(f"{file}: line {number}: material libraries {', '.join((quoted(name, keep_end=True) for name in missing))} "
                          "not found; the others were read", stacklevel=4)
        for path in found:
            if path is not None and path not in libraries:
                libraries.append(path)
                for name, record in read_mtl(path, textures, root=root).items():
                    records.setdefault(name, record)

    names = list(reader.material_ids)
    materials, unknown = [], []
    for name in (names[index] for index in used):
        if name is None:
            materials.append(Material())
        elif name in records:
            materials.append(records[name].material)
        else:
            if name and strict:
                raise InputError(file, f"line {reader.material_lines[name]}",
                                 f"usemtl {quoted(name)}: no material library defines it")
            if name:
                unknown.append(name)
            materials.append(Material(name=name))
    if unknown:
        warnings.warn(f"{file}: materials {', '.join(map(quoted, unknown[:MAX_LISTED]))} are not defined; "
                      "using the default material", stacklevel=4)
    return materials, libraries, records


def _check_range(indices: np.ndarray, count: int, corner_lines: np.ndarray, file, kind: str):
    bad = indices >= count
    if bad.any():
        first = int(np.argmax(bad))
        raise InputError(file, f"line {int(corner_lines[first])}",
                         f"{kind} index {int(indices[first]) + 1} is out of range ({count} defined)")


def _repair_normals(mesh: TriangleMesh, file) -> None:
    """Normalise ``mesh.normals``; zero-length ones (exporters write ``vn 0 0 0``) take the
    area-weighted face normal instead (``FALLBACK_NORMAL`` where even that is zero)."""
    length = np.linalg.norm(mesh.normals, axis=1, keepdims=True)
    zero = length[:, 0] == 0
    mesh.normals = mesh.normals / np.where(zero[:, None], 1.0, length)
    if zero.any():
        warnings.warn(f"{file}: {int(zero.sum())} vertex normal(s) have zero length; "
                      "those are computed from the faces", stacklevel=3)
        given = mesh.normals
        mesh.normals = None
        given[zero] = mesh.vertex_normals()[zero]
        still_zero = np.linalg.norm(given, axis=1) == 0  # only in zero-area faces: any unit vector will do
        given[still_zero] = FALLBACK_NORMAL
        mesh.normals = given


def read_obj(path: str | PathLike, strict_materials: bool = False, search_paths=(),
             textures: Optional[TextureCache] = None, root=None) -> ObjFile:
    """Read an OBJ file and its materials (see the module docstring).

    Parameters
    ----------
    path : path-like
        The ``.obj`` file.
    strict_materials : bool
        Missing material libraries and unknown ``usemtl`` names are errors, not warnings.
    search_paths : sequence of path-like
        Further folders to look for ``mtllib`` files in, after the OBJ's own folder.
    textures : TextureCache, optional
        Where the materials' texture images are decoded (once each); a scene passes one
        strict cache to all its files. Default: a new cache that warns about unreadable textures.
    root : path-like, optional
        Material libraries (and their textures) must resolve inside this folder, symlinks
        followed; ``None`` allows any path.

    Returns
    -------
    ObjFile
    """
    file = Path(path)
    data = read_input_bytes(file, "mesh", expansion=OBJ_MEMORY_PER_BYTE)

    reader = _Reader(file)
    for number, line in logical_lines(decode_text(data, file)):
        reader.statement(number, line)

    counts = np.array(reader.face_counts, dtype=np.int64)
    if not (counts >= 3).any():  # also what a file that is not OBJ at all gets: nothing quoted
        raise InputError(file, "faces", "mesh has no faces")
    if reader.unknown:
        listed = ", ".join(f"{quoted(keyword)} (line {number})"
                           for keyword, number in list(reader.unknown.items())[:MAX_LISTED])
        more = len(reader.unknown) - MAX_LISTED
        warnings.warn(f"{file}: ignored unknown statements {listed}" + (f" and {more} more" if more > 0 else ""),
                      stacklevel=2)
    if (counts < 3).any():
        warnings.warn(f"{file}: dropped {int((counts < 3).sum())} face(s) with fewer than 3 corners", stacklevel=2)
    keep_corner = np.repeat(counts >= 3, counts)
    corner_lines = np.repeat(np.array(reader.face_lines), counts)[keep_corner]
    v = np.array(reader.corner_v, dtype=np.int64)[keep_corner]
    vt = np.array(reader.corner_vt, dtype=np.int64)[keep_corner]
    vn = np.array(reader.corner_vn, dtype=np.int64)[keep_corner]
    kept = counts >= 3
    counts = counts[kept]

    positions = np.array(reader.positions, dtype=np.float64).reshape(-1, 3)
    texcoords = np.array(reader.texcoords, dtype=np.float64).reshape(-1, 2)
    normals = np.array(reader.normals, dtype=np.float64).reshape(-1, 3)
    _check_range(v, len(positions), corner_lines, file, "vertex")
    for slots, data_, kind in ((vt, texcoords, "texture coordinate"), (vn, normals, "normal")):
        if len(data_) == 0 and (slots != MISSING).any():
            warnings.warn(f"{file}: faces give {kind} indices but the file defines no {kind}s; ignored",
                          stacklevel=2)
            slots[:] = MISSING
        _check_range(slots, len(data_), corner_lines, file, kind)

    columns = [v]
    has_uvs = len(texcoords) > 0 and bool((vt != MISSING).all())
    has_normals = len(normals) > 0 and bool((vn != MISSING).all())
    if len(normals) and not has_normals and (vn != MISSING).any():
        warnings.warn(f"{file}: only some face corners have normals; normals are computed from the faces",
                      stacklevel=2)
    if has_uvs:
        columns.append(vt)
    if has_normals:
        columns.append(vn)
    keys, vertex_of_corner = np.unique(np.stack(columns, axis=1), axis=0, return_inverse=True)
    vertex_of_corner = vertex_of_corner.reshape(-1)

    triangles, polygon = triangulate_polygons(positions[v], counts, file)
    used, face_materials = np.unique(np.array(reader.face_materials)[kept][polygon], return_inverse=True)
    materials, libraries, records = _materials(reader, [file.parent, *map(Path, search_paths)],
                                               strict_materials, used, cached(textures), root)
    groups_used, face_groups = np.unique(np.array(reader.face_groups)[kept][polygon], return_inverse=True)
    group_names = list(reader.group_ids)

    mesh = TriangleMesh(
        positions=positions[keys[:, 0]],
        faces=vertex_of_corner[triangles],
        normals=normals[keys[:, -1]] if has_normals else None,
        uvs=texcoords[keys[:, 1]] if has_uvs else None,
        face_materials=face_materials.reshape(-1),
        materials=materials,
        name=file.stem,
    )
    if has_normals:
        _repair_normals(mesh, file)
    return ObjFile(mesh, [group_names[index] for index in groups_used], face_groups.reshape(-1).astype(np.int32),
                   libraries, records)


def load_obj(path: str | PathLike, strict_materials: bool = False, search_paths=(),
             textures: Optional[TextureCache] = None, root=None) -> TriangleMesh:
    """Read an OBJ file into one triangle mesh (all groups merged); see :func:`read_obj`."""
    return read_obj(path, strict_materials, search_paths, textures=textures, root=root).mesh
