"""The lecture's shading model: readable reference functions (and fast kernels)."""
from .reference import (
    CONVENTIONS, SPECULAR_MODELS, LightTerms, ShadingTerms, ambient, blinn_specular, diffuse,
    distance_attenuation, dot, global_ambient, half_vector, normalize, phong_specular, reflect,
    shade, spot_factor, terms,
)

__all__ = [
    "CONVENTIONS", "SPECULAR_MODELS", "LightTerms", "ShadingTerms", "ambient", "blinn_specular",
    "diffuse", "distance_attenuation", "dot", "global_ambient", "half_vector", "normalize",
    "phong_specular", "reflect", "shade", "spot_factor", "terms",
]
