"""Materials: their parameters (:mod:`.material`), their packed table (:mod:`.table`) and the
path tracer's scattering functions (:mod:`.bsdf`)."""
from .material import (DEFAULT_SPECULAR_MODEL, SPECULAR_MODELS, Material, Subsurface, material_from_metallic_roughness,
                       resolve_specular_model)
from .metallic_roughness import MetallicRoughness, classic_from_metallic_roughness
from .table import MaterialTable, pack_materials
from .textures import MaterialTextures, TextureRef

__all__ = ["DEFAULT_SPECULAR_MODEL", "MaterialTable", "MaterialTextures", "Material", "MetallicRoughness",
           "SPECULAR_MODELS", "Subsurface", "TextureRef", "classic_from_metallic_roughness",
           "material_from_metallic_roughness", "pack_materials", "resolve_specular_model"]
