"""Scene description -> scene: materials, lights, world-space meshes and render settings."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional, Protocol

import numpy as np

from ..camera import Camera
from ..errors import InputError
from ..geometry.mesh import TriangleMesh
from ..lights import (DirectionalLight, DiskLight, EnvironmentMap, GradientSky, LocalLight, PointLight, RectLight,
                      SphereLight, SpotLight, SunLight, UniformSky)
from ..materials import Material, Subsurface
from . import schema


class Resources(Protocol):
    """Where scene building gets the files a scene refers to (meshes, environment maps).

    Scene building does no file I/O itself: :mod:`inei.io.scene_file` passes one that reads
    files relative to the scene file's folder. Paths are as written in the scene; a problem
    raises :class:`~inei.errors.InputError` whose field is the key that named the file.
    """

    def mesh(self, path: str) -> TriangleMesh:
        """The mesh file at ``path``, with its own materials."""

    def environment_map(self, path: str) -> tuple[str, np.ndarray]:
        """(where it was found, the (H, W, 3) float32 linear radiance image) of the map at ``path``."""


@dataclass(frozen=True)
class RenderSettings:
    """How to render: the ``[render]`` table, after overrides."""

    integrator: str = "local"
    specular: Optional[str] = None
    convention: str = "lecture"
    shading: str = "phong"
    spp: int = 1
    global_ambient: tuple = (0.0, 0.0, 0.0)
    background: tuple = (0.0, 0.0, 0.0)
    local_viewer: bool = True
    two_sided: bool = False
    clamp: Optional[bool] = None
    separate_specular: bool = False
    encoding: str = "auto"
    max_depth: int = 8
    seed: int = 0
    sampling: str = "uniform"   # "adaptive": the spp budget shared out by noise (inei.integrators.adaptive)
    ao_distance: float = 1.0
    blinn_match: str = "none"  # Blinn-Phong's K_shi as written, 4×, or fitted to Phong's (inei.shading.matching)

    def __post_init__(self):
        for colour in ("global_ambient", "background"):  # a grey number or an RGB triple
            object.__setattr__(self, colour, _rgb(getattr(self, colour)))

    @property
    def png_encoding(self) -> str:
        """'clamp' for the local model (OpenGL-like framebuffer values), 'srgb' for the others."""
        if self.encoding != "auto":
            return self.encoding
        return "clamp" if self.integrator == "local" else "srgb"


@dataclass
class SceneObject:
    """One object: its world-space mesh and how its normals are used.

    A mesh without materials (a bare primitive) is given the default ``Material()``.
    """

    mesh: TriangleMesh
    smooth: bool = True
    name: str = ""

    def __post_init__(self):
        if not self.mesh.materials:
            self.mesh = replace(self.mesh, materials=[Material()])


@dataclass
class Scene:
    """A built scene: everything a renderer needs, in world space."""

    camera: Camera
    settings: RenderSettings
    lights: list = field(default_factory=list)      # DirectionalLight, PointLight, SpotLight
    emitters: list = field(default_factory=list)    # area and sky lights (path tracer)
    objects: list = field(default_factory=list)
    materials: dict = field(default_factory=dict)
    path: Optional[Path] = None
    title: str = ""
    description: str = ""
    given_settings: frozenset = frozenset()   # the [render] keys the scene file set

    def with_settings(self, **changes) -> "Scene":
        """A copy whose render settings have ``changes``."""
        return replace(self, settings=replace(self.settings, **changes))


def _rgb(value) -> tuple[float, float, float]:
    array = np.broadcast_to(np.asarray(value, dtype=float), (3,))
    return (float(array[0]), float(array[1]), float(array[2]))


def build_material(name: str, spec: schema.MaterialSpec, specs: dict, file, seen=()) -> Material:
    back = None
    if spec.back is not None:
        if spec.back not in specs:
            raise InputError(file, f"materials.{name}.back", f"unknown material {spec.back!r}")
        if spec.back in seen or spec.back == name:
            raise InputError(file, f"materials.{name}.back", "back materials must not refer back")
        back = build_material(spec.back, specs[spec.back], specs, file, seen + (name,))
    subsurface = None
    if spec.subsurface is not None:
        s = spec.subsurface
        if s.sigma_s is not None or s.sigma_a is not None:
            sigma_s = np.broadcast_to(np.asarray(s.sigma_s or 0.0, float), (3,))
            sigma_a = np.broadcast_to(np.asarray(s.sigma_a or 0.0, float), (3,))
            sigma_t = sigma_s + sigma_a
            if np.any(sigma_t <= 0):
                raise InputError(file, f"materials.{name}.subsurface", "sigma_s + sigma_a must be > 0")
            albedo, mean_free_path = tuple(sigma_s / sigma_t), tuple(1.0 / sigma_t)
        else:
            albedo = _rgb(s.albedo if s.albedo is not None else 0.8)
            mean_free_path = _rgb(s.mean_free_path if s.mean_free_path is not None else 0.1)
        try:
            subsurface = Subsurface(albedo=albedo, mean_free_path=mean_free_path, anisotropy=s.anisotropy)
        except InputError as error:
            raise InputError(file, f"materials.{name}.subsurface.{error.field}", error.problem) from None
    return Material(ambient=_rgb(spec.ambient), diffuse=_rgb(spec.diffuse), specular=_rgb(spec.specular),
                    shininess=spec.shininess, emission=_rgb(spec.emission), specular_model=spec.specular_model,
                    back=back, mirror=_rgb(spec.mirror), transmission=_rgb(spec.transmission), ior=spec.ior,
                    subsurface=subsurface, name=name)


def build_local_light(spec) -> LocalLight:
    """A directional, point or spot light from its description (colour × intensity by default)."""
    colour = np.asarray(_rgb(spec.color)) * spec.intensity
    diffuse = _rgb(spec.diffuse) if spec.diffuse is not None else tuple(colour)
    specular = _rgb(spec.specular) if spec.specular is not None else tuple(colour)
    colours = dict(ambient=_rgb(spec.ambient), diffuse=diffuse, specular=specular)
    if spec.type == "directional":
        return DirectionalLight(direction=spec.direction, **colours)
    falloff = dict(attenuation=spec.attenuation, distance_falloff=spec.distance_falloff,
                   range=spec.range if spec.range is not None else math.inf)
    if spec.type == "point":
        return PointLight(position=spec.position, **falloff, **colours)
    return SpotLight(position=spec.position, direction=spec.direction, spot_exponent=spec.spot_exponent,
                     spot_cutoff=spec.spot_cutoff, cone_falloff=spec.cone_falloff, inner_cone=spec.inner_cone,
                     **falloff, **colours)


def _scaled(colour, intensity: float) -> tuple:
    return tuple(np.asarray(_rgb(colour)) * intensity)


def _sun(spec) -> SunLight:
    radiance = spec.radiance if spec.irradiance is None else SunLight.radiance_for_irradiance(
        _rgb(spec.irradiance), spec.angular_diameter)
    return SunLight(spec.direction, spec.angular_diameter, _scaled(radiance, spec.intensity))


def _environment_map(spec, resources: Resources) -> EnvironmentMap:
    source, image = resources.environment_map(spec.path)
    return EnvironmentMap(source, spec.intensity, spec.rotation, image)


# The path tracer's lights, by the ``type`` of their ``[[lights]]`` entry.
EMITTER_BUILDERS = {
    "rect": lambda spec, resources: RectLight(spec.position, spec.normal, tuple(spec.size),
                                             _scaled(spec.radiance, spec.intensity), spec.two_sided),
    "disk": lambda spec, resources: DiskLight(spec.position, spec.normal, spec.radius,
                                             _scaled(spec.radiance, spec.intensity)),
    "sphere": lambda spec, resources: SphereLight(spec.position, spec.radius, _scaled(spec.radiance, spec.intensity)),
    "sky": lambda spec, resources: UniformSky(_scaled(spec.radiance, spec.intensity)),
    "gradient_sky": lambda spec, resources: GradientSky(_scaled(spec.zenith, spec.intensity),
                                                       _scaled(spec.horizon, spec.intensity),
                                                       _scaled(spec.ground, spec.intensity), spec.up),
    "sun": lambda spec, resources: _sun(spec),
    "envmap": _environment_map,
}


def build_emitter(spec, resources: Resources, file, field_name: str):
    """The path-tracer light of a ``[[lights]]`` entry that is not a local light.

    Raises
    ------
    InputError
        ``(file, field, problem)``: zero area, negative radiance, a missing or corrupt
        environment map.
    """
    builder = EMITTER_BUILDERS.get(spec.type)
    if builder is None:
        raise InputError(file, f"{field_name}.type", f"unknown light type {spec.type!r}")
    try:
        return builder(spec, resources)
    except InputError as error:   # a description's own check names the parameter, not the file
        raise InputError(file, f"{field_name}.{error.field}" if error.field else field_name, error.problem) from None


def object_matrix(spec: schema.ObjectSpec) -> np.ndarray:
    """4×4 object-to-world matrix: scale, then rotate about x, y, z (degrees), then translate."""
    scale = np.broadcast_to(np.asarray(spec.scale, float), (3,))
    rx, ry, rz = (math.radians(a) for a in spec.rotate)
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    rotate_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rotate_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rotate_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    matrix = np.eye(4)
    matrix[:3, :3] = rotate_z @ rotate_y @ rotate_x @ np.diag(scale)
    matrix[:3, 3] = spec.translate
    return matrix


def build_primitive(spec: schema.ObjectSpec) -> TriangleMesh:
    from ..geometry import primitives

    if spec.primitive == "sphere":
        options = {k: v for k, v in (("radius", spec.radius), ("segments", spec.segments), ("rings", spec.rings))
                   if v is not None}
        return primitives.sphere(**options)
    if spec.primitive == "plane":
        options = {}
        if spec.size is not None:
            size = spec.size if isinstance(spec.size, tuple) else (spec.size, spec.size)
            options["size"] = (float(size[0]), float(size[-1]))  # (x, z); a 3-vector's y is ignored
        if spec.subdivisions is not None:
            options["subdivisions"] = spec.subdivisions
        return primitives.plane(**options)
    if spec.primitive == "box":
        options = {}
        if spec.size is not None:
            if isinstance(spec.size, tuple) and len(spec.size) != 3:
                raise InputError(None, "size", "a box size needs 3 components")
            options["size"] = tuple(float(c) for c in np.broadcast_to(np.asarray(spec.size, float), (3,)))
        return primitives.box(**options)
    options = {"subdivisions": spec.subdivisions} if spec.subdivisions is not None else {}
    return primitives.teapot(**options)


def flat_normals(mesh: TriangleMesh) -> TriangleMesh:
    """Unshare vertices so every face carries its own geometric normal."""
    corners = mesh.faces.reshape(-1)
    positions = mesh.positions[corners]
    normals = np.repeat(mesh.face_normals, 3, axis=0)
    uvs = mesh.uvs[corners] if mesh.uvs is not None else None
    tangents = mesh.tangents[corners] if mesh.tangents is not None else None
    faces = np.arange(len(corners), dtype=np.int32).reshape(-1, 3)
    return TriangleMesh(positions, faces, normals, uvs, mesh.face_materials, list(mesh.materials), mesh.name,
                        tangents)


def replaced_materials(own: list, replacements: dict, materials: dict, file, field_name: str) -> list:
    """A mesh's own materials, those named in ``replacements`` (mesh material → scene material) replaced."""
    names = [material.name for material in own]
    for mesh_name, scene_name in replacements.items():
        if mesh_name not in names:
            raise InputError(file, f"{field_name}.{mesh_name[:40]}",
                             f"the mesh has no material of that name (it has {len(names)}: {', '.join(names)[:200]})")
        if scene_name not in materials:
            raise InputError(file, f"{field_name}.{mesh_name[:40]}", f"unknown material {scene_name[:40]!r}")
    return [materials[replacements[m.name]] if m.name in replacements else m for m in own]


def build_object(index: int, spec: schema.ObjectSpec, materials: dict, resources: Resources, file) -> SceneObject:
    field_name = f"objects[{index}]"
    if spec.mesh is not None:
        try:
            mesh = resources.mesh(spec.mesh)
        except InputError as error:
            if error.file is not None:   # a problem inside the mesh file: its own line
                raise
            raise InputError(file, f"{field_name}.mesh", error.problem) from None
        name = spec.name or Path(spec.mesh).stem
    else:
        try:
            mesh = build_primitive(spec)
        except InputError as error:   # a primitive's own check names its parameter
            raise InputError(file, f"{field_name}.{error.field}", error.problem) from None
        name = spec.name or spec.primitive
    if spec.materials:
        mesh = replace(mesh, materials=replaced_materials(mesh.materials, spec.materials, materials, file,
                                                          f"{field_name}.materials"))
    if spec.material is not None:
        if spec.material not in materials:
            raise InputError(file, f"{field_name}.material", f"unknown material {spec.material!r}")
        mesh = TriangleMesh(mesh.positions, mesh.faces, mesh.normals, mesh.uvs, None,
                            [materials[spec.material]], name, mesh.tangents)
    mesh = mesh.without_degenerate_faces()
    if len(mesh.faces) == 0:
        raise InputError(file, f"{field_name}.mesh", "mesh has no faces")
    mesh = mesh.transformed(object_matrix(spec))
    if mesh.normals is None:
        mesh.normals = mesh.vertex_normals()
    smooth = spec.normals == "smooth"
    if not smooth:
        mesh = flat_normals(mesh)
    mesh.name = name
    return SceneObject(mesh=mesh, smooth=smooth, name=name)


def build_settings(render: schema.RenderSpec) -> RenderSettings:
    """The render settings of a ``[render]`` table."""
    return RenderSettings(
        integrator=render.integrator, specular=render.specular, convention=render.convention,
        shading=render.shading, spp=render.spp, global_ambient=_rgb(render.global_ambient),
        background=_rgb(render.background), local_viewer=render.local_viewer, two_sided=render.two_sided,
        clamp=render.clamp, separate_specular=render.separate_specular, encoding=render.encoding,
        max_depth=render.max_depth, seed=render.seed, sampling=render.sampling, ao_distance=render.ao_distance,
        blinn_match=render.blinn_match)


def build_camera(c: schema.CameraSpec, file) -> Camera:
    """The camera of a ``[camera]`` table."""
    try:
        return Camera(c.position, c.look_at, c.up, c.fov, c.resolution[0], c.resolution[1], c.projection,
                      c.view_height)
    except ValueError as error:
        raise InputError(file, "camera", str(error)) from None


def build_lights(specs, resources: Resources, file) -> tuple[list, list]:
    """(local lights, path-tracer emitters) of the ``[[lights]]`` tables, in their order."""
    lights, emitters = [], []
    for index, light in enumerate(specs):
        if light.type in ("directional", "point", "spot"):
            try:
                lights.append(build_local_light(light))
            except InputError as error:   # a description's own check names the parameter, not the file
                raise InputError(file, f"lights[{index}].{error.field}", error.problem) from None
        else:
            emitters.append(build_emitter(light, resources, file, f"lights[{index}]"))
    return lights, emitters


def build_scene(spec: schema.SceneSpec, resources: Resources, path: Optional[Path] = None) -> Scene:
    """Build a :class:`Scene` from a validated description.

    ``resources`` provides the files the scene names; ``path`` is the scene file, for messages.
    """
    file = str(path) if path is not None else "<scene>"
    materials = {name: build_material(name, m, spec.materials, file) for name, m in spec.materials.items()}
    settings = build_settings(spec.render)
    camera = build_camera(spec.camera, file)
    lights, emitters = build_lights(spec.lights, resources, file)
    objects = [build_object(i, o, materials, resources, file) for i, o in enumerate(spec.objects)]
    from ..geometry.topology import subsurface_problem

    for index, scene_object in enumerate(objects):
        problem = subsurface_problem(scene_object.mesh)   # a random walk needs a closed boundary
        if problem:
            raise InputError(file, f"objects[{index}]", problem)
    return Scene(camera=camera, settings=settings, lights=lights, emitters=emitters, objects=objects,
                 materials=materials, path=Path(path) if path is not None else None,
                 given_settings=frozenset(spec.render.model_fields_set),
                 title=spec.title or "", description=spec.description or "")
