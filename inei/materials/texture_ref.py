"""A reference to an image that a material samples: the image, its sampler and its UV set.

A :class:`TextureRef` only says *what* to sample and *how* (glTF's ``textureInfo`` with its
``sampler``); decoding the image and filtering it is the texture sampler's job
(:mod:`inei.textures`). Loaders fill it; nothing here reads files.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

WRAP_MODES = ("repeat", "clamp", "mirror")
MAG_FILTERS = ("nearest", "linear")
MIN_FILTERS = ("nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
               "nearest_mipmap_linear", "linear_mipmap_linear")
COLOUR_SPACES = ("srgb", "linear")

# glTF sampler enums (OpenGL's) -> the names above.
GLTF_WRAP = {10497: "repeat", 33071: "clamp", 33648: "mirror"}
GLTF_MAG_FILTER = {9728: "nearest", 9729: "linear"}
GLTF_MIN_FILTER = {9728: "nearest", 9729: "linear", 9984: "nearest_mipmap_nearest", 9985: "linear_mipmap_nearest",
                   9986: "nearest_mipmap_linear", 9987: "linear_mipmap_linear"}


@dataclass(frozen=True)
class TextureRef:
    """One texture slot of a material.

    Parameters
    ----------
    source : str
        Where the image comes from: its file, or ``model.glb#images[2]`` for an image inside
        the model. Two references with the same source share one decoded image.
    encoded : bytes or None
        The image file's bytes (PNG, JPEG) as the loader read them; ``None``: not read.
    mime_type : str or None
        ``image/png`` or ``image/jpeg`` when the file says so.
    texcoord : int
        Which UV set (glTF ``TEXCOORD_n``).
    wrap_s, wrap_t : {"repeat", "clamp", "mirror"}
        Wrap modes along u and v (glTF's default: repeat).
    mag_filter : {"nearest", "linear"}
    min_filter : one of ``MIN_FILTERS``
        glTF leaves both to the renderer when the sampler omits them: linear, and
        trilinear (``linear_mipmap_linear``) for minification.
    colour_space : {"srgb", "linear"}
        Colour textures (base colour, emission) are sRGB-encoded; data textures
        (metallic-roughness, normals, occlusion) are linear.
    scale : float
        ``normalTexture.scale`` or ``occlusionTexture.strength``; 1 for the other slots.
    """

    source: str
    encoded: Optional[bytes] = field(default=None, repr=False, compare=False)
    mime_type: Optional[str] = None
    texcoord: int = 0
    wrap_s: str = "repeat"
    wrap_t: str = "repeat"
    mag_filter: str = "linear"
    min_filter: str = "linear_mipmap_linear"
    colour_space: str = "srgb"
    scale: float = 1.0

    def __post_init__(self):
        for name, allowed in (("wrap_s", WRAP_MODES), ("wrap_t", WRAP_MODES), ("mag_filter", MAG_FILTERS),
                              ("min_filter", MIN_FILTERS), ("colour_space", COLOUR_SPACES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if int(self.texcoord) < 0:
            raise ValueError(f"texcoord must be >= 0, got {self.texcoord!r}")
