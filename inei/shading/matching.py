"""Blinn's exponent matched to Phong's: the ``blinn_match`` render setting.

With the same K_shi, Blinn-Phong's highlight ``max(N·H, 0)^K_shi`` is about twice as wide
in angle as Phong's ``max(R·V, 0)^K_shi`` (H moves half as fast as V). The render setting
``blinn_match`` gives every material whose highlight model resolves to Blinn-Phong the
exponent that makes its highlight about Phong's size:

``"none"``
    K_shi as written (the lecture's equation);
``"rule"``
    ``4 K_shi`` (n_Blinn ≈ 4·n_Phong);
``"fit"``
    the exponent whose lobe is closest in L2 to Phong's at normal incidence
    (:func:`inei.shading.lobes.blinn_exponent_for_phong`, about ``4 K_shi + 1.3``).

Materials whose model resolves to Phong keep their K_shi. The model is resolved as the
shading does (:func:`inei.shading.reference.resolve_specular_model`: the render's
``specular`` override, else the material's ``specular_model``, else Blinn-Phong); a back
material follows its front material's model, as in the kernels' material table.
"""
from __future__ import annotations

from dataclasses import replace
from functools import lru_cache
from typing import Optional

from ..materials import Material
from .lobes import blinn_exponent_for_phong
from .reference import resolve_specular_model

BLINN_MATCH_METHODS = ("none", "rule", "fit")
NO_MATCH = "none"
MATCH_CACHE_SIZE = 1024  # distinct (K_shi, method) pairs remembered: a fit is slow (docs/performance.md)


@lru_cache(maxsize=MATCH_CACHE_SIZE)
def matched_shininess(shininess: float, blinn_match: str) -> float:
    """Blinn-Phong's K_shi standing in for Phong's ``shininess`` under ``blinn_match``."""
    if blinn_match not in BLINN_MATCH_METHODS:
        raise ValueError(f"blinn_match must be one of {BLINN_MATCH_METHODS}, got {blinn_match!r}")
    if blinn_match == NO_MATCH:
        return float(shininess)
    return float(blinn_exponent_for_phong(float(shininess), blinn_match))


def match_material(material: Material, specular: Optional[str], blinn_match: str) -> Material:
    """``material`` as rendered: its K_shi (and its back material's) matched if its model is Blinn-Phong.

    Parameters
    ----------
    material : Material
    specular : {"blinn", "phong"} or None
        The render's override of every material's highlight model.
    blinn_match : {"none", "rule", "fit"}

    Returns
    -------
    Material
        ``material`` itself when nothing changes, else a copy.
    """
    if blinn_match == NO_MATCH or resolve_specular_model(material, specular) != "blinn":
        return material
    back = material.back
    if back is not None:
        back = replace(back, shininess=matched_shininess(back.shininess, blinn_match))
    return replace(material, shininess=matched_shininess(material.shininess, blinn_match), back=back)
