"""The one place batch jobs read scene files, and the scene keys a job may change.

A job changes a scene by dotted keys into the scene file's tables: ``camera.position``,
``render.spp``, ``materials.red.shininess``, ``lights.0.direction``, ``objects.1.material``.
The key's table must be in the scene (a material, light or object the file has), except
``camera`` and ``render``, whose tables every scene has; the key itself is checked by the
scene schema when the variant is built, like a key written in the scene file.

Each process reads a scene file once (:func:`scene_description` keeps it, until the file
changes) and builds a variant per item from it.
"""
from __future__ import annotations

import copy
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Optional

from .. import api
from ..errors import InputError

if TYPE_CHECKING:
    from ..api import Scene

TABLES_EVERY_SCENE_HAS = ("camera", "render")
DESCRIPTIONS_KEPT = 32


class MissingKey(ValueError):
    """A key whose table is not in the scene; the message says which part is missing."""


@lru_cache(maxsize=DESCRIPTIONS_KEPT)
def _read_description(path: str, modified_ns: int, size: int) -> dict:
    return api.scene_description(path)


def scene_description(path) -> dict:
    """What the scene file at ``path`` sets (see :func:`inei.api.scene_description`), read once per process."""
    path = Path(path)
    try:
        stat = path.stat()
    except OSError:
        raise InputError(path, "scene", "file not found") from None
    return _read_description(str(path), stat.st_mtime_ns, stat.st_size)


def set_key(description: dict, key: str, value) -> None:
    """Set the dotted ``key`` of a scene description to ``value``, in place; :class:`MissingKey` if its table is not there."""
    parts = key.split(".")
    if not key or any(not part for part in parts):
        raise MissingKey(f"'{key}' is not a dotted scene key such as materials.red.shininess")
    node = description
    for depth, part in enumerate(parts):
        walked = ".".join(parts[:depth + 1])
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit():
                raise MissingKey(f"{'.'.join(parts[:depth])} is a list: '{part}' must be an index")
            if int(part) >= len(node):
                raise MissingKey(f"the scene has no {walked} (it has {len(node)})")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
                continue
            if part not in node:
                if depth > 0 or part not in TABLES_EVERY_SCENE_HAS:
                    raise MissingKey(f"the scene has no {walked}")
                node[part] = {}
            node = node[part]
        else:
            raise MissingKey(f"{'.'.join(parts[:depth])} is a value, not a table")


def changed_description(path, changes: Mapping[str, object]) -> dict:
    """A copy of the scene file's description with ``changes`` (dotted key → value) made."""
    description = copy.deepcopy(scene_description(path))
    for key, value in changes.items():
        set_key(description, key, value)
    return description


def load_item_scene(path, changes: Optional[Mapping[str, object]] = None, root=None) -> "Scene":
    """The scene file at ``path`` with ``changes`` made: the one function batch jobs load scenes with.

    Problems are :class:`InputError` lines naming the scene file and the field.
    """
    return load_item_scene_and_description(path, changes, root)[0]


def load_item_scene_and_description(path, changes: Optional[Mapping[str, object]] = None,
                                    root=None) -> tuple["Scene", dict]:
    """:func:`load_item_scene`, and the changed description it was built from (for the item's metadata).

    With ``root`` (a job's), the scene file and every file it names must lie inside it.
    """
    from ..io.inputs import resolve_inside

    path = Path(path)
    resolve_inside(root, path, path, "scene")
    try:
        description = changed_description(path, changes or {})
    except MissingKey as error:
        raise InputError(path, None, str(error)) from None
    return api.scene_from_description(description, path, root), description
