"""Material parameters.

A material only holds numbers; the formulas that use them live in :mod:`inei.shading`
(local model) and :mod:`inei.integrators` (path tracer). Colours are linear RGB triples.
Defaults are OpenGL's fixed-function defaults (``glMaterial``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from ..errors import InputError
from ..limits import MAX_COLOUR, MAX_REFLECTANCE, MAX_COORDINATE, MAX_EXPONENT, MAX_IOR, MIN_IOR, bounded_number, bounded_rgb
from ..vecmath import RGB
from .metallic_roughness import MetallicRoughness, classic_from_metallic_roughness, classic_textures
from .textures import MaterialTextures

SPECULAR_MODELS = ("blinn", "phong")
DEFAULT_SPECULAR_MODEL = "blinn"


@dataclass(frozen=True)
class Material:
    """The classic material of the local illumination model.

    Parameters
    ----------
    ambient : RGB
        K_amb in the lecture.
    diffuse : RGB
        K_diff in the lecture.
    specular : RGB
        K_spec in the lecture.
    shininess : float
        K_shi in the lecture, the specular exponent (>= 0).
    emission : RGB
        L_emi in the lecture.
    specular_model : {"blinn", "phong"} or None
        This material's highlight model; ``None`` takes the render's setting.
    back : Material or None
        Material of back faces under two-sided lighting (``None``: same as front).
    mirror : RGB
        Perfect mirror reflectance in [0, 1] (path tracer and Whitted; MTL illum 3).
    transmission : RGB
        Specular transmittance of a dielectric in [0, 1] (MTL Tf / illum 4-7).
    ior : float
        Index of refraction (MTL Ni), in [MIN_IOR, MAX_IOR] = [0.01, 100].

    Every number is checked against :mod:`inei.limits`, as the scene file's are: colours
    finite in [0, MAX_COLOUR], ``shininess`` in [0, MAX_EXPONENT].
    subsurface : Subsurface or None
        Random-walk subsurface scattering inside a closed mesh (path tracer).
    name : str
        For messages.
    textures : MaterialTextures
        Textures that modulate these parameters (:mod:`.textures`; none by default).
    metallic_roughness : MetallicRoughness or None
        The glTF material this one was mapped from (its factors, textures and flags), kept
        for ``explain``, the texture sampler and ``convert``.
    """

    ambient: RGB = (0.2, 0.2, 0.2)
    diffuse: RGB = (0.8, 0.8, 0.8)
    specular: RGB = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    emission: RGB = (0.0, 0.0, 0.0)
    specular_model: Optional[str] = None
    back: Optional["Material"] = None
    mirror: RGB = (0.0, 0.0, 0.0)
    transmission: RGB = (0.0, 0.0, 0.0)
    ior: float = 1.0
    subsurface: Optional["Subsurface"] = None
    name: str = ""
    textures: MaterialTextures = MaterialTextures()
    metallic_roughness: Optional["MetallicRoughness"] = None

    def __post_init__(self):
        # The same ranges as the scene file's (inei.limits)
        for colour in ("ambient", "diffuse", "specular", "emission"):
            object.__setattr__(self, colour, bounded_rgb(getattr(self, colour), colour, MAX_COLOUR))
        for fraction in ("mirror", "transmission"):
            object.__setattr__(self, fraction, bounded_rgb(getattr(self, fraction), fraction, MAX_REFLECTANCE))
        object.__setattr__(self, "shininess", bounded_number(self.shininess, "shininess", 0.0, MAX_EXPONENT))
        if self.specular_model is not None and self.specular_model not in SPECULAR_MODELS:
            raise InputError(None, "specular_model", f"must be one of {SPECULAR_MODELS}, got {self.specular_model!r}")
        object.__setattr__(self, "ior", bounded_number(self.ior, "ior", MIN_IOR, MAX_IOR))
        if not isinstance(self.textures, MaterialTextures):
            raise InputError(None, "textures", f"must be a MaterialTextures, got {type(self.textures).__name__}")

    @property
    def back_material(self) -> "Material":
        """The material lighting back faces under two-sided lighting."""
        return self.back if self.back is not None else self

    def with_(self, **changes) -> "Material":
        """A copy with some parameters changed."""
        return replace(self, **changes)


@dataclass(frozen=True)
class Subsurface:
    """Homogeneous scattering medium inside a closed mesh (path tracer).

    Parameterised by single-scattering ``albedo`` = σ_s/σ_t and ``mean_free_path`` = 1/σ_t
    (scene units), per RGB channel; ``anisotropy`` is the Henyey-Greenstein g.
    """

    albedo: RGB = (0.8, 0.8, 0.8)
    mean_free_path: RGB = (0.1, 0.1, 0.1)
    anisotropy: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "albedo", bounded_rgb(self.albedo, "albedo", 1.0))
        object.__setattr__(self, "mean_free_path", bounded_rgb(self.mean_free_path, "mean_free_path", MAX_COORDINATE))
        if any(m <= 0 for m in self.mean_free_path):
            raise InputError(None, "mean_free_path", f"must be > 0, got {self.mean_free_path!r}")
        if not (math.isfinite(self.anisotropy) and -1 < self.anisotropy < 1):
            raise InputError(None, "anisotropy", f"must lie in (-1, 1), got {self.anisotropy!r}")

    @property
    def sigma_t(self) -> np.ndarray:
        """Extinction coefficient σ_t = 1 / mean free path, per channel (1/scene unit)."""
        return 1.0 / np.asarray(self.mean_free_path)

    @property
    def sigma_s(self) -> np.ndarray:
        """Scattering coefficient σ_s = albedo σ_t."""
        return np.asarray(self.albedo) * self.sigma_t

    @property
    def sigma_a(self) -> np.ndarray:
        """Absorption coefficient σ_a = σ_t - σ_s."""
        return self.sigma_t - self.sigma_s


def material_from_metallic_roughness(description: MetallicRoughness, name: str = "") -> Material:
    """The classic material of a metallic-roughness one, by the rule of :mod:`.metallic_roughness`."""
    terms = classic_from_metallic_roughness(description)
    return Material(ambient=terms.ambient, diffuse=terms.diffuse, specular=terms.specular, shininess=terms.shininess,
                    emission=terms.emission, specular_model="blinn", name=name, metallic_roughness=description,
                    textures=classic_textures(description))


def resolve_specular_model(material: Material, specular: Optional[str]) -> str:
    """The highlight model a material is shaded with: the render's override, else its own, else Blinn-Phong."""
    model = specular or material.specular_model or DEFAULT_SPECULAR_MODEL
    if model not in SPECULAR_MODELS:
        raise ValueError(f"specular must be one of {SPECULAR_MODELS}, got {model!r}")
    return model
