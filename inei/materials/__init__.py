"""Materials: their parameters (:mod:`.material`), their packed table (:mod:`.table`) and the
path tracer's scattering functions (:mod:`.bsdf`)."""
from .material import DEFAULT_SPECULAR_MODEL, SPECULAR_MODELS, Material, Subsurface, resolve_specular_model
from .table import MaterialTable, pack_materials
from .textures import MaterialTextures, TextureRef

__all__ = ["DEFAULT_SPECULAR_MODEL", "MaterialTable", "MaterialTextures", "Material", "SPECULAR_MODELS", "Subsurface",
           "TextureRef", "pack_materials", "resolve_specular_model"]
