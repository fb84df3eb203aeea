"""glTF 2.0 (``.gltf``, ``.glb``) onto inei's scene: nodes, meshes, cameras, KHR_lights_punctual, materials.

The container (the JSON, GLB chunks) is read by pygltflib; this module maps what it holds
onto inei's descriptions:

- the default scene's node hierarchy, each node's ``matrix`` or T·R·S, down to world space;
- mesh primitives (triangles, strips and fans; with or without indices), normals computed
  where the file has none;
- the first camera met in the hierarchy, perspective or orthographic (it looks down the
  node's −z with +y up);
- KHR_lights_punctual's directional, point and spot lights, with glTF's falloff models
  (``distance_falloff = "windowed"``, ``cone_falloff = "smooth"``);
- metallic-roughness materials (:class:`~inei.materials.MetallicRoughness`, mapped onto
  the classic material), their textures (decoded once per image through a
  :class:`~inei.io.textures.TextureCache`), alphaMode and doubleSided;
- texture coordinates stored as (u, 1 − v): glTF's v runs down the image, inei's (OpenGL's) up.

Every file is read through :func:`inei.io.inputs.read_input_bytes`. Bad input is one
:class:`~inei.errors.InputError` naming the file and the JSON path of the problem; no
message quotes the file's content. ``docs/gltf.md`` lists what is mapped and how.
"""
from __future__ import annotations

import base64
import binascii
import json
import math
import struct
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional
from urllib.parse import unquote

import numpy as np

from ..camera import Camera
from ..errors import InputError
from ..geometry.mesh import TriangleMesh
from ..lights import DirectionalLight, PointLight, SpotLight
from ..lights.colours import UNIT_BRIDGE_FACTOR
from ..materials import Material, MaterialTextures, MetallicRoughness, TextureRef, material_from_metallic_roughness
from ..materials.textures import GLTF_MAG_FILTER, GLTF_MIN_FILTER, GLTF_WRAP
from ..scene.build import RenderSettings, Scene, SceneObject
from .inputs import read_input_bytes, resolve_inside
from .textures import TextureCache, cached

# Extensions inei understands; a file whose extensionsRequired names another is refused.
SUPPORTED_EXTENSIONS = frozenset({"KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_materials_unlit"})
GLB_MAGIC = b"glTF"
GLB_JSON_CHUNK, GLB_BIN_CHUNK = 0x4E4F534A, 0x004E4942
GLB_HEADER_BYTES, GLB_CHUNK_HEADER_BYTES = 12, 8
# glTF primitive modes.
TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
# The resolution of a whole-scene glTF's image: this many rows, the columns from the camera's aspect.
DEFAULT_IMAGE_HEIGHT = 512
# KHR_lights_punctual's defaults (radians).
DEFAULT_INNER_CONE, DEFAULT_OUTER_CONE = 0.0, math.pi / 4.0
# Field of view of the camera placed when the file has none (degrees), and its margin around the model.
DEFAULT_FOV = 40.0
FRAMING_MARGIN = 1.1

COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
COMPONENT_COUNTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


@dataclass
class GltfScene:
    """What a glTF file holds, in world space and inei's descriptions.

    Attributes
    ----------
    mesh : TriangleMesh or None
        Every triangle of the default scene, with its materials; ``None`` without one.
    lights : list
        The lights placed by nodes (DirectionalLight, PointLight, SpotLight).
    camera : Camera or None
        The first camera in the hierarchy.
    light_descriptions : list
        Every light of the KHR_lights_punctual array, as its node would place it at the
        origin looking down −z (``None`` for a type inei does not know).
    """

    mesh: Optional[TriangleMesh]
    lights: list = field(default_factory=list)
    camera: Optional[Camera] = None
    light_descriptions: list = field(default_factory=list)


# --- the container ---------------------------------------------------------------------

def _split_glb(data: bytes, path: Path) -> tuple[bytes, Optional[bytes]]:
    """(JSON chunk, BIN chunk or None) of a GLB file, its header and chunk lengths checked."""
    if len(data) < GLB_HEADER_BYTES or data[:4] != GLB_MAGIC:
        raise InputError(path, "glb", "not a GLB file (no glTF header)")
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise InputError(path, "glb", f"GLB version {version} is not supported (only 2)")
    if length != len(data):
        raise InputError(path, "glb", f"header length {length} differs from the file's {len(data)} bytes")
    chunks, offset = [], GLB_HEADER_BYTES
    while offset < length:
        if offset + GLB_CHUNK_HEADER_BYTES > length:
            raise InputError(path, "glb", "truncated chunk header")
        chunk_length, chunk_type = struct.unpack_from("<II", data, offset)
        start = offset + GLB_CHUNK_HEADER_BYTES
        if start + chunk_length > length:
            raise InputError(path, "glb", f"chunk {len(chunks)} runs past the end of the file")
        chunks.append((chunk_type, data[start:start + chunk_length]))
        offset = start + chunk_length
    if not chunks or chunks[0][0] != GLB_JSON_CHUNK:
        raise InputError(path, "glb", "the first chunk is not JSON")
    if any(kind == GLB_JSON_CHUNK for kind, _ in chunks[1:]):
        raise InputError(path, "glb", "more than one JSON chunk")
    bins = [chunk for kind, chunk in chunks[1:] if kind == GLB_BIN_CHUNK]
    if len(bins) > 1:
        raise InputError(path, "glb", "more than one BIN chunk")
    if len(chunks) > 1 and chunks[1][0] != GLB_BIN_CHUNK and bins:
        raise InputError(path, "glb", "the BIN chunk must follow the JSON chunk")
    return chunks[0][1], (bins[0] if bins else None)


def _document(path: Path):
    """(pygltflib.GLTF2, GLB BIN chunk or None) of a .gltf or .glb file."""
    import pygltflib

    data = read_input_bytes(path, "gltf")
    binary = None
    if data[:4] == GLB_MAGIC or path.suffix.lower() == ".glb":
        json_bytes, binary = _split_glb(data, path)
    else:
        json_bytes = data
    try:
        text = json_bytes.decode("utf-8-sig")
        if not isinstance(json.loads(text), dict):
            raise ValueError("not an object")
    except (UnicodeDecodeError, ValueError):
        raise InputError(path, "json", "not a JSON object") from None
    try:
        with warnings.catch_warnings():   # dataclasses_json warns of every optional glTF property left out
            warnings.simplefilter("ignore", RuntimeWarning)
            document = pygltflib.GLTF2.from_json(text)
    except Exception:   # pygltflib's schema mapping raises whatever its field types meet
        raise InputError(path, "json", "a property has the wrong type for glTF 2.0") from None
    return document, binary


class _Reader:
    """Resolves a document's references (buffers, accessors, images), each checked."""

    def __init__(self, path: Path, document, binary: Optional[bytes], root=None,
                 textures: Optional[TextureCache] = None):
        self.path, self.document, self.binary, self.root = Path(path), document, binary, root
        self.textures = cached(textures)
        self.folder = self.path.parent
        self._buffers: dict[int, bytes] = {}

    def fail(self, where: str, problem: str):
        raise InputError(self.path, where, problem)

    def item(self, collection: str, index, where: str):
        """``document.<collection>[index]``, the index checked."""
        items = getattr(self.document, collection) or []
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(items):
            self.fail(where, f"{collection} index {index!r} does not exist ({len(items)} defined)")
        return items[index]

    def external(self, uri: str, where: str) -> bytes:
        """The bytes of a ``uri``: a data URI, or a file relative to the glTF file."""
        if uri.startswith("data:"):
            header, _, payload = uri.partition(",")
            if not header.endswith(";base64"):
                self.fail(where, "only base64 data URIs are supported")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                self.fail(where, "the data URI is not valid base64")
        target = resolve_inside(self.root, self.folder / unquote(uri), self.path, where, written=unquote(uri))
        try:
            return read_input_bytes(target, where)
        except InputError as error:
            raise InputError(self.path, where, f"{error.problem}: {unquote(uri)}") from None

    def buffer(self, index: int, where: str) -> bytes:
        if index not in self._buffers:
            buffer = self.item("buffers", index, where)
            if buffer.uri is None:
                if index != 0 or self.binary is None:
                    self.fail(f"buffers[{index}]", "has no uri and the file has no GLB BIN chunk")
                data = self.binary
            else:
                data = self.external(buffer.uri, f"buffers[{index}].uri")
            if buffer.byteLength is None or len(data) < buffer.byteLength:
                self.fail(f"buffers[{index}]", f"holds {len(data)} bytes, fewer than its byteLength {buffer.byteLength}")
            self._buffers[index] = data
        return self._buffers[index]

    def buffer_view(self, index: int, where: str) -> tuple[bytes, int, int, Optional[int]]:
        """(buffer bytes, start, length, byteStride) of a buffer view, its range checked."""
        view = self.item("bufferViews", index, where)
        data = self.buffer(view.buffer, f"bufferViews[{index}].buffer")
        start, length = view.byteOffset or 0, view.byteLength
        if length is None or start < 0 or start + length > len(data):
            self.fail(f"bufferViews[{index}]", "runs past the end of its buffer")
        return data, start, length, view.byteStride

    def accessor(self, index: int, where: str) -> np.ndarray:
        """An accessor's elements as an (count, components) array (normalised integers as floats)."""
        accessor = self.item("accessors", index, where)
        where = f"accessors[{index}]"
        dtype = COMPONENT_TYPES.get(accessor.componentType)
        components = COMPONENT_COUNTS.get(accessor.type)
        if dtype is None or components is None:
            self.fail(where, "unknown componentType or type")
        count = accessor.count
        if not isinstance(count, int) or count < 0:
            self.fail(f"{where}.count", "must be a non-negative integer")
        item_size = np.dtype(dtype).itemsize * components
        if accessor.bufferView is None:
            values = np.zeros((count, components), dtype)
        else:
            data, start, length, stride = self.buffer_view(accessor.bufferView, f"{where}.bufferView")
            offset = accessor.byteOffset or 0
            stride = stride or item_size
            if stride < item_size:
                self.fail(where, "byteStride is smaller than one element")
            needed = offset + stride * (count - 1) + item_size if count else 0
            if offset < 0 or needed > length:
                self.fail(where, "runs past the end of its buffer view")
            if offset % np.dtype(dtype).itemsize or stride % np.dtype(dtype).itemsize:
                self.fail(where, "is not aligned to its component size")
            base = start + offset
            if count == 0:
                values = np.zeros((0, components), dtype)
            elif stride == item_size:
                values = np.frombuffer(data, dtype, count=count * components, offset=base).reshape(count, components)
            else:   # interleaved: gather each element's bytes
                rows = np.frombuffer(data, np.uint8, count=needed - offset, offset=base)
                byte_index = np.arange(count)[:, None] * stride + np.arange(item_size)[None, :]
                values = rows[byte_index].view(dtype).reshape(count, components)
            values = np.array(values)
        if accessor.sparse is not None:
            values = self._sparse(accessor.sparse, values, where)
        if accessor.normalized and dtype != np.float32:
            info = np.iinfo(dtype)
            values = np.maximum(values.astype(np.float64) / info.max, -1.0)
        return values

    def _sparse(self, sparse, values: np.ndarray, where: str) -> np.ndarray:
        """Apply an accessor's sparse substitution."""
        values = np.array(values)
        count = sparse.count
        index_type = COMPONENT_TYPES.get(sparse.indices.componentType)
        if index_type not in (np.uint8, np.uint16, np.uint32):
            self.fail(f"{where}.sparse.indices", "componentType must be an unsigned integer")
        data, start, length, _ = self.buffer_view(sparse.indices.bufferView, f"{where}.sparse.indices.bufferView")
        offset = sparse.indices.byteOffset or 0
        if offset + count * np.dtype(index_type).itemsize > length:
            self.fail(f"{where}.sparse.indices", "runs past the end of its buffer view")
        indices = np.frombuffer(data[start + offset:start + offset + count * np.dtype(index_type).itemsize], index_type)
        data, start, length, _ = self.buffer_view(sparse.values.bufferView, f"{where}.sparse.values.bufferView")
        offset = sparse.values.byteOffset or 0
        size = count * values.shape[1] * values.dtype.itemsize
        if offset + size > length:
            self.fail(f"{where}.sparse.values", "runs past the end of its buffer view")
        if len(indices) and int(indices.max()) >= len(values):
            self.fail(f"{where}.sparse.indices", "an index is out of range")
        values[indices.astype(np.int64)] = np.frombuffer(data[start + offset:start + offset + size],
                                                          values.dtype).reshape(count, values.shape[1])
        return values


# --- nodes -------------------------------------------------------------------------------

def _quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """The 3×3 rotation of a unit quaternion (x, y, z, w), glTF's order."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def node_matrix(node, where: str, path) -> np.ndarray:
    """A node's local 4×4 matrix: its ``matrix`` (column-major), else T · R · S."""
    def vector(value, size, default):
        array = np.asarray(default if value is None else value, dtype=np.float64)
        if array.shape != (size,) or not np.all(np.isfinite(array)):
            raise InputError(path, where, f"needs {size} finite numbers")
        return array

    if node.matrix is not None and list(node.matrix) != list(np.eye(4).T.ravel()):
        return vector(node.matrix, 16, None).reshape(4, 4).T
    translation = vector(node.translation, 3, (0.0, 0.0, 0.0))
    rotation = vector(node.rotation, 4, (0.0, 0.0, 0.0, 1.0))
    scale = vector(node.scale, 3, (1.0, 1.0, 1.0))
    norm = np.linalg.norm(rotation)
    if norm == 0:
        raise InputError(path, f"{where}.rotation", "must be a unit quaternion")
    matrix = np.eye(4)
    matrix[:3, :3] = _quaternion_matrix(*(rotation / norm)) @ np.diag(scale)
    matrix[:3, 3] = translation
    return matrix


def _scene_roots(reader: _Reader) -> list[int]:
    """The root nodes of the default scene (``scene``, else the first); without scenes, every
    node that is no other's child."""
    document = reader.document
    scenes = document.scenes or []
    if not scenes and document.scene is None:
        children = {child for node in document.nodes or [] for child in node.children or []}
        return [i for i in range(len(document.nodes or [])) if i not in children]
    index = document.scene if document.scene is not None else 0
    scene = reader.item("scenes", index, "scene")
    if scene.extensions and "KHR_lights_punctual" in scene.extensions:
        reader.fail(f"scenes[{index}].extensions.KHR_lights_punctual", "only nodes place lights")
    return list(scene.nodes or [])


def world_nodes(reader: _Reader) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) of every node of the default scene, parents first.

    A node met twice (a cycle, or two parents) is refused: glTF's nodes form a forest.
    """
    placed: list[tuple[int, np.ndarray]] = []
    seen: set[int] = set()
    stack = [(index, np.eye(4), "scenes.nodes") for index in reversed(_scene_roots(reader))]
    while stack:
        index, parent, where = stack.pop()
        node = reader.item("nodes", index, where)
        if index in seen:
            reader.fail(f"nodes[{index}]", "is reached twice: the node hierarchy has a cycle or a node with two parents")
        seen.add(index)
        world = parent @ node_matrix(node, f"nodes[{index}]", reader.path)
        placed.append((index, world))
        for child in reversed(node.children or []):
            stack.append((child, world, f"nodes[{index}].children"))
    return placed


# --- materials -------------------------------------------------------------------------------

def _texture(reader: _Reader, info, where: str, colour_space: str, scale: float = 1.0) -> Optional[TextureRef]:
    """The TextureRef of a textureInfo (``None`` when absent)."""
    if info is None:
        return None
    texture = reader.item("textures", info.index, f"{where}.index")
    if texture.source is None:
        reader.fail(f"textures[{info.index}]", "has no image source")
    image = reader.item("images", texture.source, f"textures[{info.index}].source")
    image_where = f"images[{texture.source}]"
    if image.uri is not None:
        encoded = reader.external(image.uri, f"{image_where}.uri")
        source = str((reader.folder / unquote(image.uri)).resolve()) if not image.uri.startswith("data:") else \
            f"{reader.path}#{image_where}"
    elif image.bufferView is not None:
        data, start, length, _ = reader.buffer_view(image.bufferView, f"{image_where}.bufferView")
        encoded, source = data[start:start + length], f"{reader.path}#{image_where}"
    else:
        reader.fail(image_where, "has neither uri nor bufferView")
    wrap_s = wrap_t = "repeat"
    mag_filter, min_filter = "linear", "linear_mipmap_linear"
    if texture.sampler is not None:
        sampler = reader.item("samplers", texture.sampler, f"textures[{info.index}].sampler")
        sampler_where = f"samplers[{texture.sampler}]"
        try:
            wrap_s = GLTF_WRAP[sampler.wrapS if sampler.wrapS is not None else 10497]
            wrap_t = GLTF_WRAP[sampler.wrapT if sampler.wrapT is not None else 10497]
            mag_filter = GLTF_MAG_FILTER[sampler.magFilter] if sampler.magFilter is not None else mag_filter
            min_filter = GLTF_MIN_FILTER[sampler.minFilter] if sampler.minFilter is not None else min_filter
        except KeyError:
            reader.fail(sampler_where, "unknown wrap or filter mode")
    texcoord = info.texCoord or 0
    if not isinstance(texcoord, int) or texcoord < 0:
        reader.fail(f"{where}.texCoord", "must be a whole number >= 0")
    if not (isinstance(scale, (int, float)) and math.isfinite(scale)):
        reader.fail(where, "scale or strength must be a finite number")
    decoded = reader.textures.embedded(source, encoded, colour_space, reader.path, image_where)
    return TextureRef(source, texcoord=texcoord, wrap_s=wrap_s, wrap_t=wrap_t, mag_filter=mag_filter,
                      min_filter=min_filter, colour_space=colour_space, scale=float(scale), image=decoded)


def gltf_material(reader: _Reader, index: int) -> Material:
    """Material ``index`` as a :class:`MetallicRoughness` mapped onto the classic material."""
    where = f"materials[{index}]"
    material = reader.item("materials", index, where)
    pbr = material.pbrMetallicRoughness
    base = np.asarray(pbr.baseColorFactor if pbr and pbr.baseColorFactor is not None else (1, 1, 1, 1), float)
    metallic = pbr.metallicFactor if pbr and pbr.metallicFactor is not None else 1.0
    roughness = pbr.roughnessFactor if pbr and pbr.roughnessFactor is not None else 1.0
    emissive = np.asarray(material.emissiveFactor if material.emissiveFactor is not None else (0, 0, 0), float)
    strength = ((material.extensions or {}).get("KHR_materials_emissive_strength") or {}).get("emissiveStrength", 1.0)
    if base.shape != (4,) or emissive.shape != (3,) or not (np.all(np.isfinite(base)) and np.all(np.isfinite(emissive))):
        reader.fail(where, "baseColorFactor needs 4 and emissiveFactor 3 finite numbers")
    if not (isinstance(strength, (int, float)) and math.isfinite(strength) and strength >= 0):
        reader.fail(f"{where}.extensions.KHR_materials_emissive_strength.emissiveStrength", "must be a number >= 0")
    normal, occlusion = material.normalTexture, material.occlusionTexture
    try:
        description = MetallicRoughness(
            base_color=tuple(base[:3]), alpha=float(base[3]), metallic=metallic, roughness=roughness,
            emissive=tuple(emissive * strength),
            base_color_texture=_texture(reader, pbr.baseColorTexture if pbr else None,
                                        f"{where}.pbrMetallicRoughness.baseColorTexture", "srgb"),
            metallic_roughness_texture=_texture(reader, pbr.metallicRoughnessTexture if pbr else None,
                                                f"{where}.pbrMetallicRoughness.metallicRoughnessTexture", "linear"),
            emissive_texture=_texture(reader, material.emissiveTexture, f"{where}.emissiveTexture", "srgb"),
            normal_texture=_texture(reader, normal, f"{where}.normalTexture", "linear",
                                    normal.scale if normal is not None and normal.scale is not None else 1.0),
            occlusion_texture=_texture(reader, occlusion, f"{where}.occlusionTexture", "linear",
                                       occlusion.strength if occlusion is not None and occlusion.strength is not None
                                       else 1.0),
            alpha_mode=material.alphaMode or "OPAQUE",
            alpha_cutoff=material.alphaCutoff if material.alphaCutoff is not None else 0.5,
            double_sided=bool(material.doubleSided))
    except InputError:
        raise
    except (TypeError, ValueError) as error:
        raise InputError(reader.path, where, str(error)) from None
    name = material.name or f"material{index}"
    if "KHR_materials_unlit" in (material.extensions or {}):   # the base colour as it is, lit or not
        return Material(ambient=0.0, diffuse=0.0, specular=0.0, emission=description.base_color, name=name,
                        metallic_roughness=description,
                        textures=MaterialTextures(emission=description.base_color_texture))
    return material_from_metallic_roughness(description, name=name)


DEFAULT_MATERIAL = MetallicRoughness()
"""glTF's default material (spec §3.9.6): base colour 1, metallic 1, roughness 1."""


# --- meshes -------------------------------------------------------------------------------

def _triangle_indices(indices: np.ndarray, mode: int) -> np.ndarray:
    """(F, 3) triangles of a list, strip or fan of vertex indices."""
    if mode == TRIANGLES:
        return indices[:len(indices) // 3 * 3].reshape(-1, 3)
    if len(indices) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(indices) - 2)
    if mode == TRIANGLE_STRIP:   # every other triangle reversed, to keep the winding
        odd = k % 2 == 1
        a, b = np.where(odd, indices[k + 1], indices[k]), np.where(odd, indices[k], indices[k + 1])
        return np.stack([a, b, indices[k + 2]], axis=1)
    return np.stack([np.full(len(k), indices[0]), indices[k + 1], indices[k + 2]], axis=1)


def _primitive(reader: _Reader, mesh_index: int, p: int, primitive, material_slot: int) -> Optional[TriangleMesh]:
    """One primitive as a TriangleMesh in its node's space (``None`` for points and lines)."""
    where = f"meshes[{mesh_index}].primitives[{p}]"
    mode = primitive.mode if primitive.mode is not None else TRIANGLES
    if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN):
        warnings.warn(f"{reader.path}: {where}: points and lines are not rendered; skipped", stacklevel=4)
        return None
    attributes = primitive.attributes
    attribute = (lambda name: attributes.get(name)) if isinstance(attributes, dict) else \
        (lambda name: getattr(attributes, name, None))
    if attributes is None or attribute("POSITION") is None:
        reader.fail(f"{where}.attributes", "has no POSITION")
    positions = reader.accessor(attribute("POSITION"), f"{where}.attributes.POSITION")
    if positions.shape[1] != 3:
        reader.fail(f"{where}.attributes.POSITION", "must be VEC3")
    positions = positions.astype(np.float64)
    if not np.all(np.isfinite(positions)):
        reader.fail(f"{where}.attributes.POSITION", "holds a value that is not finite")
    if primitive.indices is not None:
        indices = reader.accessor(primitive.indices, f"{where}.indices")
        if indices.shape[1] != 1 or indices.dtype.kind != "u":
            reader.fail(f"{where}.indices", "must be unsigned integer scalars")
        indices = indices.reshape(-1).astype(np.int64)
        if len(indices) and int(indices.max()) >= len(positions):
            reader.fail(f"{where}.indices", f"an index is out of range ({len(positions)} vertices)")
    else:
        indices = np.arange(len(positions), dtype=np.int64)
    faces = _triangle_indices(indices, mode)
    normals = uvs = None
    if attribute("NORMAL") is not None:
        normals = reader.accessor(attribute("NORMAL"), f"{where}.attributes.NORMAL").astype(np.float64)
        if normals.shape != positions.shape or not np.all(np.isfinite(normals)):
            reader.fail(f"{where}.attributes.NORMAL", "must be finite VEC3, one per vertex")
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        if np.any(length == 0):
            normals = None      # a zero normal: compute them all from the faces
        else:
            normals = normals / length
    if attribute("TEXCOORD_0") is not None:
        uvs = reader.accessor(attribute("TEXCOORD_0"), f"{where}.attributes.TEXCOORD_0").astype(np.float64)
        if uvs.shape != (len(positions), 2) or not np.all(np.isfinite(uvs)):
            reader.fail(f"{where}.attributes.TEXCOORD_0", "must be finite VEC2, one per vertex")
        uvs[:, 1] = 1.0 - uvs[:, 1]     # glTF's v runs down the image, OpenGL's up
    return TriangleMesh(positions, faces.astype(np.int32), normals, uvs,
                        np.full(len(faces), material_slot, np.int32), [], f"mesh{mesh_index}")


def _visible(material: Material) -> bool:
    """False for a MASK material whose untextured alpha is below its cutoff (nothing of it is there)."""
    description = material.metallic_roughness
    return not (description is not None and description.alpha_mode == "MASK"
                and description.base_color_texture is None and description.alpha < description.alpha_cutoff)


def _merge(parts: list[TriangleMesh], materials: list[Material], name: str) -> Optional[TriangleMesh]:
    """One mesh of world-space parts (normals computed for the parts without them)."""
    if not parts:
        return None
    offsets = np.cumsum([0] + [len(part.positions) for part in parts])
    positions = np.concatenate([part.positions for part in parts])
    faces = np.concatenate([part.faces + offset for part, offset in zip(parts, offsets[:-1])])
    normals = np.concatenate([part.vertex_normals() for part in parts])
    uvs = None
    if all(part.uvs is not None for part in parts):
        uvs = np.concatenate([part.uvs for part in parts])
    elif any(part.uvs is not None for part in parts):
        uvs = np.concatenate([part.uvs if part.uvs is not None else np.zeros((len(part.positions), 2))
                              for part in parts])
    face_materials = np.concatenate([part.face_materials for part in parts])
    return TriangleMesh(positions, faces, normals, uvs, face_materials, materials, name)


# --- lights and cameras -----------------------------------------------------------------------

def _number(value, default, where: str, path, low=None, positive=False):
    value = default if value is None else value
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise InputError(path, where, "must be a finite number")
    if (low is not None and value < low) or (positive and value <= 0):
        raise InputError(path, where, "must be > 0" if positive else f"must be >= {low}")
    return float(value)


def punctual_light(light: dict, where: str, path, matrix: np.ndarray = np.eye(4)):
    """A KHR_lights_punctual light placed by a node's world ``matrix`` (``None`` for an unknown type).

    Colour c and intensity I (candela for point and spot lights, lux for directional ones)
    give L_diff = L_spec = c I / π, so the path tracer's intensity (irradiance) π L_diff is
    c I; the local model's diffuse term K_diff L_diff cos θ d is then Lambert's (K_diff/π) c I cos θ d.
    """
    if not isinstance(light, dict):
        raise InputError(path, where, "must be an object")
    kind = light.get("type")
    if kind is None:
        raise InputError(path, f"{where}.type", "is missing")
    colour = np.asarray(light.get("color", (1.0, 1.0, 1.0)), dtype=object)
    if colour.shape != (3,) or not all(isinstance(c, (int, float)) and 0 <= c <= 1 for c in colour):
        raise InputError(path, f"{where}.color", "needs 3 numbers in [0, 1]")
    intensity = _number(light.get("intensity"), 1.0, f"{where}.intensity", path, low=0.0)
    if kind == "spot" and not isinstance(light.get("spot"), dict):
        raise InputError(path, f"{where}.spot", "a spot light needs its spot object")
    if kind not in ("directional", "point", "spot"):
        warnings.warn(f"{path}: {where}.type: unknown light type; ignored", stacklevel=3)
        return None
    L = tuple(float(c) * intensity / UNIT_BRIDGE_FACTOR for c in colour)
    colours = dict(ambient=(0.0, 0.0, 0.0), diffuse=L, specular=L)
    position = matrix[:3, 3]
    direction = matrix[:3, :3] @ np.array([0.0, 0.0, -1.0])
    if np.linalg.norm(direction) == 0:
        raise InputError(path, where, "its node's matrix collapses the light's direction")
    direction = direction / np.linalg.norm(direction)
    if kind == "directional":
        return DirectionalLight(direction=tuple(direction), **colours)
    range_ = math.inf
    if light.get("range") is not None:
        range_ = _number(light["range"], None, f"{where}.range", path, positive=True)
    falloff = dict(distance_falloff="windowed", range=range_)
    if kind == "point":
        return PointLight(position=tuple(position), **falloff, **colours)
    spot = light["spot"]
    inner = _number(spot.get("innerConeAngle"), DEFAULT_INNER_CONE, f"{where}.spot.innerConeAngle", path, low=0.0)
    outer = _number(spot.get("outerConeAngle"), DEFAULT_OUTER_CONE, f"{where}.spot.outerConeAngle", path)
    if not (0.0 <= inner < outer <= math.pi / 2):
        raise InputError(path, f"{where}.spot", "needs 0 <= innerConeAngle < outerConeAngle <= pi/2")
    return SpotLight(position=tuple(position), direction=tuple(direction), spot_cutoff=math.degrees(outer),
                     cone_falloff="smooth", inner_cone=math.degrees(inner), **falloff, **colours)


def _light_array(reader: _Reader) -> list:
    """The KHR_lights_punctual array of light objects, checked (empty without the extension)."""
    extensions = reader.document.extensions or {}
    if "KHR_lights_punctual" not in extensions:
        return []
    root = extensions["KHR_lights_punctual"]
    where = "extensions.KHR_lights_punctual.lights"
    if not isinstance(root, dict) or "lights" not in root:
        reader.fail(where, "is missing")
    lights = root["lights"]
    if not isinstance(lights, list) or not lights:
        reader.fail(where, "must be a non-empty array")
    return lights


def gltf_camera(reader: _Reader, index: int, matrix: np.ndarray) -> Camera:
    """Camera ``index`` at a node's world ``matrix``: it looks down the node's −z with +y up."""
    where = f"cameras[{index}]"
    camera = reader.item("cameras", index, where)
    position = matrix[:3, 3]
    forward, up = matrix[:3, :3] @ np.array([0.0, 0.0, -1.0]), matrix[:3, :3] @ np.array([0.0, 1.0, 0.0])
    common = dict(position=tuple(position), look_at=tuple(position + forward), up=tuple(up))
    try:
        if camera.type == "orthographic" and camera.orthographic is not None:
            o = camera.orthographic
            xmag = _number(o.xmag, None, f"{where}.orthographic.xmag", reader.path)
            ymag = _number(o.ymag, None, f"{where}.orthographic.ymag", reader.path)
            if xmag == 0 or ymag == 0:
                reader.fail(f"{where}.orthographic", "xmag and ymag must not be 0")
            width = max(1, round(DEFAULT_IMAGE_HEIGHT * abs(xmag / ymag)))
            return Camera(**common, width=width, height=DEFAULT_IMAGE_HEIGHT, projection="orthographic",
                          view_height=2.0 * abs(ymag))
        if camera.type == "perspective" and camera.perspective is not None:
            p = camera.perspective
            yfov = _number(p.yfov, None, f"{where}.perspective.yfov", reader.path, positive=True)
            aspect = p.aspectRatio
            width = DEFAULT_IMAGE_HEIGHT if aspect is None else max(1, round(DEFAULT_IMAGE_HEIGHT * _number(
                aspect, None, f"{where}.perspective.aspectRatio", reader.path, positive=True)))
            return Camera(**common, fov=math.degrees(yfov), width=width, height=DEFAULT_IMAGE_HEIGHT)
    except ValueError as error:
        raise InputError(reader.path, where, str(error)) from None
    reader.fail(f"{where}.type", "must be perspective or orthographic, with its object")


def framing_camera(mesh: Optional[TriangleMesh]) -> Camera:
    """A camera on +z that sees the whole mesh (for a file without cameras)."""
    if mesh is None or len(mesh.positions) == 0:
        return Camera()
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    centre, radius = (low + high) / 2.0, max(float(np.linalg.norm(high - low)) / 2.0, 1e-6)
    distance = FRAMING_MARGIN * radius / math.sin(math.radians(DEFAULT_FOV) / 2.0)
    return Camera(position=tuple(centre + (0.0, 0.0, distance)), look_at=tuple(centre), fov=DEFAULT_FOV)


# --- the whole file ---------------------------------------------------------------------

def read_gltf(path, root=None, textures: Optional[TextureCache] = None) -> GltfScene:
    """Map a glTF file onto inei's descriptions (:class:`GltfScene`); its images are decoded
    through ``textures`` (a new cache by default).

    Raises
    ------
    InputError
        ``file: json-path: problem`` for an unreadable or malformed file, a reference out of
        range, a cyclic node graph, a missing buffer or image, or a required extension that
        inei lacks; with ``root``, a buffer or image outside it.
    """
    path = Path(path)
    document, binary = _document(path)
    reader = _Reader(path, document, binary, root, textures)
    asset = document.asset
    if asset is None or not str(asset.version or "").startswith("2."):
        reader.fail("asset.version", "only glTF 2.0 is supported")
    unsupported = sorted(set(document.extensionsRequired or []) - SUPPORTED_EXTENSIONS)
    if unsupported:
        reader.fail("extensionsRequired", f"inei does not support {', '.join(unsupported)}")
    light_objects = _light_array(reader)
    descriptions = [punctual_light(light, f"extensions.KHR_lights_punctual.lights[{i}]", path)
                    for i, light in enumerate(light_objects)]
    materials: dict[int, int] = {}
    material_list: list[Material] = []

    def material_slot(key: int) -> int:
        if key not in materials:
            materials[key] = len(material_list)
            material_list.append(gltf_material(reader, key) if key >= 0 else
                                 material_from_metallic_roughness(DEFAULT_MATERIAL, name="default"))
        return materials[key]

    # Every mesh is read and checked, placed or not; a placed one is transformed per node.
    meshes: list[list[TriangleMesh]] = []
    for m, mesh in enumerate(document.meshes or []):
        parts = []
        for p, primitive in enumerate(mesh.primitives or []):
            part = _primitive(reader, m, p, primitive, 0)     # the geometry first, then its material
            slot = material_slot(primitive.material if primitive.material is not None else -1)
            if part is not None and len(part.faces) and _visible(material_list[slot]):
                part = replace(part, face_materials=np.full(len(part.faces), slot, np.int32),
                               normals=part.vertex_normals())
                parts.append(part)
        meshes.append(parts)
    for index, node in enumerate(document.nodes or []):
        placed = (node.extensions or {}).get("KHR_lights_punctual")
        if placed is not None:
            light_index = placed.get("light") if isinstance(placed, dict) else None
            where = f"nodes[{index}].extensions.KHR_lights_punctual.light"
            if light_index is None:
                reader.fail(where, "is missing")
            if not isinstance(light_index, int) or not 0 <= light_index < len(light_objects):
                reader.fail(where, f"light {light_index!r} does not exist ({len(light_objects)} defined)")
    world_parts: list[TriangleMesh] = []
    lights, camera = [], None
    for index, world in world_nodes(reader):
        node = document.nodes[index]
        where = f"nodes[{index}]"
        if node.mesh is not None:
            reader.item("meshes", node.mesh, f"{where}.mesh")
            world_parts.extend(part.transformed(world) for part in meshes[node.mesh])
        if node.camera is not None and camera is None:
            camera = gltf_camera(reader, node.camera, world)
        placed = (node.extensions or {}).get("KHR_lights_punctual")
        if placed is not None:
            light_index = placed["light"]
            light = punctual_light(light_objects[light_index], f"extensions.KHR_lights_punctual.lights[{light_index}]",
                                   path, world)
            if light is not None:
                lights.append(light)
    return GltfScene(mesh=_merge(world_parts, material_list, path.stem), lights=lights, camera=camera,
                     light_descriptions=descriptions)


def load_gltf(path, strict_materials: bool = False, root=None, textures: Optional[TextureCache] = None) -> TriangleMesh:
    """The triangles of a glTF file's default scene as one world-space mesh (the mesh loader).

    Lights and cameras are left out: an inei scene that names the file as an object brings
    its own. ``strict_materials`` is accepted for the loader registry (glTF materials are
    always checked).
    """
    scene = read_gltf(path, root, textures)
    if scene.mesh is None:
        raise InputError(path, "meshes", "the default scene has no triangles")
    return scene.mesh


def load_gltf_scene(path, root=None) -> Scene:
    """A glTF file as a whole inei scene: its triangles, placed lights and first camera.

    Without a camera, one on +z frames the model; without lights, a headlight (a white
    directional light along the camera's view) lights it. Render settings are the
    defaults, with two-sided lighting when any material is doubleSided.
    """
    path = Path(path)
    gltf = read_gltf(path, root)
    mesh = gltf.mesh.without_degenerate_faces() if gltf.mesh is not None else None
    objects = [SceneObject(mesh=mesh, name=mesh.name)] if mesh is not None and len(mesh.faces) else []
    materials = {m.name: m for m in (gltf.mesh.materials if gltf.mesh is not None else [])}
    double_sided = any(m.metallic_roughness is not None and m.metallic_roughness.double_sided
                       for m in materials.values())
    camera = gltf.camera or framing_camera(gltf.mesh)
    lights = gltf.lights or [DirectionalLight(direction=tuple(-camera.basis()[2]))]
    return Scene(camera=camera, settings=RenderSettings(two_sided=double_sided), lights=lights, objects=objects, materials=materials, path=path, title=path.stem)
