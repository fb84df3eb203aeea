"""Material parameters.

A material only holds numbers; the formulas that use them live in :mod:`inei.shading`
(local model) and :mod:`inei.integrators` (path tracer). Colours are linear RGB triples.
Defaults are OpenGL's fixed-function defaults (``glMaterial``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from ..vecmath import RGB, as_rgb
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
        Perfect mirror reflectance (path tracer and Whitted; MTL illum 3).
    transmission : RGB
        Specular transmittance of a dielectric (MTL Tf / illum 4-7).
    ior : float
        Index of refraction (MTL Ni).
    subsurface : Subsurface or None
        Random-walk subsurface scattering inside a closed mesh (path tracer).
    name : str
        For messages.
    textures : MaterialTextures
        Textures that modulate these parameters (:mod:`.textures`; none by default).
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

    def __post_init__(self):
        for colour in ("ambient", "diffuse", "specular", "emission", "mirror", "transmission"):
            object.__setattr__(self, colour, as_rgb(getattr(self, colour), colour))
        if not np.isfinite(self.shininess) or self.shininess < 0:
            raise ValueError(f"shininess must be >= 0, got {self.shininess!r}")
        object.__setattr__(self, "shininess", float(self.shininess))
        if self.specular_model is not None and self.specular_model not in SPECULAR_MODELS:
            raise ValueError(f"specular_model must be one of {SPECULAR_MODELS}, got {self.specular_model!r}")
        if not np.isfinite(self.ior) or self.ior <= 0:
            raise ValueError(f"ior must be > 0, got {self.ior!r}")
        if not isinstance(self.textures, MaterialTextures):
            raise ValueError(f"textures must be a MaterialTextures, got {self.textures!r}")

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
        object.__setattr__(self, "albedo", as_rgb(self.albedo, "albedo"))
        object.__setattr__(self, "mean_free_path", as_rgb(self.mean_free_path, "mean_free_path"))
        if any(a < 0 or a > 1 for a in self.albedo):
            raise ValueError(f"albedo must lie in [0, 1], got {self.albedo!r}")
        if any(m <= 0 for m in self.mean_free_path):
            raise ValueError(f"mean_free_path must be > 0, got {self.mean_free_path!r}")
        if not -1 < self.anisotropy < 1:
            raise ValueError(f"anisotropy must lie in (-1, 1), got {self.anisotropy!r}")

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


def resolve_specular_model(material: Material, specular: Optional[str]) -> str:
    """The highlight model a material is shaded with: the render's override, else its own, else Blinn-Phong."""
    model = specular or material.specular_model or DEFAULT_SPECULAR_MODEL
    if model not in SPECULAR_MODELS:
        raise ValueError(f"specular must be one of {SPECULAR_MODELS}, got {model!r}")
    return model
