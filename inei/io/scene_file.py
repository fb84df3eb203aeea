"""Reading scene files: TOML text -> validated :class:`~inei.scene.schema.SceneSpec` -> built scene.

Scene building itself reads no files: :class:`SceneFolder` gives it the meshes and environment
maps a scene names, relative to the scene file's folder.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from pydantic import ValidationError

from ..errors import InputError
from ..geometry.mesh import TriangleMesh
from ..scene.build import Scene, build_scene
from ..scene.schema import SceneSpec
from .envmap import read_envmap
from .meshes import load_mesh
from .textures import TextureCache

# pydantic appends the union member's tag to the location; these are not field names.
_UNION_TAGS = {"directional", "point", "spot", "rect", "disk", "sphere", "sky", "gradient_sky", "sun", "envmap",
               "tuple[float, float, float]", "float", "literal['constant','inverse','physical']"}


def _location(loc: tuple) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif str(part).lower().replace(" ", "") in _UNION_TAGS or str(part).startswith(("function-", "tuple[", "literal[")):
            continue
        else:
            text += ("." if text else "") + str(part)
    return text or "scene"


def validation_error_line(path, error: ValidationError) -> InputError:
    """The first problem of a pydantic error as one ``file: field: problem`` line."""
    first = error.errors()[0]
    message = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        message = "unknown key"
    return InputError(path, _location(first["loc"]), message)


def read_scene_spec(path) -> SceneSpec:
    """Parse and validate a TOML scene file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, "scene", "file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(path, "scene", f"cannot read: {error}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(path, "toml", str(error)) from None
    try:
        return SceneSpec.model_validate(data)
    except ValidationError as error:
        raise validation_error_line(path, error) from None


class SceneFolder:
    """The files a scene names, read relative to its folder (:class:`inei.scene.build.Resources`)."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.textures = TextureCache(strict=True)  # each image decoded once, however many meshes use it

    def mesh(self, path: str) -> TriangleMesh:
        mesh_path = self.folder / path
        if not mesh_path.is_file():
            raise InputError(None, None, f"file not found: {path}")
        return load_mesh(mesh_path, strict_materials=True, textures=self.textures)

    def environment_map(self, path: str):
        map_path = self.folder / path
        if not map_path.is_file():
            raise InputError(None, "path", f"environment map not found: {map_path}")
        try:
            return str(map_path), read_envmap(str(map_path))
        except InputError as error:
            raise InputError(None, "path", f"{map_path}: {error.problem}") from None


def load_scene(path) -> Scene:
    """Read, validate and build a TOML scene file."""
    path = Path(path)
    return build_scene(read_scene_spec(path), SceneFolder(path.parent), path)
