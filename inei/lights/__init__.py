"""Lights: one module per kind, each with its description, its packing and its numba sampling.

==================  ==================================================  =======================
light               emits                                               sampled (NEE) by
==================  ==================================================  =======================
DirectionalLight    the lecture's parallel light; E = π L_diff           delta
PointLight          the lecture's point light; I = π L_diff, d(r)       delta
SpotLight           a point light with C_spot                           delta
RectLight           L on its front side (both with ``two_sided``)        area, uniform
DiskLight           L on its front side                                 area, concentric map
SphereLight         L outward                                           visible cone (outside)
MeshEmitter         a material's emission L_emi (MTL ``Ke``), front     area, triangle ∝ area
                    faces (counter-clockwise winding) only
UniformSky          L from every direction                              cosine about the normal
GradientSky         zenith–horizon blend above the horizon, ground      cosine about the normal
                    below
SunLight            L inside a cone of ``angular_diameter``             uniform in the cone
EnvironmentMap      an equirectangular image × ``intensity``            ∝ luminance × sin θ
==================  ==================================================  =======================

Units: radiance L in W/(m² sr), intensity I in W/sr, irradiance E in W/m²; the local
lights' colours become path-tracer units through the unit bridge (:mod:`.colours`). The
lecture's falloff factors d and C_spot are written once, in :mod:`.falloff`. Every kernel
reads lights from one :class:`~.table.LightTable` (:func:`~.table.pack_lights`) through
the operations of :mod:`.dispatch`.
"""
from typing import Union

from .colours import UNIT_BRIDGE_FACTOR
from .directional import DirectionalLight
from .disk import DiskLight
from .envmap import EnvironmentMap
from .falloff import ATTENUATION_PRESETS, as_attenuation, distance_attenuation, spot_factor
from .gradient_sky import GradientSky
from .mesh import MeshEmitter
from .point import PointLight
from .rect import RectLight, rect_axes
from .sphere import SphereLight
from .spot import NO_CUTOFF_DEGREES, SpotLight
from .sun import SunLight
from .table import LightTable, pack_lights
from .uniform_sky import UniformSky

LocalLight = Union[DirectionalLight, PointLight, SpotLight]
"""A light of the lecture's local model."""
LOCAL_LIGHT_TYPES = (DirectionalLight, PointLight, SpotLight)

__all__ = ["ATTENUATION_PRESETS", "DirectionalLight", "DiskLight", "EnvironmentMap", "GradientSky", "LightTable",
           "LocalLight", "LOCAL_LIGHT_TYPES", "MeshEmitter", "NO_CUTOFF_DEGREES", "PointLight", "RectLight",
           "SphereLight", "SpotLight", "SunLight", "UNIT_BRIDGE_FACTOR", "UniformSky", "as_attenuation",
           "distance_attenuation", "pack_lights", "rect_axes", "spot_factor"]
