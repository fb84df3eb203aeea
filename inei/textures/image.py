"""Decoded texture images: linear RGBA float32 texels and their mipmaps, built once.

A :class:`TextureImage` is made from the pixels a file reader decoded
(:func:`texture_image`): colour textures are decoded from sRGB to linear, data textures
(roughness, normals, alpha) kept as stored; grey becomes RGB and a missing alpha is 1.
Rows are stored bottom row first, OpenGL's order, so that texel (i, j) lies at
s = (i + ½)/w, t = (j + ½)/h with t up (:mod:`inei.materials.textures` states the
convention). The mipmap chain halves each side down to 1×1 with a 2×2 box filter in linear
space (an odd last row or column is repeated first, so every level averages whole texels).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# sRGB's transfer function (IEC 61966-2-1), decoding: the same as inei.image.srgb_decode,
# which lives in a layer above this one.
SRGB_ENCODED_THRESHOLD = 0.04045
SRGB_LINEAR_SLOPE = 12.92
SRGB_OFFSET = 0.055
SRGB_GAMMA = 2.4
RGBA = 4
TEXEL_BYTES = RGBA * 4                      # one float32 RGBA texel
MIPMAP_OVERHEAD = 4.0 / 3.0                 # 1 + 1/4 + 1/16 + ...: the chain beside level 0
DECODE_OVERHEAD = 3.0                       # the decoder's own arrays while level 0 is made


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """sRGB-encoded [0, 1] values to linear: v/12.92 up to 0.04045, else ((v + 0.055)/1.055)^2.4."""
    v = np.clip(np.asarray(encoded, np.float64), 0.0, 1.0)
    return np.where(v <= SRGB_ENCODED_THRESHOLD, v / SRGB_LINEAR_SLOPE,
                    np.power((v + SRGB_OFFSET) / (1.0 + SRGB_OFFSET), SRGB_GAMMA))


def texture_bytes(width: int, height: int) -> float:
    """The memory a ``width`` × ``height`` texture takes while it is decoded, mipmaps included."""
    return float(width) * float(height) * TEXEL_BYTES * (MIPMAP_OVERHEAD + DECODE_OVERHEAD)


@dataclass(frozen=True, eq=False)
class TextureImage:
    """A decoded texture and its mipmaps.

    Attributes
    ----------
    name : str
        Where it came from, for messages (the key of the reader's cache).
    levels : tuple of (h, w, 4) float32
        Level 0 (the image) first, then each half the size, down to 1×1; linear values,
        bottom row first.
    colour_space : {"srgb", "linear"}
        How the stored values were decoded.
    channels : int
        How many channels the file had: 1 grey, 2 grey and alpha, 3 RGB, 4 RGBA.
    """

    name: str
    levels: tuple
    colour_space: str
    channels: int

    @property
    def width(self) -> int:
        return self.levels[0].shape[1]

    @property
    def height(self) -> int:
        return self.levels[0].shape[0]

    @property
    def has_alpha(self) -> bool:
        return self.channels in (2, 4)

    @property
    def nbytes(self) -> int:
        return sum(level.nbytes for level in self.levels)


def _unit_values(pixels: np.ndarray) -> np.ndarray:
    """Stored integers (or floats) as [0, 1] float64."""
    if np.issubdtype(pixels.dtype, np.integer):
        return pixels.astype(np.float64) / np.iinfo(pixels.dtype).max
    if pixels.dtype == np.bool_:
        return pixels.astype(np.float64)
    return np.nan_to_num(pixels.astype(np.float64), nan=0.0, posinf=1.0, neginf=0.0)


def _rgba(values: np.ndarray, colour_space: str) -> np.ndarray:
    """(H, W, C) [0, 1] values, C in 1..4, as (H, W, 4) linear RGBA (alpha never sRGB)."""
    channels = values.shape[2]
    colour = values[..., :1].repeat(3, axis=2) if channels <= 2 else values[..., :3]
    alpha = values[..., channels - 1:] if channels in (2, 4) else np.ones(values.shape[:2] + (1,))
    if colour_space == "srgb":
        colour = srgb_to_linear(colour)
    return np.concatenate([colour, alpha], axis=2)


def next_level(level: np.ndarray) -> np.ndarray:
    """The mip level below ``level`` (h, w, 4): each side halved (at least 1), 2×2 box filtered."""
    height, width = level.shape[:2]
    if height % 2 and height > 1:
        level = np.concatenate([level, level[-1:]], axis=0)
    if width % 2 and width > 1:
        level = np.concatenate([level, level[:, -1:]], axis=1)
    if level.shape[0] > 1:
        level = 0.5 * (level[0::2] + level[1::2])
    if level.shape[1] > 1:
        level = 0.5 * (level[:, 0::2] + level[:, 1::2])
    return level


def mipmaps(level0: np.ndarray) -> tuple:
    """Level 0 and every level below it down to 1×1, float32."""
    levels = [np.ascontiguousarray(level0, np.float32)]
    current = level0.astype(np.float64)
    while current.shape[0] > 1 or current.shape[1] > 1:
        current = next_level(current)
        levels.append(np.ascontiguousarray(current, np.float32))
    return tuple(levels)


def texture_image(pixels: np.ndarray, colour_space: str, name: str = "<texture>") -> TextureImage:
    """A :class:`TextureImage` from decoded pixels, top row first as image files store them.

    Parameters
    ----------
    pixels : (H, W) or (H, W, C) array, C in 1..4
        Integers (full range of their type), or floats in [0, 1].
    colour_space : {"srgb", "linear"}
        ``"srgb"`` decodes the colour channels to linear; alpha is always linear.
    name : str
        For messages.
    """
    if colour_space not in ("srgb", "linear"):
        raise ValueError(f"colour_space must be 'srgb' or 'linear', got {colour_space!r}")
    pixels = np.asarray(pixels)
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    if pixels.ndim != 3 or not 1 <= pixels.shape[2] <= RGBA or pixels.shape[0] < 1 or pixels.shape[1] < 1:
        raise ValueError(f"a texture needs (H, W) or (H, W, 1..4) pixels, got shape {pixels.shape}")
    level0 = _rgba(_unit_values(pixels), colour_space)[::-1]  # bottom row first
    return TextureImage(name, mipmaps(level0), colour_space, int(pixels.shape[2]))
