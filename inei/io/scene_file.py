"""Reading scene files: TOML text -> validated :class:`~inei.scene.schema.SceneSpec`."""
from __future__ import annotations

import tomllib
from pathlib import Path

from pydantic import ValidationError

from ..errors import InputError
from ..scene.schema import SceneSpec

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
