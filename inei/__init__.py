"""inei (陰影, "shading"): the classic illumination model, exactly, and a path tracer."""
from .lights import ATTENUATION_PRESETS, DirectionalLight, PointLight, SpotLight
from .materials import Material, Subsurface
from . import shading

__version__ = "0.1.0"

__all__ = ["ATTENUATION_PRESETS", "DirectionalLight", "Material", "PointLight", "SpotLight",
           "Subsurface", "shading", "__version__"]
