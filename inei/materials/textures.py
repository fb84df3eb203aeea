"""Texture references: which image a material parameter reads, and how it is sampled.

A :class:`TextureRef` names an image and carries the glTF sampler's settings (wrap and
filter modes by their glTF names) with the colour space the texels are stored in. The
decoded image itself (:class:`inei.textures.TextureImage`, its mipmaps built once) is
attached by the file readers; one decoded image is shared by every reference to the same
resolved path. :class:`MaterialTextures` holds a material's references, one per parameter
they modulate (``docs/textures.md`` gives the rules).

Texture coordinates follow OpenGL's convention (and OBJ's): u to the right, v up, (0, 0)
at the image's bottom-left corner. glTF's v runs down, so its reader stores 1 − v.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Optional

import numpy as np

WRAP_MODES = ("repeat", "clamp_to_edge", "mirrored_repeat")
MAG_FILTERS = ("nearest", "linear")
MIN_FILTERS = ("nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
               "nearest_mipmap_linear", "linear_mipmap_linear")
COLOUR_SPACES = ("srgb", "linear")
CHANNELS = (0, 1, 2, 3)  # R, G, B, A
ALPHA_CHANNEL = 3

# glTF sampler enums (OpenGL's) -> the names above.
GLTF_WRAP = {10497: "repeat", 33071: "clamp_to_edge", 33648: "mirrored_repeat"}
GLTF_MAG_FILTER = {9728: "nearest", 9729: "linear"}
GLTF_MIN_FILTER = {9728: "nearest", 9729: "linear", 9984: "nearest_mipmap_nearest", 9985: "linear_mipmap_nearest",
                   9986: "nearest_mipmap_linear", 9987: "linear_mipmap_linear"}


@dataclass(frozen=True)
class TextureRef:
    """One texture as a material uses it.

    Parameters
    ----------
    path : str
        The resolved image file, or a name that identifies an embedded image
        (``"model.glb#image2"``); the cache of decoded images is keyed by it.
    texcoord : int
        Which set of texture coordinates (glTF's ``TEXCOORD_n``); OBJ and PLY have set 0 only.
    wrap_s, wrap_t : {"repeat", "clamp_to_edge", "mirrored_repeat"}
        What lies outside [0, 1] along u and v (glTF's ``wrapS``, ``wrapT``).
    mag_filter : {"nearest", "linear"}
        Filter when a texel covers more than a pixel.
    min_filter : {"nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", \
"nearest_mipmap_linear", "linear_mipmap_linear"}
        Filter when a pixel covers more than a texel; ``linear_mipmap_linear`` is trilinear.
    colour_space : {"srgb", "linear"}
        How the stored values decode: colours are sRGB, data (roughness, normals, alpha) linear.
    scale : float
        A factor the texture's use applies: the normal map's xy scale (glTF
        ``normalTexture.scale``), the bump height (MTL ``-bm``); 1 elsewhere.
    channel : int or None
        For a scalar parameter, which channel holds it (0 to 3: R, G, B, A); ``None``
        takes the parameter's default (``docs/textures.md``).
    image : TextureImage or None
        The decoded image (not compared: references to one image share it).
    """

    path: str
    texcoord: int = 0
    wrap_s: str = "repeat"
    wrap_t: str = "repeat"
    mag_filter: str = "linear"
    min_filter: str = "linear_mipmap_linear"
    colour_space: str = "srgb"
    scale: float = 1.0
    channel: Optional[int] = None
    image: Any = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        for name, allowed in (("wrap_s", WRAP_MODES), ("wrap_t", WRAP_MODES), ("mag_filter", MAG_FILTERS),
                              ("min_filter", MIN_FILTERS), ("colour_space", COLOUR_SPACES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if not isinstance(self.texcoord, (int, np.integer)) or self.texcoord < 0:
            raise ValueError(f"texcoord must be a whole number >= 0, got {self.texcoord!r}")
        if not np.isfinite(self.scale):
            raise ValueError(f"scale must be finite, got {self.scale!r}")
        object.__setattr__(self, "scale", float(self.scale))
        if self.channel is not None and self.channel not in CHANNELS:
            raise ValueError(f"channel must be one of {CHANNELS} or None, got {self.channel!r}")

    def with_image(self, image) -> "TextureRef":
        """This reference with its decoded image attached."""
        return replace(self, image=image)


ALPHA_CUTOFF = 0.5
"""Alpha below which an alpha-tested surface is not there (glTF's default ``alphaCutoff``)."""


@dataclass(frozen=True)
class MaterialTextures:
    """A material's textures, by the parameter each one modulates (``None``: untextured).

    Parameters
    ----------
    ambient : TextureRef or None
        K_amb ⊗ texel (MTL ``map_Ka``).
    diffuse : TextureRef or None
        K_diff ⊗ texel (MTL ``map_Kd``, glTF ``baseColorTexture``).
    specular : TextureRef or None
        K_spec ⊗ texel (MTL ``map_Ks``).
    shininess : TextureRef or None
        K_shi × texel, a scalar (MTL ``map_Ns``).
    emission : TextureRef or None
        L_emi ⊗ texel (MTL ``map_Ke``, glTF ``emissiveTexture``).
    alpha : TextureRef or None
        Coverage, a scalar tested against ``alpha_cutoff`` (MTL ``map_d``, glTF MASK).
    normal : TextureRef or None
        A tangent-space normal map (MTL ``norm``, glTF ``normalTexture``).
    bump : TextureRef or None
        A height map, its heights times ``bump.scale`` (MTL ``bump``, ``map_bump``).
    metallic_roughness : TextureRef or None
        glTF's ``metallicRoughnessTexture`` (linear): the metalness m × B and the roughness
        ρ × G of a metallic-roughness material.
    alpha_cutoff : float
        Samples whose alpha is below this are not part of the surface.
    """

    ambient: Optional[TextureRef] = None
    diffuse: Optional[TextureRef] = None
    specular: Optional[TextureRef] = None
    shininess: Optional[TextureRef] = None
    emission: Optional[TextureRef] = None
    alpha: Optional[TextureRef] = None
    normal: Optional[TextureRef] = None
    bump: Optional[TextureRef] = None
    metallic_roughness: Optional[TextureRef] = None
    alpha_cutoff: float = ALPHA_CUTOFF

    def __post_init__(self):
        for name in TEXTURE_SLOTS:
            value = getattr(self, name)
            if value is not None and not isinstance(value, TextureRef):
                raise ValueError(f"textures.{name} must be a TextureRef or None, got {value!r}")
        if not 0.0 <= self.alpha_cutoff <= 1.0:
            raise ValueError(f"alpha_cutoff must lie in [0, 1], got {self.alpha_cutoff!r}")

    def items(self):
        """(slot, TextureRef) for every slot that has a texture."""
        return [(name, getattr(self, name)) for name in TEXTURE_SLOTS if getattr(self, name) is not None]

    def __bool__(self) -> bool:
        return any(getattr(self, name) is not None for name in TEXTURE_SLOTS)


TEXTURE_SLOTS = ("ambient", "diffuse", "specular", "shininess", "emission", "alpha", "normal", "bump",
                 "metallic_roughness")
"""The parameters a texture can modulate, in :class:`MaterialTextures`' order."""
