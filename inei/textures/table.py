"""One table of every texture a render uses: typed, named arrays for numba.

Images are stored once however many textures use them: every level of every image lies in
one (N, 4) float32 array of texels, level by level, row by row (bottom row first). A
texture is an image with a sampler (wrap and filter codes).
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

# Codes of the sampler fields, in the order of the glTF names in inei.materials.textures.
REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT = 0, 1, 2
WRAP_CODES = {"repeat": REPEAT, "clamp_to_edge": CLAMP_TO_EDGE, "mirrored_repeat": MIRRORED_REPEAT}
NEAREST, LINEAR = 0, 1
NEAREST_MIPMAP_NEAREST, LINEAR_MIPMAP_NEAREST, NEAREST_MIPMAP_LINEAR, LINEAR_MIPMAP_LINEAR = 2, 3, 4, 5
FILTER_CODES = {"nearest": NEAREST, "linear": LINEAR, "nearest_mipmap_nearest": NEAREST_MIPMAP_NEAREST,
                "linear_mipmap_nearest": LINEAR_MIPMAP_NEAREST, "nearest_mipmap_linear": NEAREST_MIPMAP_LINEAR,
                "linear_mipmap_linear": LINEAR_MIPMAP_LINEAR}


class TextureTable(NamedTuple):
    """T textures over I images with L mip levels in all.

    Attributes
    ----------
    texels : (N, 4) float32
        Linear RGBA of every level of every image.
    level_start : (L,) int64
        Row of ``texels`` where each level begins.
    level_width, level_height : (L,) int64
        Each level's size in texels.
    first_level : (T,) int64
        Each texture's level 0 (its image's).
    level_count : (T,) int64
        How many levels its image has.
    wrap_s, wrap_t : (T,) int32
        ``REPEAT``, ``CLAMP_TO_EDGE`` or ``MIRRORED_REPEAT``.
    mag_filter, min_filter : (T,) int32
        ``NEAREST``, ``LINEAR``, or (min only) the four mipmap filters.
    """

    texels: np.ndarray
    level_start: np.ndarray
    level_width: np.ndarray
    level_height: np.ndarray
    first_level: np.ndarray
    level_count: np.ndarray
    wrap_s: np.ndarray
    wrap_t: np.ndarray
    mag_filter: np.ndarray
    min_filter: np.ndarray

    @property
    def texture_count(self) -> int:
        return len(self.first_level)


def pack_textures(refs: Sequence) -> TextureTable:
    """Pack texture references (each a :class:`~inei.materials.TextureRef` with its decoded
    ``image``) into a :class:`TextureTable`; texture k is ``refs[k]``, images shared by identity."""
    image_first_level: dict[int, int] = {}
    levels: list = []
    first_level, level_count = [], []
    for ref in refs:
        image = ref.image
        if image is None:
            raise ValueError(f"texture {ref.path!r} has no decoded image")
        if id(image) not in image_first_level:
            image_first_level[id(image)] = len(levels)
            levels.extend(image.levels)
        first_level.append(image_first_level[id(image)])
        level_count.append(len(image.levels))
    sizes = np.array([level.shape[0] * level.shape[1] for level in levels], np.int64)
    texels = (np.concatenate([level.reshape(-1, 4) for level in levels]) if levels
              else np.zeros((0, 4), np.float32))
    codes = lambda name, table: np.array([table[getattr(ref, name)] for ref in refs], np.int32)  # noqa: E731
    return TextureTable(
        texels=np.ascontiguousarray(texels, np.float32),
        level_start=np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if levels else np.zeros(0, np.int64),
        level_width=np.array([level.shape[1] for level in levels], np.int64),
        level_height=np.array([level.shape[0] for level in levels], np.int64),
        first_level=np.array(first_level, np.int64), level_count=np.array(level_count, np.int64),
        wrap_s=codes("wrap_s", WRAP_CODES), wrap_t=codes("wrap_t", WRAP_CODES),
        mag_filter=codes("mag_filter", FILTER_CODES), min_filter=codes("min_filter", FILTER_CODES))
