"""Writing a scene as glTF 2.0 (``.glb`` or ``.gltf`` with an embedded buffer) with KHR_lights_punctual.

The inverse of :mod:`inei.io.gltf`'s mapping, as far as glTF can say it (``docs/gltf.md``
lists what is lost): objects become meshes (one primitive per material), materials become
metallic-roughness ones (their own description when they came from glTF; otherwise
baseColor = K_diff, metallic 0, and the roughness whose Blinn exponent is K_shi), the
directional, point and spot lights become KHR_lights_punctual lights, and the camera a
perspective or orthographic camera. Written atomically through :func:`inei.io.files.atomic_write`.
"""
from __future__ import annotations

import base64
import math
import warnings
from pathlib import Path

import numpy as np

from ..lights import DirectionalLight, PointLight, SpotLight
from ..lights.colours import UNIT_BRIDGE_FACTOR
from ..materials import Material, MetallicRoughness
from ..materials.metallic_roughness import MIN_ALPHA
from ..scene.build import Scene
from .files import atomic_write

FLOAT, UNSIGNED_INT = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
# Near plane of a written perspective camera (scene units): glTF requires one.
CAMERA_ZNEAR = 0.01


def roughness_for_shininess(shininess: float) -> float:
    """ρ whose Blinn exponent 2/α² − 2 (α = ρ²) is K_shi: the inverse of the loader's rule."""
    alpha = math.sqrt(2.0 / (max(shininess, 0.0) + 2.0))
    return min(max(math.sqrt(max(alpha, MIN_ALPHA)), 0.0), 1.0)


def metallic_roughness_of(material: Material) -> MetallicRoughness:
    """A classic material as glTF's: its own description, or K_diff, metallic 0 and the matching roughness."""
    if material.metallic_roughness is not None:
        return material.metallic_roughness
    return MetallicRoughness(base_color=tuple(min(c, 1.0) for c in material.diffuse), metallic=0.0,
                             roughness=roughness_for_shininess(material.shininess), emissive=material.emission)


def _rotation_matrix_to_quaternion(matrix: np.ndarray) -> list[float]:
    """(x, y, z, w) of a 3×3 rotation."""
    m = matrix
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0, m[1, 0] - m[0, 1])
    return [x, y, z, w]


def _looking_along(direction) -> list[float]:
    """The rotation that turns a node's −z into ``direction``."""
    backward = -np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([0.0, 1.0, 0.0]) if abs(backward[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    right = np.cross(helper, backward)
    right /= np.linalg.norm(right)
    up = np.cross(backward, right)
    return _rotation_matrix_to_quaternion(np.stack([right, up, backward], axis=1))


def _light(light) -> dict:
    """A KHR_lights_punctual light of a directional, point or spot light (colour × intensity = π L_diff)."""
    power = UNIT_BRIDGE_FACTOR * np.asarray(light.diffuse, float)
    intensity = float(power.max())
    colour = (power / intensity).tolist() if intensity > 0 else [1.0, 1.0, 1.0]
    entry = {"color": colour, "intensity": intensity}
    if isinstance(light, DirectionalLight):
        return {"type": "directional", **entry}
    if light.distance_falloff == "windowed":
        if not math.isinf(light.range):
            entry["range"] = light.range
    elif tuple(light.attenuation) != (0.0, 0.0, 1.0):
        warnings.warn(f"the lecture's attenuation {tuple(light.attenuation)} has no glTF equivalent; "
                      "written as the inverse-square law", stacklevel=3)
    if isinstance(light, PointLight):
        return {"type": "point", **entry}
    outer = min(light.spot_cutoff, 90.0)
    inner = light.inner_cone if light.cone_falloff == "smooth" else 0.0
    if light.cone_falloff != "smooth" and light.spot_exponent > 0:
        warnings.warn("a spot exponent has no glTF equivalent; written as a smooth cone from 0 to the cutoff",
                      stacklevel=3)
    return {"type": "spot", **entry, "spot": {"innerConeAngle": math.radians(inner),
                                              "outerConeAngle": math.radians(max(outer, 1e-3))}}


def _camera(camera) -> dict:
    if camera.orthographic:
        return {"type": "orthographic", "orthographic": {"xmag": camera.view_height / 2 * camera.aspect,
                                                         "ymag": camera.view_height / 2, "znear": 0.0,
                                                         "zfar": 1e6}}
    return {"type": "perspective", "perspective": {"yfov": math.radians(camera.fov), "aspectRatio": camera.aspect,
                                                   "znear": CAMERA_ZNEAR}}


class _Buffer:
    """One growing binary buffer with its views and accessors."""

    def __init__(self):
        self.data = bytearray()
        self.views, self.accessors = [], []

    def add(self, array: np.ndarray, kind: str, component: int, target: int, bounds: bool = False) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        raw = np.ascontiguousarray(array).tobytes()
        self.views.append({"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw), "target": target})
        self.data.extend(raw)
        accessor = {"bufferView": len(self.views) - 1, "componentType": component, "count": len(array), "type": kind}
        if bounds:
            accessor["min"], accessor["max"] = array.min(axis=0).tolist(), array.max(axis=0).tolist()
        self.accessors.append(accessor)
        return len(self.accessors) - 1


def scene_document(scene: Scene) -> tuple[dict, bytes]:
    """(glTF JSON as a dict, its one binary buffer) of a built scene."""
    buffer = _Buffer()
    materials, material_index, meshes, nodes = [], {}, [], []

    def material_of(material: Material) -> int:
        if id(material) not in material_index:
            m = metallic_roughness_of(material)
            entry = {"name": material.name or f"material{len(materials)}",
                     "pbrMetallicRoughness": {"baseColorFactor": list(m.base_color) + [m.alpha],
                                              "metallicFactor": m.metallic, "roughnessFactor": m.roughness},
                     "doubleSided": m.double_sided}
            strength = max(m.emissive) if max(m.emissive) > 1 else 1.0
            if max(m.emissive) > 0:
                entry["emissiveFactor"] = [c / strength for c in m.emissive]
            if strength > 1:
                entry["extensions"] = {"KHR_materials_emissive_strength": {"emissiveStrength": strength}}
            if m.alpha_mode != "OPAQUE":
                entry["alphaMode"], entry["alphaCutoff"] = m.alpha_mode, m.alpha_cutoff
            material_index[id(material)] = len(materials)
            materials.append(entry)
        return material_index[id(material)]

    for scene_object in scene.objects:
        mesh = scene_object.mesh
        positions = buffer.add(mesh.positions.astype(np.float32), "VEC3", FLOAT, ARRAY_BUFFER, bounds=True)
        attributes = {"POSITION": positions,
                      "NORMAL": buffer.add(mesh.vertex_normals().astype(np.float32), "VEC3", FLOAT, ARRAY_BUFFER)}
        if mesh.uvs is not None:
            flipped = np.column_stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]])    # glTF's v runs down the image
            attributes["TEXCOORD_0"] = buffer.add(flipped.astype(np.float32), "VEC2", FLOAT, ARRAY_BUFFER)
        primitives = []
        for slot in np.unique(mesh.face_materials):
            faces = mesh.faces[mesh.face_materials == slot].astype(np.uint32).reshape(-1)
            primitives.append({"attributes": attributes, "material": material_of(mesh.materials[slot]),
                               "indices": buffer.add(faces, "SCALAR", UNSIGNED_INT, ELEMENT_ARRAY_BUFFER)})
        meshes.append({"name": scene_object.name, "primitives": primitives})
        nodes.append({"name": scene_object.name, "mesh": len(meshes) - 1})
    lights = []
    for light in scene.lights:
        lights.append(_light(light))
        node = {"extensions": {"KHR_lights_punctual": {"light": len(lights) - 1}}}
        if not isinstance(light, DirectionalLight):
            node["translation"] = list(light.position)
        if not isinstance(light, PointLight):
            node["rotation"] = _looking_along(light.direction)
        nodes.append(node)
    if scene.emitters:
        warnings.warn("area and sky lights have no glTF equivalent; left out", stacklevel=2)
    camera = scene.camera
    right, up, backward = camera.basis()
    nodes.append({"name": "camera", "camera": 0, "translation": list(camera.position),
                  "rotation": _rotation_matrix_to_quaternion(np.stack([right, up, backward], axis=1))})
    document = {"asset": {"version": "2.0", "generator": "inei convert"}, "scene": 0,
                "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes, "meshes": meshes,
                "materials": materials, "cameras": [_camera(camera)], "accessors": buffer.accessors,
                "bufferViews": buffer.views, "buffers": [{"byteLength": len(buffer.data)}]}
    if lights:
        document["extensionsUsed"] = ["KHR_lights_punctual"]
        document["extensions"] = {"KHR_lights_punctual": {"lights": lights}}
    if any("extensions" in m for m in materials):
        document.setdefault("extensionsUsed", []).append("KHR_materials_emissive_strength")
    for key in ("meshes", "materials", "accessors", "bufferViews"):
        if not document[key]:
            del document[key]
    return document, bytes(buffer.data)


def write_gltf(scene: Scene, path) -> Path:
    """Write ``scene`` as ``.glb`` (one binary chunk) or ``.gltf`` (the buffer as a data URI)."""
    import pygltflib

    path = Path(path)
    document, data = scene_document(scene)
    if path.suffix.lower() == ".gltf":
        document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
        gltf = pygltflib.GLTF2.from_dict(document)
    else:
        gltf = pygltflib.GLTF2.from_dict(document)
        gltf.set_binary_blob(data)
    with atomic_write(path) as temp:
        if path.suffix.lower() == ".gltf":
            gltf.save_json(str(temp))
        else:
            gltf.save_binary(str(temp))
    return path
