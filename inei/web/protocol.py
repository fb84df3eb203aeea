"""The messages a page sends, validated and bounded before anything acts on them.

A page sends JSON text messages, each an object with a ``type`` (below) and an optional
``seq``, a number the page chooses: every frame names the last ``seq`` it shows, so the page
can tell how long an input took to reach the screen. The server answers with JSON text
(``state``, ``explain``, ``error``, ``scenes``) and with binary messages: a 4-byte
little-endian header length, the JSON header, then the payload (a frame's RGB pixels, row by row, which the page paints opaque; a
downloaded file's bytes).

Every bound is in :class:`Bounds`; a message over a bound, malformed, or of an unknown type
is answered with one ``error`` line and changes nothing.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from ..errors import InputError


@dataclass(frozen=True)
class Bounds:
    """What one page may ask of the server."""

    max_resolution: int = 2048
    """Pixels along either side of the image."""
    max_local_spp: int = 16
    """Samples per pixel of the local model (antialiasing: visibility is kept for each)."""
    max_progressive_spp: int = 4096
    """Samples per pixel the path, Whitted and ao views refine to."""
    max_lights: int = 32
    max_message_bytes: int = 64 * 1024
    max_sessions: int = 32
    """Pages served at once."""
    max_pending_messages: int = 256
    """Messages of one page held while a frame renders; beyond them its socket is not read until the next step."""


MAX_KEY_CHARS = 64
MAX_PATH_CHARS = 1024
MAX_TEXT_VALUE_CHARS = 64
MAX_OFFSET = 1e5
"""Largest pointer movement (pixels) or pixel coordinate a message may carry."""

Offset = Annotated[float, Field(ge=-MAX_OFFSET, le=MAX_OFFSET, allow_inf_nan=False)]
Index = Annotated[int, Field(ge=0, le=10**6)]
Key = Union[Annotated[str, Field(max_length=MAX_KEY_CHARS)], Index]
Number = Union[Annotated[int, Field(ge=-2**53, le=2**53)], Annotated[float, Field(allow_inf_nan=False)]]
Scalar = Union[bool, Number, Annotated[str, Field(max_length=MAX_TEXT_VALUE_CHARS)]]
Value = Union[None, Scalar, Annotated[list[Number], Field(max_length=3)]]


class Message(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    seq: int = Field(0, ge=0, le=2**53)


class Open(Message):
    """Open a scene file of the served folder, optionally as a gallery entry's image (its label)."""

    type: Literal["open"]
    scene: Annotated[str, Field(min_length=1, max_length=MAX_PATH_CHARS)]
    entry: Optional[Annotated[str, Field(max_length=256)]] = None


class Set(Message):
    """Set one key of the scene's description: ``path`` such as ``["lights", 0, "diffuse"]``;
    ``None`` removes the key (its default applies)."""

    type: Literal["set"]
    path: Annotated[list[Key], Field(min_length=2, max_length=3)]
    value: Value = None


class AddLight(Message):
    type: Literal["add_light"]
    kind: Literal["point", "directional", "spot"] = "point"


class RemoveLight(Message):
    type: Literal["remove_light"]
    index: Index


class SwitchLight(Message):
    """Turn a light on or off (an off light is left out of the render and of the downloaded scene)."""

    type: Literal["switch_light"]
    index: Index
    on: bool


VIEW_MODES = ("beauty", "ambient", "diffuse", "specular", "light", "emission", "spot", "attenuation")
SPLITS = ("none", "specular", "convention", "integrator")


class View(Message):
    """What the image shows: a term view (``light`` picks the light of the per-light views) and a split."""

    type: Literal["view"]
    mode: Literal[VIEW_MODES] = "beauty"
    light: Index = 0
    split: Literal[SPLITS] = "none"
    denoise: bool = False


class CameraMove(Message):
    """Orbit about the look-at point, pan, or zoom, by a pointer movement in pixels."""

    type: Literal["camera"]
    op: Literal["orbit", "pan", "zoom"]
    dx: Offset = 0.0
    dy: Offset = 0.0


class MoveLight(Message):
    """Move a point or spot light to under pixel (x, y), at its present depth from the camera."""

    type: Literal["move_light"]
    index: Index
    x: Offset
    y: Offset


class Explain(Message):
    type: Literal["explain"]
    x: Index
    y: Index


class Download(Message):
    type: Literal["download"]
    format: Literal["png", "exr", "toml"]


class Reset(Message):
    """Back to the scene file as it is on disk."""

    type: Literal["reset"]


ClientMessage = Annotated[Union[Open, Set, AddLight, RemoveLight, SwitchLight, View, CameraMove, MoveLight, Explain,
                                Download, Reset], Field(discriminator="type")]
_MESSAGE = TypeAdapter(ClientMessage)


def parse_message(data: Union[str, bytes, None], bounds: Bounds) -> Message:
    """One page message, validated.

    Raises
    ------
    InputError
        ``(None, "message", problem)`` for a message that is too long, not JSON, or not one of the types.
    """
    if data is None or isinstance(data, bytes):
        raise InputError(None, "message", "send JSON text messages")
    if len(data) > bounds.max_message_bytes:
        raise InputError(None, "message", f"{len(data)} characters, over the limit of {bounds.max_message_bytes}")
    try:
        raw = json.loads(data)
    except (ValueError, RecursionError):
        raise InputError(None, "message", "not JSON") from None
    try:
        return _MESSAGE.validate_python(raw)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(part) for part in first["loc"][1:] if not str(part).startswith(("function", "list[")))
        problem = first["msg"].removeprefix("Value error, ")[:200]
        raise InputError(None, f"message.{where}" if where else "message", problem) from None
