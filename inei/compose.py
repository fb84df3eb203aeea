"""Scenes written in Python: the classes behind ``inei.Scene``, ``inei.Camera`` and the shapes.

A :class:`Scene` is a scene description, the same one a TOML file gives: ``to_dict()`` has
the file's keys, ``to_toml()`` writes them, and :func:`load_dict` reads them through the
scene file's own pydantic schema (:mod:`inei.scene.schema`), so a dict, a file and these
classes are checked alike and build alike (:func:`inei.scene.build.build_scene`). Lights and
materials are the renderer's own classes (``inei.PointLight``, ``inei.Material``, ...).

>>> import inei
>>> scene = inei.Scene(camera=inei.Camera.look_at((0, 1, 5), (0, 0, 0), resolution=(32, 32)))
>>> red = inei.Material(diffuse=(0.8, 0.1, 0.1), specular=0.5, shininess=32, name="red")
>>> scene = scene.add(inei.Sphere(material=red), inei.PointLight(position=(2, 2, 4)))
>>> sorted(scene.to_dict())
['camera', 'lights', 'materials', 'objects']
"""
from __future__ import annotations

import math
import os
from dataclasses import fields
from pathlib import Path
from typing import Optional, Union

import numpy as np
from pydantic import BaseModel, ValidationError

from .errors import InputError
from .io.scene_file import SceneFolder, validation_error_line
from .lights import (DirectionalLight, DiskLight, EnvironmentMap, GradientSky, PointLight, RectLight, SphereLight,
                     SpotLight, SunLight, UniformSky)
from .materials import Material
from .scene import build, schema

# Each light class, the ``type`` of its ``[[lights]]`` table and that table's schema.
LIGHT_TYPES = {
    DirectionalLight: ("directional", schema.DirectionalLightSpec), PointLight: ("point", schema.PointLightSpec),
    SpotLight: ("spot", schema.SpotLightSpec), RectLight: ("rect", schema.RectLightSpec),
    DiskLight: ("disk", schema.DiskLightSpec), SphereLight: ("sphere", schema.SphereLightSpec),
    UniformSky: ("sky", schema.SkyLightSpec), GradientSky: ("gradient_sky", schema.GradientSkySpec),
    SunLight: ("sun", schema.SunLightSpec), EnvironmentMap: ("envmap", schema.EnvironmentMapSpec),
}
FILE_KEYS = {"objects": "mesh", "lights": "path"}
"""The keys of ``[[objects]]`` and ``[[lights]]`` tables that name files (relative to the scene's folder)."""
FRAME_MARGIN = 1.1
"""How much larger than the objects' extent :meth:`Scene.frame` makes the view."""


def _plain(value):
    """Description values as TOML takes them: tuples of floats, no NumPy types, no infinities."""
    if isinstance(value, (np.ndarray, tuple, list)):
        return tuple(_plain(item) for item in value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def _checked(model: type[BaseModel], keys: dict, where: Optional[str]) -> dict:
    """``keys`` validated by a schema model: the keys given, as the model holds them."""
    try:
        return model.model_validate(keys).model_dump(exclude_unset=True)
    except ValidationError as error:
        line = validation_error_line(None, error)
        raise InputError(None, f"{where}.{line.field}" if where else line.field, line.problem) from None


class Camera:
    """The ``[camera]`` table: ``position``, ``look_at``, ``up``, ``fov`` (vertical, degrees), ``resolution``,
    ``projection`` and ``view_height``, with the scene file's defaults and checks."""

    def __init__(self, **keys):
        self.keys = _checked(schema.CameraSpec, keys, "camera")

    @classmethod
    def look_at(cls, position, target, up=(0.0, 1.0, 0.0), **keys) -> "Camera":
        """A camera at ``position`` looking at ``target``; ``keys`` are the other camera keys (``fov``, ...)."""
        return cls(position=_plain(position), look_at=_plain(target), up=_plain(up), **keys)

    def get(self, key: str):
        """A key's value, the schema's default where not given."""
        return getattr(schema.CameraSpec.model_validate(self.keys), key)

    def __repr__(self):
        return f"Camera({', '.join(f'{k}={v!r}' for k, v in self.keys.items())})"


class Shape:
    """An ``[[objects]]`` table: a built-in primitive or a mesh file, its material and its placement.

    ``material`` is an ``inei.Material`` (added to the scene's materials by its name), the
    name of one of ``scene.materials``, or ``None`` for the mesh's own materials. The
    placement keys are ``translate``, ``rotate`` (degrees about x, then y, then z), ``scale``,
    ``normals`` (``"smooth"`` or ``"flat"``) and ``name``.
    """

    PLACEMENT = ("translate", "rotate", "scale", "normals", "name")
    primitive: Optional[str] = None
    options: tuple = ()

    def __init__(self, material: Union[Material, str, None] = None, **keys):
        unknown = set(keys) - set(self.PLACEMENT) - set(self.options)
        if unknown:
            raise InputError(None, sorted(unknown)[0], f"unknown key for {type(self).__name__}")
        self.material = material
        self.keys = _checked(schema.ObjectSpec, {**self._source(), **{k: _plain(v) for k, v in keys.items()}},
                             "object")

    def _source(self) -> dict:
        return {"primitive": self.primitive}

    def __repr__(self):
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.keys.items())})"


class Sphere(Shape):
    """The built-in sphere: radius 1 about the origin, poles on y (``radius``, ``segments``, ``rings``)."""

    primitive, options = "sphere", ("radius", "segments", "rings")


class Plane(Shape):
    """The built-in plane: 2 × 2 in x and z at y = 0, facing +y (``size``, ``subdivisions``)."""

    primitive, options = "plane", ("size", "subdivisions")


class Box(Shape):
    """The built-in box: 2 × 2 × 2 about the origin (``size`` = (x, y, z) or one number)."""

    primitive, options = "box", ("size",)


class Teapot(Shape):
    """The Utah teapot: 6.4 × 3.15 × 4, its base at y = 0 (``subdivisions``)."""

    primitive, options = "teapot", ("subdivisions",)


class Mesh(Shape):
    """A mesh file (OBJ, PLY, glTF, ...) with its own materials unless ``material`` is given."""

    def __init__(self, path: Union[str, os.PathLike], material: Union[Material, str, None] = None, **keys):
        self.path = os.fspath(path)
        super().__init__(material, **keys)

    def _source(self) -> dict:
        return {"mesh": self.path}

    @classmethod
    def from_file(cls, path: Union[str, os.PathLike], material: Union[Material, str, None] = None, **keys) -> "Mesh":
        """The mesh at ``path`` (relative paths: to the scene's folder), read when the scene is built."""
        return cls(path, material, **keys)


def light_description(light) -> dict:
    """A light object as its ``[[lights]]`` table: its class's fields that the table has, defaults left out."""
    if type(light) not in LIGHT_TYPES:
        raise InputError(None, "lights", f"{type(light).__name__} is not a light a scene file can hold")
    kind, model = LIGHT_TYPES[type(light)]
    table = {"type": kind}
    for item in fields(light):
        value = _plain(getattr(light, item.name))
        if item.name in model.model_fields and value != _plain(item.default) and \
                not (isinstance(value, float) and math.isinf(value)):
            table[item.name] = value
    return table


def material_description(material: Material, name_of) -> dict:
    """A material as its ``[materials.NAME]`` table; ``name_of(back)`` names its back material."""
    if material.metallic_roughness is not None:
        raise InputError(None, f"materials.{material.name}", "metallic-roughness materials (glTF) have no "
                                                             "scene-file table")
    default = Material()
    table = {name: _plain(getattr(material, name)) for name in ("ambient", "diffuse", "specular", "shininess",
                                                                "emission", "mirror", "transmission", "ior")
             if getattr(material, name) != getattr(default, name)}
    if material.specular_model is not None:
        table["specular_model"] = material.specular_model
    if material.back is not None:
        table["back"] = name_of(material.back)
    if material.subsurface is not None:
        s = material.subsurface
        table["subsurface"] = {"albedo": _plain(s.albedo), "mean_free_path": _plain(s.mean_free_path),
                               "anisotropy": float(s.anisotropy)}
    return table


class Scene:
    """A scene description built in Python: the camera, ``[render]`` keys, materials, lights and objects.

    Parameters
    ----------
    camera : Camera, optional
        The default camera (at (0, 0, 5) looking at the origin) where not given.
    render : dict, optional
        ``[render]`` keys (``integrator``, ``spp``, ``global_ambient``, ...).
    title, description : str, optional
        The top-level keys of a scene file.
    folder : path-like, optional
        Where relative file names (meshes, environment maps) are read from; the current folder by default.
    root : path-like, optional
        Every file the scene names (and every file those name) must resolve inside this folder,
        as for :func:`inei.load_scene`; ``None`` allows any path.

    ``materials`` (name → ``Material`` or table), ``lights`` and ``objects`` (objects or
    tables as dicts) are plain containers; :meth:`add` fills them.
    """

    def __init__(self, camera: Optional[Camera] = None, render: Optional[dict] = None, *, title: Optional[str] = None,
                 description: Optional[str] = None, folder: Union[str, os.PathLike, None] = None,
                 root: Union[str, os.PathLike, None] = None):
        self.camera = camera if camera is not None else Camera()
        self.render = _checked(schema.RenderSpec, render or {}, "render")
        self.materials: dict = {}
        self.lights: list = []
        self.objects: list = []
        self.title, self.description = title, description
        self.folder = Path(folder) if folder is not None else None
        self.root = root

    def add(self, *parts) -> "Scene":
        """Add shapes, lights and materials (a camera replaces the camera); returns the scene.

        A dict is a table of the scene file: a light's (it has a ``type``, e.g. ``{"type":
        "envmap", "path": "sky.hdr"}``, a light whose file is read when the scene is built) or
        an object's (it has a ``primitive`` or a ``mesh``).
        """
        for part in parts:
            if isinstance(part, dict) and "type" in part:
                self.lights.append(dict(part))
            elif isinstance(part, dict) and ("primitive" in part or "mesh" in part):
                self.objects.append(dict(part))
            elif isinstance(part, Camera):
                self.camera = part
            elif isinstance(part, Shape):
                self.objects.append(part)
            elif isinstance(part, Material):
                self.materials[part.name or f"material_{len(self.materials)}"] = part
            elif type(part) in LIGHT_TYPES:
                self.lights.append(part)
            else:
                raise InputError(None, "add", f"cannot add a {type(part).__name__} to a scene")
        return self

    def to_dict(self) -> dict:
        """The description with a scene file's keys, validated (an ``InputError`` names the first problem)."""
        materials: dict = {}
        names: dict[int, str] = {}   # by identity: one table for a material shared by several objects

        def name_of(material) -> str:
            if isinstance(material, str):
                return material
            if id(material) not in names:
                base = name = material.name or "material"
                suffix = 1
                while name in materials or name in self.materials:   # a name taken by another material
                    name, suffix = f"{base}_{suffix}", suffix + 1
                names[id(material)] = name
                materials[name] = {}   # the name is taken before a back material picks one
                materials[name] = material_description(material, name_of)
            return names[id(material)]

        for name, material in self.materials.items():
            if isinstance(material, Material):
                names[id(material)] = name
        for name, material in self.materials.items():
            materials[name] = material_description(material, name_of) if isinstance(material, Material) else material
        objects = []
        for item in self.objects:
            table = dict(item.keys) if isinstance(item, Shape) else dict(item)
            if isinstance(item, Shape) and item.material is not None:
                table["material"] = name_of(item.material)
            objects.append(table)
        description = {"camera": self.camera.keys, "render": self.render, "materials": materials,
                       "lights": [light_description(x) if type(x) in LIGHT_TYPES else dict(x) for x in self.lights],
                       "objects": objects, "title": self.title, "description": self.description}
        description = {k: v for k, v in description.items() if v not in (None, {}, [])}
        _checked(schema.SceneSpec, description, None)
        return description

    def to_toml(self, path: Union[str, os.PathLike, None] = None) -> str:
        """The description as a TOML scene file; with ``path``, also written there.

        File names are rewritten relative to ``path``'s folder, so that ``inei.load_scene(path)``
        reads the same files and renders the same image.
        """
        import tomli_w

        description = self.to_dict()
        if path is not None:
            target = Path(path).resolve().parent
            for table_name, key in FILE_KEYS.items():
                for table in description.get(table_name, []):
                    if key in table:
                        table[key] = Path(os.path.relpath(self._folder() / table[key], target)).as_posix()
        text = tomli_w.dumps(description)
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def _folder(self) -> Path:
        return (self.folder if self.folder is not None else Path.cwd()).resolve()

    def build(self, path: Union[str, os.PathLike, None] = None) -> build.Scene:
        """The built scene the renderer takes (``inei.render`` calls this for a ``Scene``).

        ``path``: the file the scene stands for, named in messages and in the image's settings.
        """
        spec = schema.SceneSpec.model_validate(self.to_dict())
        return build.build_scene(spec, SceneFolder(self._folder(), self.root), Path(path) if path is not None else None)

    def frame(self, margin: float = FRAME_MARGIN) -> "Scene":
        """Place the camera so that the objects fill the view; returns the scene.

        The camera keeps its viewing direction and its up vector, looks at the centre of the
        objects' bounding box and moves along the view direction until every vertex lies
        inside a view ``margin`` times larger than the image (an orthographic camera instead
        sets its ``view_height``).
        """
        built = self.build()
        if not built.objects:
            raise InputError(None, "objects", "there is nothing to frame")
        positions = np.concatenate([o.mesh.positions for o in built.objects]).astype(float)
        centre = (positions.min(axis=0) + positions.max(axis=0)) / 2
        forward = np.subtract(self.camera.get("look_at"), self.camera.get("position"), dtype=float)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, self.camera.get("up"))
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        # every vertex in the camera's frame: x right, y up, z along the view, from the centre
        x, y, z = ((positions - centre) @ axis for axis in (right, up, forward))
        aspect = built.camera.width / built.camera.height
        keys = dict(self.camera.keys)
        if self.camera.get("projection") == "orthographic":
            keys["view_height"] = max(2 * margin * max(np.abs(y).max(), np.abs(x).max() / aspect), 1e-6)
            distance = float(np.max(-z)) + keys["view_height"]   # every vertex in front of the camera
        else:
            tan_vertical = math.tan(math.radians(self.camera.get("fov")) / 2) / margin
            tan_horizontal = tan_vertical * aspect
            # a vertex at depth distance + z is in view when |x| <= tan_h (distance + z), |y| <= tan_v (distance + z)
            distance = float(np.max(np.maximum(np.abs(x) / tan_horizontal, np.abs(y) / tan_vertical) - z))
            distance = max(distance, 1e-6)
        keys["look_at"] = _plain(centre)
        keys["position"] = _plain(centre - distance * forward)
        self.camera = Camera(**keys)
        return self


def load_dict(description: dict, folder: Union[str, os.PathLike, None] = None) -> Scene:
    """A :class:`Scene` from a dict with a scene file's keys, checked as the file would be.

    ``folder``: where relative file names are read from (the current folder by default).

    Raises
    ------
    InputError
        ``field: problem`` for the first problem, as for a scene file.
    """
    if not isinstance(description, dict):
        raise InputError(None, "scene", f"must be a dict of a scene file's tables, got {type(description).__name__}")
    if not description:
        raise InputError(None, "scene", "the description is empty (a scene needs at least one object)")
    keys = _checked(schema.SceneSpec, description, None)
    scene = Scene(Camera(**keys.get("camera", {})), keys.get("render", {}), title=keys.get("title"),
                  description=keys.get("description"), folder=folder)
    scene.materials = dict(keys.get("materials", {}))
    scene.lights = list(keys.get("lights", []))
    scene.objects = list(keys.get("objects", []))
    return scene
