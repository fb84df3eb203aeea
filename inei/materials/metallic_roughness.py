"""glTF's metallic-roughness material, and the rule that maps it onto the classic material.

The rule (``docs/gltf.md``), with c the base colour, m the metalness and ρ the roughness:

    F0     = (1 − m) · 0.04 + m · c          reflectance at normal incidence
    K_diff = (1 − m) · c                      metals have no diffuse term
    K_amb  = K_diff                           glTF has no ambient colour
    K_spec = F0
    α      = max(ρ², α_min)                   the microfacet roughness (ρ is perceptual)
    K_shi  = 2 / α² − 2                       the Blinn exponent whose lobe matches Beckmann α
    L_emi  = emissiveFactor · emissive_strength

The last line but one is the classic equivalence of the Blinn-Phong and Beckmann
distributions (Walter et al. 2007, eq. 30). The local model and Whitted use this classic
material; the path tracer renders the description itself as a GGX microfacet BRDF
(:mod:`.bsdf`), with α = max(ρ², ``MIN_GGX_ALPHA``).

Textures (:func:`classic_textures`) modulate the classic terms where the rule is a product:
the base colour texture multiplies c in K_diff and K_amb (and in K_spec = F0 for a pure
metal, m = 1, where F0 = c), the emissive texture L_emi; the normal texture perturbs N
(its scale kept); alphaMode MASK tests the base colour's alpha, factor × texel, against
alphaCutoff. The metallic-roughness texture (linear; G the roughness, B the metalness) is
the ``metallic_roughness`` slot: m = m_factor · τ_B and ρ = ρ_factor · τ_G, and the rule
then runs per texel (:mod:`inei.integrators.texturing` in the local model; the path tracer
feeds them to its GGX BRDF, :mod:`inei.integrators.hit_textures`).
"""
from __future__ import annotations

import math

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from ..limits import MAX_EXPONENT
from ..vecmath import RGB, as_rgb
from .textures import ALPHA_CHANNEL, ALPHA_CUTOFF, MaterialTextures, TextureRef

# F0 of dielectrics (an index of refraction of 1.5): ((n − 1)/(n + 1))² = 0.04.
DIELECTRIC_F0 = 0.04
# Smallest microfacet α = ρ²: keeps K_shi = 2/α² − 2 within the largest exponent a material
# may have (inei.limits.MAX_EXPONENT) for a perfectly smooth surface (α_min ≈ 0.0141).
MIN_ALPHA = math.sqrt(2.0 / (MAX_EXPONENT + 2.0))
# Smallest GGX α of the path tracer (Mitsuba 3's principled BSDF clamps at the same value):
# below it the lobe is too narrow for double precision to sample and evaluate consistently.
MIN_GGX_ALPHA = 1e-3
ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")


@dataclass(frozen=True)
class MetallicRoughness:
    """A glTF material as the file gives it: factors, texture references and flags.

    Parameters
    ----------
    base_color : RGB
        ``baseColorFactor``'s linear RGB.
    alpha : float
        ``baseColorFactor``'s alpha.
    metallic, roughness : float
        ``metallicFactor`` m and ``roughnessFactor`` ρ, in [0, 1].
    emissive : RGB
        ``emissiveFactor`` times ``KHR_materials_emissive_strength`` (linear, may exceed 1).
    base_color_texture, metallic_roughness_texture, emissive_texture, normal_texture, occlusion_texture : TextureRef or None
        The texture slots; each multiplies its factor (metallic is the texture's blue
        channel, roughness its green one).
    alpha_mode : {"OPAQUE", "MASK", "BLEND"}
    alpha_cutoff : float
        MASK: a point with alpha below this is not there.
    double_sided : bool
        Back faces are shaded with the flipped normal (otherwise they may be culled).
    """

    base_color: RGB = (1.0, 1.0, 1.0)
    alpha: float = 1.0
    metallic: float = 1.0
    roughness: float = 1.0
    emissive: RGB = (0.0, 0.0, 0.0)
    base_color_texture: Optional[TextureRef] = None
    metallic_roughness_texture: Optional[TextureRef] = None
    emissive_texture: Optional[TextureRef] = None
    normal_texture: Optional[TextureRef] = None
    occlusion_texture: Optional[TextureRef] = None
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float = 0.5
    double_sided: bool = False

    def __post_init__(self):
        object.__setattr__(self, "base_color", as_rgb(self.base_color, "base_color", non_negative=True))
        object.__setattr__(self, "emissive", as_rgb(self.emissive, "emissive", non_negative=True))
        for name in ("alpha", "metallic", "roughness"):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if self.alpha_mode not in ALPHA_MODES:
            raise ValueError(f"alpha_mode must be one of {ALPHA_MODES}, got {self.alpha_mode!r}")
        if not (np.isfinite(self.alpha_cutoff) and self.alpha_cutoff >= 0):
            raise ValueError(f"alpha_cutoff must be >= 0, got {self.alpha_cutoff!r}")

    @property
    def textures(self) -> dict[str, TextureRef]:
        """The slots that hold a texture, by slot name."""
        slots = ("base_color_texture", "metallic_roughness_texture", "emissive_texture", "normal_texture",
                 "occlusion_texture")
        return {slot: getattr(self, slot) for slot in slots if getattr(self, slot) is not None}


@dataclass(frozen=True)
class ClassicTerms:
    """The classic material's numbers that :func:`classic_from_metallic_roughness` gives, with F0 and α."""

    ambient: RGB
    diffuse: RGB
    specular: RGB
    shininess: float
    emission: RGB
    F0: RGB
    alpha: float


def classic_textures(material: MetallicRoughness) -> MaterialTextures:
    """The classic material's textures for a metallic-roughness one (the module's rule)."""
    base = material.base_color_texture
    slots = {"ambient": base, "diffuse": base, "emission": material.emissive_texture,
             "normal": material.normal_texture, "metallic_roughness": material.metallic_roughness_texture}
    if material.metallic == 1.0:
        slots["specular"] = base
    cutoff = ALPHA_CUTOFF
    if material.alpha_mode == "MASK" and base is not None:
        # factor × texel < cutoff  ⇔  texel < cutoff / factor (a zero factor keeps only texels of alpha 1)
        slots["alpha"] = replace(base, channel=ALPHA_CHANNEL)
        cutoff = min(material.alpha_cutoff / material.alpha, 1.0) if material.alpha > 0 else 1.0
    return MaterialTextures(**slots, alpha_cutoff=cutoff)


def blinn_exponent(roughness: float) -> float:
    """K_shi = 2/α² − 2 with α = max(ρ², α_min): the Blinn lobe of Beckmann roughness α."""
    alpha = max(float(roughness) ** 2, MIN_ALPHA)
    return 2.0 / alpha ** 2 - 2.0


def classic_from_metallic_roughness(material: MetallicRoughness) -> ClassicTerms:
    """The classic material that stands for a metallic-roughness one (the module's rule)."""
    c = np.asarray(material.base_color)
    m = material.metallic
    F0 = (1.0 - m) * DIELECTRIC_F0 + m * c
    diffuse = (1.0 - m) * c
    rgb = lambda v: tuple(float(x) for x in v)    # noqa: E731
    return ClassicTerms(ambient=rgb(diffuse), diffuse=rgb(diffuse), specular=rgb(F0),
                        shininess=blinn_exponent(material.roughness), emission=material.emissive,
                        F0=rgb(F0), alpha=max(material.roughness ** 2, MIN_ALPHA))
