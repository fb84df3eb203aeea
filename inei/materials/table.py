"""One table of every material in a scene: typed, named arrays for the kernels.

Every kernel reads materials from a :class:`MaterialTable`: the local model's float32
kernels, Whitted and the path tracer (float64). A table of M materials has 2M rows: row
``m`` is material ``m`` and row ``back[m] = M + m`` its back material (the material
itself when it has none), which two-sided lighting uses on back faces.
"""
from __future__ import annotations

from typing import NamedTuple, Optional, Sequence

import numpy as np

from ..limits import MAX_IOR, MIN_IOR
from numba import njit

from ..vecmath import LUMINANCE_WEIGHTS
from .bsdf import blinn_phong_normalisation, phong_normalisation
from .material import Material, resolve_specular_model
from .metallic_roughness import DIELECTRIC_F0, MIN_GGX_ALPHA

# The GGX lobe of a metallic-roughness material is chosen at least this often: Schlick's
# Fresnel reflects at grazing angles even where F0 is black.
MIN_GGX_PROBABILITY = 0.1

# Codes of MaterialTable.specular_model: the material's own highlight model, if it names one.
BLINN, PHONG = 0, 1
NO_SPECULAR_MODEL = -1
SPECULAR_CODES = {"blinn": BLINN, "phong": PHONG}


FLAG_FIELDS = ("any_microfacet", "any_medium")   # the table's, not per row


class MaterialTable(NamedTuple):
    """Materials (2M rows: fronts, then backs), packed for numba.

    Float fields have the table's float type (float32 for the local model, else float64).

    Attributes
    ----------
    ambient, diffuse, specular : (2M, 3)
        K_amb, K_diff, K_spec.
    shininess : (2M,)
        K_shi.
    emission : (2M, 3)
        L_emi (radiance, W/(m² sr), in the path tracer).
    specular_model : (2M,) int32
        ``BLINN``, ``PHONG`` or ``NO_SPECULAR_MODEL``: the front material's own
        ``specular_model``, for both of its rows (as the reference shades back faces).
    phong : (2M,) bool
        The highlight model resolved with the render's override: Phong, else Blinn-Phong.
    lobe_normalisation : (2M,)
        The path tracer's glossy lobe factor, (n+2)/(2π) or c_B(n) (:mod:`.bsdf`).
    mirror, transmission : (2M, 3)
        K_mirror and K_trans (1 for a subsurface material's boundary).
    ior : (2M,)
        η of the inside.
    back : (2M,) int32
        Row of the back material.
    has_medium : (2M,) bool
        A subsurface medium fills the (closed) mesh.
    sigma_s, sigma_t : (2M, 3)
        σ_s and σ_t of the medium, 1/scene unit.
    anisotropy : (2M,)
        The medium's Henyey-Greenstein g.
    p_diffuse, p_glossy, p_mirror, p_dielectric : (2M,)
        The path tracer's probabilities of choosing each component (∝ luminance of its colour;
        for a metallic-roughness row: the diffuse base and the GGX lobe).
    microfacet : (2M,) bool
        The row is a glTF metallic-roughness material: the path tracer uses the GGX BRDF of
        :mod:`.bsdf` with the three columns below instead of the classic components.
    base_color : (2M, 3)
        c, glTF's base colour (linear).
    metallic : (2M,)
        m, the metalness.
    alpha : (2M,)
        The GGX roughness α = max(ρ², ``MIN_GGX_ALPHA``).
    any_microfacet, any_medium : (1,) bool or None
        Flags in the table's type: None where no row is a metallic-roughness row (has a
        medium), so that the kernels, which test ``is None``, compile none of that code.
    """

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    shininess: np.ndarray
    emission: np.ndarray
    specular_model: np.ndarray
    phong: np.ndarray
    lobe_normalisation: np.ndarray
    mirror: np.ndarray
    transmission: np.ndarray
    ior: np.ndarray
    back: np.ndarray
    has_medium: np.ndarray
    sigma_s: np.ndarray
    sigma_t: np.ndarray
    anisotropy: np.ndarray
    p_diffuse: np.ndarray
    p_glossy: np.ndarray
    p_mirror: np.ndarray
    p_dielectric: np.ndarray
    microfacet: np.ndarray
    base_color: np.ndarray
    metallic: np.ndarray
    alpha: np.ndarray
    any_microfacet: Optional[np.ndarray]
    any_medium: Optional[np.ndarray]

    @property
    def material_count(self) -> int:
        """M, the number of materials (half the rows)."""
        return len(self.shininess) // 2

    def with_specular(self, specular: Optional[str]) -> "MaterialTable":
        """The table with ``phong`` resolved again for the render's override (``None``: each material's own)."""
        if specular is not None:
            if specular not in SPECULAR_CODES:
                raise ValueError(f"specular must be one of {tuple(SPECULAR_CODES)}, got {specular!r}")
            return self._replace(phong=np.full(len(self.phong), specular == "phong"))
        codes = np.where(self.specular_model == NO_SPECULAR_MODEL, BLINN, self.specular_model)
        return self._replace(phong=np.ascontiguousarray(codes == PHONG))


VECTOR_FIELDS = ("ambient", "diffuse", "specular", "emission", "mirror", "transmission", "sigma_s", "sigma_t",
                 "base_color")
SCALAR_FIELDS = ("shininess", "lobe_normalisation", "ior", "anisotropy", "p_diffuse", "p_glossy", "p_mirror",
                 "p_dielectric", "metallic", "alpha")


def _luminance(rgb) -> float:
    return float(np.dot(LUMINANCE_WEIGHTS, rgb))


@njit(cache=True)
def ggx_probability(base_luminance, lobe_luminance):
    """p_glossy of a metallic-roughness row: the luminance of F0 (the lobe) over that of the
    diffuse base (1 − m) c plus F0's, at least ``MIN_GGX_PROBABILITY``; 1 without a base."""
    if base_luminance <= 0.0:
        return 1.0
    return max(lobe_luminance / (base_luminance + lobe_luminance), MIN_GGX_PROBABILITY)


def component_probabilities(material: Material) -> np.ndarray:
    """(p_diffuse, p_glossy, p_mirror, p_dielectric) ∝ the luminance of each component's colour.

    A metallic-roughness material has two: its diffuse base (1 − m) c and its GGX lobe, chosen
    ∝ the luminance of F0 and at least with probability ``MIN_GGX_PROBABILITY``.
    """
    description = material.metallic_roughness
    if description is not None:
        c, m = np.asarray(description.base_color), description.metallic
        base, lobe = _luminance((1.0 - m) * c), _luminance((1.0 - m) * DIELECTRIC_F0 + m * c)
        p_glossy = ggx_probability(base, lobe)
        return np.array([1.0 - p_glossy, p_glossy, 0.0, 0.0])
    if material.subsurface is not None:
        weights = np.array([0.0, 0.0, 0.0, 1.0])
    else:
        weights = np.array([_luminance(material.diffuse), _luminance(material.specular),
                            _luminance(material.mirror), _luminance(material.transmission)])
    total = weights.sum()
    return weights / total if total > 0 else np.zeros(4)


def pack_materials(materials: Sequence[Material], specular: Optional[str] = None, dtype=np.float64) -> MaterialTable:
    """Pack materials and their back materials into a :class:`MaterialTable`.

    ``specular`` is the render's override of every material's highlight model.
    """
    count = len(materials)
    rows = list(materials) + [m.back_material for m in materials]
    fields = {name: np.zeros((2 * count, 3), dtype) for name in VECTOR_FIELDS}
    fields.update({name: np.zeros(2 * count, dtype) for name in SCALAR_FIELDS})
    fields["phong"] = np.zeros(2 * count, np.bool_)
    fields["has_medium"] = np.zeros(2 * count, np.bool_)
    fields["microfacet"] = np.zeros(2 * count, np.bool_)
    codes = [SPECULAR_CODES.get(m.specular_model, NO_SPECULAR_MODEL) for m in materials]
    fields["specular_model"] = np.array(codes + codes, np.int32)
    fields["back"] = np.concatenate([np.arange(count, 2 * count), np.arange(count, 2 * count)]).astype(np.int32)
    for row, material in enumerate(rows):
        front = materials[row % count] if count else material
        phong = resolve_specular_model(front, specular) == "phong"
        for name in ("ambient", "diffuse", "specular", "emission", "mirror", "transmission"):
            fields[name][row] = getattr(material, name)
        fields["shininess"][row] = material.shininess
        fields["phong"][row] = phong
        normalisation = phong_normalisation if phong else blinn_phong_normalisation
        fields["lobe_normalisation"][row] = normalisation.py_func(material.shininess)   # the formula, not compiled
        # Fresnel and Snell divide by η²: whatever a Material holds, the kernels see η in [MIN_IOR, MAX_IOR]
        fields["ior"][row] = np.clip(np.nan_to_num(material.ior, nan=1.0), MIN_IOR, MAX_IOR)
        if material.subsurface is not None:
            fields["has_medium"][row] = True
            fields["sigma_s"][row] = material.subsurface.sigma_s
            fields["sigma_t"][row] = material.subsurface.sigma_t
            fields["anisotropy"][row] = material.subsurface.anisotropy
            fields["transmission"][row] = 1.0
        if material.metallic_roughness is not None:
            description = material.metallic_roughness
            fields["microfacet"][row] = True
            fields["base_color"][row] = description.base_color
            fields["metallic"][row] = description.metallic
            fields["alpha"][row] = max(description.roughness ** 2, MIN_GGX_ALPHA)
        p = component_probabilities(material)
        fields["p_diffuse"][row], fields["p_glossy"][row], fields["p_mirror"][row], fields["p_dielectric"][row] = p
    fields = {name: np.ascontiguousarray(fields[name]) for name in MaterialTable._fields if name not in FLAG_FIELDS}
    return MaterialTable(**fields, any_microfacet=_flag(fields["microfacet"].any()),
                         any_medium=_flag(fields["has_medium"].any()))


def _flag(present: bool) -> Optional[np.ndarray]:
    """A presence flag that numba sees in the type: a (1,) True array, or None."""
    return np.ones(1, np.bool_) if present else None
