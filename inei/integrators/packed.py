"""A built scene as the flat arrays the compiled integrators read.

:func:`pack_scene` merges every object's world-space triangles, builds the BVH
or the Embree scene (:mod:`inei.geometry.embree`, the default when Embree is installed;
``INEI_RAY_BACKEND=numba`` or ``backend="numba"`` picks numba's own BVH), reorders
per-triangle attributes into the tracer's triangle order,
packs the materials into one :class:`~inei.materials.MaterialTable` and the lights into one :class:`~inei.lights.LightTable`:
the path tracer's emitters first, then the local lights (unit bridge), then one mesh light per
emissive (object, material) pair. Packing is cached per scene geometry, so re-rendering a scene
with other settings does not rebuild the BVH.
"""
from __future__ import annotations

import os
import weakref
from collections import namedtuple
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import InputError
from ..geometry import embree
from ..geometry.bvh import BVH, BVHArrays, NODE_DTYPE
from ..geometry.merge import merge_objects
from ..geometry.topology import subsurface_problem
from ..lights import LightTable, MeshEmitter, pack_lights
from ..materials import MaterialTable, pack_materials
from .hit_textures import EMISSION, NORMAL, HitTextures, pack_hit_textures, triangle_tangents, triangle_uvs

RAY_OFFSET_SCALE = 1e-5     # ray origins leave surfaces by this × (1 + max |coordinate|)
RAY_BACKENDS = ("embree", "numba")

SurfaceArrays = namedtuple("SurfaceArrays", ["material", "light", "normals", "geometric_normals", "uvs", "tangents"])
SurfaceArrays.__doc__ = """Per triangle, in the tracer's triangle order.

material : (T,) int32
    Row of the material table.
light : (T,) int32
    Mesh light (a row of the light table) of an emissive triangle, −1 otherwise.
normals : (T, 3, 3) float32
    Unit shading normals at the three corners.
geometric_normals : (T, 3) float32
    Unit normals e1 × e2 / |e1 × e2| (the winding's front side).
uvs : (T, 3, 2) float64
    Texture coordinates at the three corners (no rows when no material has a texture).
tangents : (T, 3, 4) float64
    Tangents with handedness at the three corners (no rows when no material has a normal map).
"""


def default_backend() -> str:
    """``$INEI_RAY_BACKEND`` if set, else Embree when it loads, else numba's BVH."""
    chosen = os.environ.get("INEI_RAY_BACKEND")
    if chosen:
        if chosen not in RAY_BACKENDS:
            raise ValueError(f"INEI_RAY_BACKEND must be one of {RAY_BACKENDS}, got {chosen!r}")
        return chosen
    return "embree" if embree.available() else "numba"


class TriangleTracer:
    """Triangles in attribute order with whichever structure answers ray queries.

    Also holds what depends on the geometry alone, so that re-rendering with other
    materials, lights or settings repacks only those: per-triangle corner normals,
    geometric normals, areas, materials and objects in the tracer's order.
    """

    def __init__(self, geometry, backend: str):
        positions, faces = geometry.positions, geometry.faces
        if backend == "numba":
            bvh = BVH.build(positions, faces)
            self.arrays, self.order, self.embree_scene = bvh.arrays, bvh.primitive_index, None
        elif backend == "embree":
            order = np.arange(len(faces), dtype=np.int64)
            corners = np.asarray(positions, np.float64)[faces]      # v0, e1 = v1 − v0, e2 = v2 − v0 per face
            triangles = np.ascontiguousarray(np.stack([corners[:, 0], corners[:, 1] - corners[:, 0],
                                                       corners[:, 2] - corners[:, 0]], axis=1), NODE_DTYPE)
            bounds = np.zeros((1, 2, 3), NODE_DTYPE)
            self.arrays = BVHArrays(bounds, np.zeros(1, np.int32), np.zeros(1, np.int32), triangles)
            self.order = order
            self.embree_scene = embree.EmbreeScene.build(positions, faces)
        else:
            raise ValueError(f"backend must be one of {RAY_BACKENDS}, got {backend!r}")
        self.backend = backend
        order = self.order
        self.face_material = geometry.face_materials[order].astype(np.int32)
        self.face_object = geometry.face_objects[order]
        self.corner_normals = (np.ascontiguousarray(geometry.normals[geometry.faces[order]], np.float32)
                               if len(order) else np.zeros((0, 3, 3), np.float32))
        self.geometric_normals = geometric_normals(self.arrays.triangles)
        self.areas = _triangle_areas(self.arrays.triangles)
        self.extent = float(np.abs(positions).max()) if len(positions) else 1.0

    def kernel_tracer(self):
        """The tracer tuple the kernels take (:class:`~inei.integrators.kernels.EmbreeTracer` or ``BVHTracer``)."""
        from .kernels import BVHTracer, EmbreeTracer

        if self.embree_scene is not None:
            intersect, occlude = embree.query_functions()
            return EmbreeTracer(self.embree_scene.handle, intersect, occlude)
        return BVHTracer(*self.arrays)


@dataclass
class PackedScene:
    """Everything a compiled integrator needs, as arrays."""

    tracer: object
    triangles: np.ndarray
    surfaces: SurfaceArrays
    materials: MaterialTable
    textures: HitTextures
    lights: LightTable
    camera: np.ndarray
    scene_scale: float
    triangle_count: int


def camera_array(camera) -> np.ndarray:
    """(13,) float64: eye, right × half width, up × half height, forward, and 1 for an orthographic
    camera (0: perspective); the half extents are :attr:`Camera.half_extent` (see Camera.ray_directions)."""
    right, up, backward = camera.basis()
    half_width, half_height = camera.half_extent
    return np.concatenate([camera.position, right * half_width, up * half_height, -backward,
                           [1.0 if camera.orthographic else 0.0]]).astype(np.float64)


_GEOMETRY_CACHE: dict = {}


def _geometry_key(scene):
    return tuple((id(o.mesh), id(o.mesh.positions), id(o.mesh.faces), id(o.mesh.normals),
                  id(o.mesh.face_materials), tuple(id(m) for m in o.mesh.materials)) for o in scene.objects)


def _packed_geometry(scene, backend: str):
    """(merged geometry, TriangleTracer) of the scene's objects, cached while the meshes live."""
    key = (backend, _geometry_key(scene))
    cached = _GEOMETRY_CACHE.get(key)
    if cached is not None:
        refs, geometry, bvh = cached
        if all(r() is not None for r in refs):
            return geometry, bvh
    for index, scene_object in enumerate(scene.objects):
        problem = subsurface_problem(scene_object.mesh)
        if problem:
            raise InputError(str(scene.path) if scene.path else None, f"objects[{index}]", problem)
    geometry = merge_objects(scene.objects)
    bvh = TriangleTracer(geometry, backend)
    refs = [weakref.ref(o.mesh.positions) for o in scene.objects]
    _GEOMETRY_CACHE.clear()  # keep one scene's geometry: big meshes are big
    _GEOMETRY_CACHE[key] = (refs, geometry, bvh)
    return geometry, bvh


def pack_scene(scene, backend: Optional[str] = None) -> PackedScene:
    """Pack a :class:`~inei.scene.build.Scene` for the compiled integrators."""
    geometry, bvh = _packed_geometry(scene, backend or default_backend())
    order = bvh.order
    materials = pack_materials(geometry.materials, scene.settings.specular)
    textures = pack_hit_textures(geometry.materials)
    face_material = bvh.face_material

    # Emissive (object, material) pairs become mesh lights; textured emission is found by BSDF sampling only
    front_rows = len(geometry.materials)
    emissive_rows = np.flatnonzero(np.any(materials.emission[:front_rows] > 0, axis=1)
                                   & (textures.slot_texture[:front_rows, EMISSION] < 0))
    first_mesh_light = len(scene.emitters) + len(scene.lights)
    triangle_light = np.full(len(order), -1, np.int32)
    mesh_lights = []
    if len(emissive_rows):
        areas_all, objects = bvh.areas, bvh.face_object
        for row in emissive_rows:
            for obj in np.unique(objects[face_material == row]):
                triangles = np.flatnonzero((face_material == row) & (objects == obj) & (areas_all > 0))
                if len(triangles) == 0:
                    continue
                triangle_light[triangles] = first_mesh_light + len(mesh_lights)
                mesh_lights.append(MeshEmitter(triangles, areas_all[triangles],
                                               tuple(materials.emission[row])))
    lights = pack_lights([*scene.emitters, *scene.lights, *mesh_lights])

    extent = max(bvh.extent, float(np.abs(scene.camera.position).max()))
    textured = textures.textured.any()
    uvs = triangle_uvs(geometry, order) if textured else np.zeros((0, 3, 2))
    tangents = triangle_tangents(geometry, order) if (textures.slot_texture[:, NORMAL] >= 0).any() else \
        np.zeros((0, 3, 4))
    surfaces = SurfaceArrays(face_material, triangle_light, bvh.corner_normals, bvh.geometric_normals, uvs, tangents)
    return PackedScene(tracer=bvh.kernel_tracer(), triangles=bvh.arrays.triangles, surfaces=surfaces,
                       materials=materials, textures=textures, lights=lights, camera=camera_array(scene.camera),
                       scene_scale=RAY_OFFSET_SCALE * (1.0 + extent), triangle_count=len(order))


def geometric_normals(triangles: np.ndarray) -> np.ndarray:
    """(T, 3) float32 unit normals e1 × e2 / |e1 × e2| of v0/e1/e2 triangles (zero for degenerate ones)."""
    cross = np.cross(triangles[:, 1].astype(np.float64), triangles[:, 2].astype(np.float64))
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    return np.ascontiguousarray(np.divide(cross, length, out=np.zeros_like(cross), where=length > 0), np.float32)


def _triangle_areas(triangles: np.ndarray) -> np.ndarray:
    e1 = triangles[:, 1].astype(np.float64)
    e2 = triangles[:, 2].astype(np.float64)
    return 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
