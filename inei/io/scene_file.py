"""Reading scene files: TOML text -> validated :class:`~inei.scene.schema.SceneSpec` -> built scene.

Scene building itself reads no files: :class:`SceneFolder` gives it the meshes and environment
maps a scene names, relative to the scene file's folder.

Bounds before parsing: a scene file is at most :data:`~inei.io.inputs.SCENE_FILE_MAX_BYTES`
of UTF-8 (a byte-order mark is skipped), and arrays and inline tables nest at most
:data:`MAX_TOML_NESTING` deep (``tomllib`` recurses once per level, so a deeper file would
end in a ``RecursionError``). With ``root`` given, the scene file and every file it names
must resolve inside that folder (:func:`~inei.io.inputs.resolve_inside`).
"""
from __future__ import annotations

import codecs
import os
import re
import tomllib
from pathlib import Path
from typing import Optional

from pydantic import ValidationError

from ..errors import InputError
from ..geometry.mesh import TriangleMesh
from ..scene.build import Scene, build_scene
from ..scene.schema import SceneSpec
from .envmap import read_envmap
from .inputs import MAX_QUOTED, SCENE_FILE_MAX_BYTES, read_input_bytes, resolve_inside
from .meshes import load_mesh
from .textures import TextureCache

_TOML_POSITION = re.compile(r"\(at (?:line \d+, column \d+|end of document)\)$")
MAX_TOML_NESTING = 32
"""Deepest nesting of ``[`` and ``{`` (arrays, inline tables, table headers) a scene may use."""

# What the nesting scan skips or counts: strings (multi-line first), comments, brackets.
_TOML_TOKENS = re.compile(r'''"""(?:[^\\]|\\.)*?"""|\'\'\'.*?\'\'\'|"(?:[^"\\\n]|\\.)*"|'[^'\n]*'|#[^\n]*|[\[\]{}]''',
                          re.DOTALL)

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
            text += ("." if text else "") + str(part)[:MAX_QUOTED]
    return text or "scene"


def validation_error_line(path, error: ValidationError) -> InputError:
    """The first problem of a pydantic error as one ``file: field: problem`` line."""
    first = error.errors()[0]
    message = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        message = "unknown key"
    return InputError(path, _location(first["loc"]), message)


def toml_nesting(text: str, limit: int = MAX_TOML_NESTING) -> Optional[int]:
    """The line where ``[``/``{`` nesting first passes ``limit``, or ``None`` (strings and comments skipped)."""
    depth = 0
    for match in _TOML_TOKENS.finditer(text):
        token = match.group()
        if token in "[{":
            depth += 1
            if depth > limit:
                return text.count("\n", 0, match.start()) + 1
        elif token in "]}":
            depth = max(depth - 1, 0)
    return None


def _toml_problem(error: tomllib.TOMLDecodeError) -> str:
    """tomllib's message, with any key or character it quotes cut short, and its position."""
    message = (str(error).splitlines() or ["invalid TOML"])[0]
    position = _TOML_POSITION.search(message)
    if position is None or position.start() <= 2 * MAX_QUOTED:
        return message[:3 * MAX_QUOTED]
    return message[:MAX_QUOTED].rstrip() + "… " + position.group()


def read_scene_text(path, what: str = "scene") -> str:
    """A scene (or job) file's text: bounded in size, UTF-8 with or without a byte-order mark."""
    data = read_input_bytes(path, what, max_bytes=SCENE_FILE_MAX_BYTES)
    try:
        return data.removeprefix(codecs.BOM_UTF8).decode("utf-8")
    except UnicodeDecodeError as error:
        raise InputError(path, what, f"not UTF-8 text (byte {error.start})") from None


def read_toml(path, what: str = "scene") -> dict:
    """A TOML file's tables, read within the scene files' limits (size, nesting, UTF-8)."""
    path = Path(path)
    text = read_scene_text(path, what)
    deep = toml_nesting(text)
    if deep is not None:
        raise InputError(path, "toml", f"line {deep}: arrays and tables nest deeper than {MAX_TOML_NESTING} levels")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(path, "toml", _toml_problem(error)) from None
    except RecursionError:  # a guard: the nesting scan should have refused the file
        raise InputError(path, "toml", "nested too deeply") from None


def read_scene_spec(path) -> SceneSpec:
    """Parse and validate a TOML scene file."""
    path = Path(path)
    data = read_toml(path)
    if not data:
        raise InputError(path, "scene", "the file is empty (a scene needs at least one [[objects]] table)")
    try:
        return SceneSpec.model_validate(data)
    except ValidationError as error:
        raise validation_error_line(path, error) from None


class SceneFolder:
    """The files a scene names, read relative to its folder (:class:`inei.scene.build.Resources`).

    Parameters
    ----------
    folder : path-like
        The scene file's folder; relative names resolve against it.
    root : path-like, optional
        Every file named (and every file those name: MTL libraries) must resolve inside
        ``root``, symlinks followed; ``None`` allows any path.
    """

    def __init__(self, folder, root: Optional[os.PathLike | str] = None):
        self.folder = Path(folder)
        self.textures = TextureCache(strict=True)  # each image decoded once, however many meshes use it
        self.root = root

    def _resolve(self, path: str, field: Optional[str]) -> Path:
        return resolve_inside(self.root, self.folder / path, None, field, written=path)

    def mesh(self, path: str) -> TriangleMesh:
        mesh_path = self._resolve(path, None)
        if not mesh_path.is_file():
            raise InputError(None, None, f"file not found: {path}")
        return load_mesh(mesh_path, strict_materials=True, textures=self.textures, root=self.root)

    def environment_map(self, path: str):
        map_path = self._resolve(path, "path")
        if not map_path.is_file():
            raise InputError(None, "path", f"environment map not found: {map_path}")
        try:
            return str(map_path), read_envmap(str(map_path))
        except InputError as error:
            raise InputError(None, "path", f"{map_path}: {error.problem}") from None


GLTF_SUFFIXES = (".gltf", ".glb")


def load_scene(path, root: Optional[os.PathLike | str] = None) -> Scene:
    """Read, validate and build a TOML scene file, or map a glTF file (``.gltf``, ``.glb``) onto a scene.

    With ``root``, the scene file and everything it names must resolve inside ``root``
    (for scenes that come from other people); ``None`` (the CLI) allows any path.
    """
    path = Path(path)
    resolve_inside(root, path, path, "scene")
    if path.suffix.lower() in GLTF_SUFFIXES:
        from .gltf import load_gltf_scene

        return load_gltf_scene(path, root=root)
    return build_scene(read_scene_spec(path), SceneFolder(path.parent, root), path)
