"""Stanford PLY (ascii, binary little and big endian) -> :class:`~inei.geometry.mesh.TriangleMesh`.

Read: ``vertex`` positions ``x y z``, normals ``nx ny nz`` (normalised), UVs under any of
the usual names (``s t``, ``u v``, ``texture_u texture_v``, ``texture_s texture_t``), and
``face`` index lists (``vertex_indices`` or ``vertex_index``, any integer count and
index types); polygons are triangulated (:mod:`inei.geometry.polygons`). Other
elements and properties (colours, ``face_type``, custom lists) are read past and dropped.

The header may use CRLF, ``comment``/``obj_info`` lines anywhere and the sized type names
(``float32``, ``uint8``, ``int32``); the binary payload starts right after the line break
of ``end_header`` (a payload starting with 0x0A keeps it).

Errors are :class:`~inei.errors.InputError` ``(file, field, problem)``: a bad header
(field ``header``), a truncated or malformed payload (the element's name), an index out of
range (``face``), non-finite positions (``vertex``), and ``(file, "faces", "mesh has no
faces")`` for point clouds.
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..budget import require
from .inputs import quoted, read_input_bytes
from ..geometry.mesh import TriangleMesh
from ..geometry.polygons import triangulate_polygons
from ..materials import Material

PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
FORMATS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}
UV_NAMES = (("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))
FACE_LIST_NAMES = ("vertex_indices", "vertex_index")
END_HEADER = re.compile(rb"^end_header[ \t]*(\r\n|\n|\r)", re.MULTILINE)
PLY_MEMORY_PER_BYTE = 8          # float64 copies of float32 values, plus the triangulation
ASCII_MEMORY_PER_BYTE = 40       # a Python string per token, then a float64 each
ASCII_MIN_VALUE_BYTES = 2        # one digit and one blank: the least an ascii value takes
MAX_ELEMENT_NAME = 40


@dataclass
class Property:
    """One ``property`` line: a scalar, or a list with count and item types."""

    name: str
    dtype: str  # numpy type code of the value (list items for lists)
    count_dtype: str | None = None  # set for lists


@dataclass
class Element:
    name: str
    count: int
    properties: list = field(default_factory=list)


def _header(data: bytes, file) -> tuple[str | None, list, int]:
    """Parse the header -> (byte order or None for ascii, elements, payload offset)."""
    if not data.startswith(b"ply"):
        raise InputError(file, "header", "not a PLY file (no 'ply' magic line)")
    match = END_HEADER.search(data)
    if match is None:
        if re.search(rb"^end_header[ \t]*$", data, re.MULTILINE):
            order, elements = _header_lines(data, file)
            _check_counts(elements, order, 0, file)
            return order, elements, len(data)
        raise InputError(file, "header", "no end_header line")
    order, elements = _header_lines(data[:match.start()], file)
    _check_counts(elements, order, len(data) - match.end(), file)
    return order, elements, match.end()


def _min_row_bytes(element: Element, order: str | None) -> int:
    """The fewest payload bytes one row of ``element`` can take (empty lists)."""
    if order is None:
        return ASCII_MIN_VALUE_BYTES * len(element.properties)
    return sum(np.dtype(p.count_dtype or p.dtype).itemsize for p in element.properties)


def _check_counts(elements: list, order: str | None, payload_bytes: int, file) -> None:
    """Refuse header counts that the payload cannot hold, before any row is read."""
    for element in elements:
        least = max(_min_row_bytes(element, order), 1)
        if element.count * least > payload_bytes:
            raise InputError(file, element.name, f"payload ends early: the header declares {element.count} rows, "
                                                 f"more than the {payload_bytes}-byte payload can hold")


def _header_lines(header: bytes, file) -> tuple[str | None, list]:
    text = header.decode("ascii", errors="replace").replace("\r\n", "\n").replace("\r", "\n")
    order, fmt, elements = None, None, []
    for number, line in enumerate(text.split("\n"), start=1):
        tokens = line.split()
        where = f"header line {number}"
        if not tokens or tokens[0] in ("ply", "comment", "obj_info", "end_header"):
            continue
        if tokens[0] == "format":
            if len(tokens) < 2 or tokens[1] not in FORMATS:
                raise InputError(file, where, f"unknown format {quoted(' '.join(tokens[1:]))}")
            fmt, order = tokens[1], FORMATS[tokens[1]]
        elif tokens[0] == "element":
            if len(tokens) != 3 or not (tokens[2].isascii() and tokens[2].isdigit()) or len(tokens[2]) > 18:
                raise InputError(file, where, "expected 'element NAME COUNT' with a whole-number COUNT")
            elements.append(Element(tokens[1][:MAX_ELEMENT_NAME], int(tokens[2])))
        elif tokens[0] == "property":
            if not elements:
                raise InputError(file, where, "property before any element")
            if len(tokens) == 5 and tokens[1] == "list":
                if tokens[2] not in PLY_TYPES or tokens[3] not in PLY_TYPES:
                    raise InputError(file, where, f"unknown list types {quoted(tokens[2])}, {quoted(tokens[3])}")
                if PLY_TYPES[tokens[2]][0] == "f":
                    raise InputError(file, where, f"list count type {quoted(tokens[2])} is not an integer type")
                elements[-1].properties.append(Property(tokens[4], PLY_TYPES[tokens[3]], PLY_TYPES[tokens[2]]))
            elif len(tokens) == 3 and tokens[1] in PLY_TYPES:
                elements[-1].properties.append(Property(tokens[2], PLY_TYPES[tokens[1]]))
            else:
                raise InputError(file, where, "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME' "
                                              "with PLY types")
        else:
            raise InputError(file, where, f"unknown header keyword {quoted(tokens[0])}")
    if fmt is None:
        raise InputError(file, "header", "no format line")
    return order, elements


# --------------------------------------------------------------------------------------
# binary payload


def _binary_element(data: bytes, offset: int, element: Element, order: str, file) -> tuple[dict, int]:
    """Read one element's rows -> ({property: values}, new offset). Lists become (values, counts)."""
    properties = element.properties
    if element.count == 0:
        return {p.name: _empty(p) for p in properties}, offset
    lists = [p for p in properties if p.count_dtype is not None]
    if lists:
        # fast path: every row's lists have the lengths of the first row's
        first_counts, position = [], offset
        for p in properties:
            if p.count_dtype is None:
                position += np.dtype(p.dtype).itemsize
                continue
            size = np.dtype(p.count_dtype).itemsize
            if position + size > len(data):
                raise InputError(file, element.name, "payload ends early (truncated file)")
            count = int(np.frombuffer(data, order + p.count_dtype, 1, position)[0])
            _check_list_count(count, position + size, np.dtype(p.dtype).itemsize, len(data), element, 0, file)
            first_counts.append(count)
            position += size + count * np.dtype(p.dtype).itemsize
        fields = []
        for p in properties:
            if p.count_dtype is None:
                fields.append((p.name, order + p.dtype))
            else:
                count = first_counts[len([f for f in fields if f[0].startswith("count:")])]
                fields.append(("count:" + p.name, order + p.count_dtype))
                fields.append(("items:" + p.name, order + p.dtype, (count,)))
        row = np.dtype(fields)
        if offset + element.count * row.itemsize <= len(data):
            rows = np.frombuffer(data, row, element.count, offset)
            uniform = all((rows["count:" + p.name] == first_counts[k]).all() for k, p in enumerate(lists))
            if uniform:
                return _from_rows(rows, properties), offset + element.count * row.itemsize
        return _binary_rows(data, offset, element, order, file)
    row = np.dtype([(p.name, order + p.dtype) for p in properties])
    end = offset + element.count * row.itemsize
    if end > len(data):
        raise InputError(file, element.name, f"payload ends early: {element.count} rows need "
                                             f"{element.count * row.itemsize} bytes, {len(data) - offset} left")
    rows = np.frombuffer(data, row, element.count, offset)
    return {p.name: rows[p.name].astype(np.float64) for p in properties}, end


def _check_list_count(count: int, offset: int, item_size: int, size: int, element: Element, row: int, file):
    """A list length read from a binary payload must be >= 0 and fit in what is left."""
    if count < 0:
        raise InputError(file, element.name, f"row {row} (byte {offset}): negative list length {count}")
    if offset + count * item_size > size:
        raise InputError(file, element.name, f"row {row} (byte {offset}): payload ends early "
                                             f"(a list of {count} items)")


def _from_rows(rows: np.ndarray, properties: list) -> dict:
    values = {}
    for p in properties:
        if p.count_dtype is None:
            values[p.name] = rows[p.name].astype(np.float64)
        else:
            items = rows["items:" + p.name]
            values[p.name] = (items.reshape(-1).astype(np.int64 if p.dtype[0] in "iu" else np.float64),
                              rows["count:" + p.name].astype(np.int64))
    return values


def _binary_rows(data: bytes, offset: int, element: Element, order: str, file) -> tuple[dict, int]:
    """Row by row, for lists of varying length (mixed polygons)."""
    scalars = {p.name: np.empty(element.count) for p in element.properties if p.count_dtype is None}
    items = {p.name: [] for p in element.properties if p.count_dtype is not None}
    counts = {name: np.empty(element.count, np.int64) for name in items}
    sizes = {p.name: (np.dtype(p.dtype).itemsize, np.dtype(p.count_dtype).itemsize if p.count_dtype else 0)
             for p in element.properties}
    try:
        for row in range(element.count):
            for p in element.properties:
                size, count_size = sizes[p.name]
                if p.count_dtype is None:
                    scalars[p.name][row] = np.frombuffer(data, order + p.dtype, 1, offset)[0]
                    offset += size
                else:
                    count = int(np.frombuffer(data, order + p.count_dtype, 1, offset)[0])
                    offset += count_size
                    _check_list_count(count, offset, size, len(data), element, row, file)
                    items[p.name].append(np.frombuffer(data, order + p.dtype, count, offset))
                    counts[p.name][row] = count
                    offset += count * size
    except ValueError:
        raise InputError(file, element.name, f"payload ends early (truncated file) in row {row}") from None
    values = dict(scalars)
    for p in element.properties:
        if p.count_dtype is not None:
            joined = np.concatenate(items[p.name]) if items[p.name] else np.empty(0)
            values[p.name] = (joined.astype(np.int64 if p.dtype[0] in "iu" else np.float64), counts[p.name])
    return values, offset


def _empty(p: Property):
    return np.empty(0) if p.count_dtype is None else (np.empty(0, np.int64), np.empty(0, np.int64))


# --------------------------------------------------------------------------------------
# ascii payload


def _ascii_elements(payload: bytes, elements: list, file) -> dict:
    require(len(payload) * ASCII_MEMORY_PER_BYTE, f"reading a {len(payload)}-byte ascii PLY payload", file, "payload")
    tokens = payload.decode("ascii", errors="replace").split()
    try:
        numbers = np.array(tokens, dtype=np.float64)
    except ValueError:
        index = next(k for k, token in enumerate(tokens) if not _is_number(token))
        raise InputError(file, "payload", f"value {index + 1} ({quoted(tokens[index])}) is not a number") from None
    cursor = 0
    values = {}
    for element in elements:
        values[element.name], cursor = _ascii_element(numbers, cursor, element, file)
    return values


def _is_number(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


def _ascii_count(value: float, left: int, element: Element, row: int, file) -> int:
    """A list length in an ascii payload: a whole number >= 0 that the values left can hold."""
    if not (np.isfinite(value) and value >= 0 and value == int(value)):
        raise InputError(file, element.name, f"row {row}: list length {value:g} is not a count")
    if value > left:
        raise InputError(file, element.name, f"row {row}: payload ends early (a list of {value:g} items)")
    return int(value)


def _ascii_element(numbers: np.ndarray, cursor: int, element: Element, file) -> tuple[dict, int]:
    properties = element.properties
    if element.count == 0:
        return {p.name: _empty(p) for p in properties}, cursor

    def need(end):
        if end > len(numbers):
            raise InputError(file, element.name, f"payload ends early ({element.count} rows expected)")

    if all(p.count_dtype is None for p in properties):
        end = cursor + element.count * len(properties)
        need(end)
        table = numbers[cursor:end].reshape(element.count, len(properties))
        return {p.name: table[:, k] for k, p in enumerate(properties)}, end
    # fast path: lists of the first row's lengths in every row
    widths, position = [], cursor
    for p in properties:
        need(position + 1)
        if p.count_dtype is None:
            widths.append(1)
            position += 1
        else:
            count = _ascii_count(numbers[position], len(numbers) - position - 1, element, 0, file)
            widths.append(1 + count)
            position += 1 + count
    row = sum(widths)
    end = cursor + element.count * row
    if end <= len(numbers):
        table = numbers[cursor:end].reshape(element.count, row)
        starts = np.concatenate([[0], np.cumsum(widths)[:-1]])
        uniform = all((table[:, s] == w - 1).all() for p, s, w in zip(properties, starts, widths) if p.count_dtype)
        if uniform:
            result = {}
            for p, s, w in zip(properties, starts, widths):
                if p.count_dtype is None:
                    result[p.name] = table[:, s]
                else:
                    result[p.name] = (table[:, s + 1:s + w].reshape(-1), np.full(element.count, w - 1, np.int64))
            return result, end
    # row by row
    scalars = {p.name: np.empty(element.count) for p in properties if p.count_dtype is None}
    items = {p.name: [] for p in properties if p.count_dtype is not None}
    counts = {name: np.empty(element.count, np.int64) for name in items}
    for r in range(element.count):
        for p in properties:
            need(cursor + 1)
            if p.count_dtype is None:
                scalars[p.name][r] = numbers[cursor]
                cursor += 1
            else:
                count = _ascii_count(numbers[cursor], len(numbers) - cursor - 1, element, r, file)
                items[p.name].append(numbers[cursor + 1:cursor + 1 + count])
                counts[p.name][r] = count
                cursor += 1 + count
    result = dict(scalars)
    for name in items:
        result[name] = (np.concatenate(items[name]), counts[name])
    return result, cursor


# --------------------------------------------------------------------------------------
# mesh


def _read_header(path: str | PathLike) -> tuple[Path, bytes, str | None, list, int]:
    file = Path(path)
    data = read_input_bytes(file, "mesh", expansion=PLY_MEMORY_PER_BYTE)
    return (file, data) + _header(data, file)


def _payload(file: Path, data: bytes, order: str | None, elements: list, offset: int) -> dict:
    if order is None:
        return _ascii_elements(data[offset:], elements, file)
    values = {}
    for element in elements:
        values[element.name], offset = _binary_element(data, offset, element, order, file)
    return values


def read_ply_elements(path: str | PathLike) -> tuple[list, dict]:
    """Read any PLY file -> (elements of the header, {element: {property: values}}).

    Scalar properties are (count,) float64; list properties are ``(items, counts)``.
    """
    file, data, order, elements, offset = _read_header(path)
    return elements, _payload(file, data, order, elements, offset)


def load_ply(path: str | PathLike, strict_materials: bool = False, textures=None, root=None) -> TriangleMesh:
    """Read a PLY mesh (see the module docstring).

    Parameters
    ----------
    path : path-like
        The ``.ply`` file.
    strict_materials : bool
        Accepted so all mesh loaders share one signature; PLY has no materials (the mesh
        gets the default :class:`~inei.materials.Material`).
    textures : TextureCache, optional
        Accepted for the same reason; PLY names no textures (its ``uv`` are read).
    root : path-like, optional
        Accepted for the same reason: a PLY file names no other files.
    """
    file, data, order, elements, offset = _read_header(path)
    declared = {element.name: element for element in elements}
    face_element = declared.get("face")
    if face_element is None or face_element.count == 0:
        raise InputError(file, "faces", "mesh has no faces")
    if "vertex" not in declared:
        raise InputError(file, "vertex", "no vertex element")
    # elements after the faces are not needed (and may be malformed)
    needed = elements[:max(elements.index(declared["vertex"]), elements.index(face_element)) + 1]
    values = _payload(file, data, order, needed, offset)
    vertex = values.get("vertex")
    if vertex is None:
        raise InputError(file, "vertex", "no vertex element")
    for axis in "xyz":
        if axis not in vertex or isinstance(vertex[axis], tuple):
            raise InputError(file, "vertex", f"no scalar property {axis!r}")
    positions = np.stack([vertex["x"], vertex["y"], vertex["z"]], axis=1)
    face = values.get("face", {})
    lists = [name for name in FACE_LIST_NAMES if isinstance(face.get(name), tuple)]
    if not lists or len(face[lists[0]][1]) == 0:
        raise InputError(file, "faces", "mesh has no faces")
    indices, counts = face[lists[0]]
    bad = ~(np.isfinite(indices) & (indices >= 0) & (indices < len(positions)) & (indices == np.floor(indices)))
    if bad.any():
        corner = int(np.argmax(bad))
        face_row = int(np.searchsorted(np.cumsum(counts), corner, side="right"))
        raise InputError(file, "face", f"face {face_row}: vertex index {float(indices[corner]):g} is not one of the "
                                       f"{len(positions)} vertices")
    if not np.isfinite(positions).all():
        row = int(np.argmax(~np.isfinite(positions).all(axis=1)))
        raise InputError(file, "vertex", f"vertex {row} {positions[row].tolist()} is not finite")
    if (counts < 3).any():
        warnings.warn(f"{file}: dropped {int((counts < 3).sum())} face(s) with fewer than 3 corners", stacklevel=2)
    indices = indices.astype(np.int64)
    corners, _ = triangulate_polygons(positions[indices], counts, file)
    faces = indices[corners]

    normals = None
    if all(axis in vertex for axis in ("nx", "ny", "nz")):
        normals = np.stack([vertex["nx"], vertex["ny"], vertex["nz"]], axis=1)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        if not (np.isfinite(length).all() and (length > 0).all()):
            warnings.warn(f"{file}: some vertex normals are zero or not finite; normals are computed from the faces",
                          stacklevel=2)
            normals = None
        else:
            normals = normals / length
    uvs = None
    for u, v in UV_NAMES:
        if u in vertex and v in vertex and not isinstance(vertex[u], tuple):
            uvs = np.stack([vertex[u], vertex[v]], axis=1)
            break
    return TriangleMesh(positions, faces, normals, uvs, materials=[Material()], name=file.stem)
