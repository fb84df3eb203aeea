"""Textures: decoded images and their mipmaps (:mod:`.image`), one packed table of them
(:mod:`.table`) and the lookups every renderer calls from compiled code (:mod:`.sampling`).

Reading image files is :mod:`inei.io.textures`' job; which texture modulates which
material parameter is :mod:`inei.materials.textures`'.
"""
from .image import TextureImage, srgb_to_linear, texture_bytes, texture_image
from .table import TextureTable, pack_textures

__all__ = ["TextureImage", "TextureTable", "pack_textures", "srgb_to_linear", "texture_bytes", "texture_image"]
