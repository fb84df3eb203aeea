"""Texture image files -> :class:`~inei.textures.TextureImage`, each decoded once.

Files are read through :func:`~inei.io.inputs.read_input_bytes` (OpenEXR files, which the
OpenEXR package opens itself, are checked by :func:`~inei.io.inputs.check_input_file`), so
they get the same limits as every input, and decoded with Pillow (PNG, JPEG, TGA, BMP and the
rest of its formats,
8 or 16 bits, grey, grey and alpha, RGB, RGBA, palettes), or as OpenEXR. The memory a
texture will take, mipmaps included, is checked with :func:`inei.budget.require` from the
header before its pixels are decoded.

A :class:`TextureCache` decodes each (resolved path, colour space) once: every material,
object and file of a scene that names the same image shares one :class:`TextureImage`.
"""
from __future__ import annotations

import io
import os
import warnings
from pathlib import Path
from typing import Optional

import numpy as np

from ..budget import require
from ..errors import InputError
from ..textures import TextureImage, texture_bytes, texture_image
from .inputs import check_input_file, quoted, read_input_bytes

EXR_SUFFIX = ".exr"


def _pillow_pixels(data: bytes, name: str, file, field: str) -> np.ndarray:
    """Pixels of an image file's bytes, top row first, as (H, W, C) integers."""
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:
                width, height = image.size
                require(texture_bytes(width, height), f"a {width} x {height} texture", file, field)
                if image.mode in ("I;16", "I;16B", "I;16L", "I"):
                    return np.asarray(image, dtype=np.uint16 if image.mode != "I" else np.int32).clip(0, 65535) \
                        .astype(np.uint16)
                if image.mode not in ("L", "LA", "RGB", "RGBA"):
                    has_alpha = "transparency" in image.info or "A" in image.getbands()
                    image = image.convert("RGBA" if has_alpha else "RGB")
                return np.asarray(image)
    except InputError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError,
            Image.DecompressionBombWarning) as error:
        raise InputError(file, field, f"cannot decode texture {quoted(name, keep_end=True)}") from None


def _exr_pixels(path: Path, file, field: str) -> np.ndarray:
    import OpenEXR

    try:
        channels = OpenEXR.File(str(path), separate_channels=True).channels()
    except Exception as error:  # the binding raises plain Exception subclasses
        raise InputError(file, field, f"cannot read OpenEXR texture {quoted(path.name, keep_end=True)}") from None
    names = [name for name in ("R", "G", "B", "A") if name in channels] or (["Y"] if "Y" in channels else [])
    if not names:
        raise InputError(file, field, f"OpenEXR texture {quoted(path.name, keep_end=True)} has no R, G, B or Y channel")
    first = channels[names[0]].pixels
    require(texture_bytes(first.shape[1], first.shape[0]), f"a {first.shape[1]} x {first.shape[0]} texture",
            file, field)
    return np.clip(np.stack([channels[name].pixels for name in names], axis=2).astype(np.float32), 0.0, 1.0)


def decode_texture(data: bytes, colour_space: str, name: str, file=None, field: str = "texture") -> TextureImage:
    """A texture from the bytes of an image file (an embedded glTF image, say).

    ``file`` and ``field`` are named in an InputError (the file that refers to the image).
    """
    return texture_image(_pillow_pixels(data, name, file, field), colour_space, name)


def read_texture(path: str | os.PathLike, colour_space: str, file=None, field: str = "texture") -> TextureImage:
    """Read and decode one texture file (see :func:`decode_texture`); a missing file is an
    InputError naming ``file`` and ``field`` (``file`` defaults to the texture itself)."""
    path = Path(path)
    file = path if file is None else file
    if not path.is_file():
        raise InputError(file, field, f"texture {quoted(path, keep_end=True)} not found" if not path.exists()
                         else f"texture {quoted(path, keep_end=True)} is not a file")
    try:
        if path.suffix.lower() == EXR_SUFFIX:
            check_input_file(path, field)
            return texture_image(_exr_pixels(path, file, field), "linear", str(path))
        data = read_input_bytes(path, field)
    except InputError as error:
        if error.file == path and file != path:
            raise InputError(file, field, f"texture {quoted(path, keep_end=True)}: {error.problem}") from None
        raise
    return decode_texture(data, colour_space, str(path), file, field)


class TextureCache:
    """Decoded textures by (resolved path, colour space), each decoded once and then shared.

    ``strict``: a texture file that a material names but that cannot be read is an
    InputError (what a scene file gets); else a warning, and the material goes without it.
    """

    def __init__(self, strict: bool = False):
        self.strict = strict
        self._images: dict[tuple[str, str], TextureImage] = {}

    def __len__(self) -> int:
        return len(self._images)

    def texture(self, path: str | os.PathLike, colour_space: str, file=None,
                field: str = "texture") -> TextureImage:
        """The decoded texture at ``path`` (read on first use; see :func:`read_texture`)."""
        key = (str(Path(path).resolve()), colour_space)
        if key not in self._images:
            self._images[key] = read_texture(path, colour_space, file, field)
        return self._images[key]

    def embedded(self, key: str, data: bytes, colour_space: str, file=None,
                 field: str = "texture") -> TextureImage:
        """The texture decoded from ``data``, cached under ``key`` (an embedded image's name)."""
        cache_key = (key, colour_space)
        if cache_key not in self._images:
            self._images[cache_key] = decode_texture(data, colour_space, key, file, field)
        return self._images[cache_key]


def cached(cache: Optional[TextureCache]) -> TextureCache:
    """``cache``, or a new one."""
    return TextureCache() if cache is None else cache
