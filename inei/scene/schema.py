"""The native TOML scene format, validated with pydantic.

This module only describes what a scene file may say; :mod:`inei.scene.build` turns a
validated description into a :class:`~inei.scene.build.Scene`. Angles are in degrees at
this boundary. Every table rejects unknown keys.

Example::

    [camera]
    position = [0, 0, 5]
    look_at = [0, 0, 0]
    fov = 40
    resolution = [512, 512]

    [render]
    specular = "blinn"

    [materials.red]
    diffuse = [0.8, 0.1, 0.1]
    specular = [0.5, 0.5, 0.5]
    shininess = 32

    [[lights]]
    type = "point"
    position = [2, 2, 4]
    attenuation = "constant"

    [[objects]]
    primitive = "sphere"
    material = "red"
"""
from __future__ import annotations

import math
from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, Strict as StrictType, field_validator, model_validator

from ..errors import InputError
from ..limits import (MAX_COLOUR, MAX_COORDINATE, MAX_DEPTH, MAX_EXPONENT, MAX_INTENSITY, MAX_IOR, MAX_LIGHTS,
                      MAX_REFLECTANCE, MAX_RESOLUTION, MAX_SEED, MAX_SPP, MAX_SUBDIVISIONS, MIN_IOR, MIN_SUN_DIAMETER, bounded_rgb)

# Numbers are strict: a bool or a string is not a number, a float is not an integer.
Real = Annotated[float, StrictType()]
Vector3 = tuple[Real, Real, Real]
Colour = Union[Real, tuple[Real, Real, Real]]
NonNegativeColour = Colour
Intensity = Annotated[float, StrictType(), Field(ge=0, le=MAX_INTENSITY, allow_inf_nan=False)]
Exponent = Annotated[float, StrictType(), Field(ge=0, le=MAX_EXPONENT, allow_inf_nan=False)]
Length = Annotated[float, StrictType(), Field(gt=0, le=MAX_COORDINATE, allow_inf_nan=False)]
PixelCount = Annotated[int, StrictType(), Field(ge=1, le=MAX_RESOLUTION)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _finite(value, name="value"):
    """Finite numbers of magnitude at most MAX_COORDINATE (positions, sizes, angles)."""
    items = value if isinstance(value, (tuple, list)) else (value,)
    for item in items:
        if not math.isfinite(item):
            raise ValueError(f"{name} must be finite (got {value!r})")
        if abs(item) > MAX_COORDINATE:
            raise ValueError(f"{name} must lie in [-{MAX_COORDINATE:g}, {MAX_COORDINATE:g}] (got {value!r})")
    return value


def _non_negative(value, maximum=MAX_COLOUR):
    """A colour in [0, maximum]: the check ``Material`` and the lights make (inei.limits.bounded_rgb)."""
    try:
        bounded_rgb(value, "colour", maximum)
    except InputError as error:
        raise ValueError(error.problem) from None
    return value


def _non_zero(value):
    _finite(value)
    if all(item == 0 for item in value):
        raise ValueError("must not have zero length")
    return value


class CameraSpec(Strict):
    position: Vector3 = (0.0, 0.0, 5.0)
    look_at: Vector3 = (0.0, 0.0, 0.0)
    up: Vector3 = (0.0, 1.0, 0.0)
    fov: float = Field(40.0, gt=0, lt=180, description="vertical field of view, degrees")
    resolution: tuple[PixelCount, PixelCount] = Field((512, 512), description=f"pixels, each in [1, {MAX_RESOLUTION}]")
    projection: Literal["perspective", "orthographic"] = "perspective"
    view_height: Length = Field(2.0, description="orthographic: the view's height in scene units")

    @field_validator("position", "look_at")
    @classmethod
    def _finite_vectors(cls, value):
        return _finite(value)

    @field_validator("up")
    @classmethod
    def _up(cls, value):
        return _non_zero(value)

    @field_validator("resolution")
    @classmethod
    def _resolution(cls, value):
        if value[0] < 1 or value[1] < 1:
            raise ValueError(f"must be positive (got {list(value)})")
        return value


class RenderSpec(Strict):
    integrator: Literal["local", "whitted", "path", "ao"] = "local"
    specular: Optional[Literal["blinn", "phong"]] = None
    convention: Literal["lecture", "opengl"] = "lecture"
    shading: Literal["phong", "gouraud", "flat"] = "phong"
    spp: Annotated[int, StrictType()] = Field(1, ge=1, le=MAX_SPP)
    global_ambient: NonNegativeColour = 0.0
    background: NonNegativeColour = 0.0
    local_viewer: Annotated[bool, StrictType()] = True
    two_sided: Annotated[bool, StrictType()] = False
    clamp: Optional[Annotated[bool, StrictType()]] = None
    separate_specular: Annotated[bool, StrictType()] = False
    encoding: Literal["auto", "clamp", "srgb"] = "auto"
    max_depth: Annotated[int, StrictType()] = Field(8, ge=0, le=MAX_DEPTH)
    seed: Annotated[int, StrictType()] = Field(0, ge=0, le=MAX_SEED)
    sampling: Literal["uniform", "adaptive"] = "uniform"
    ao_distance: Real = Field(1.0, gt=0)
    blinn_match: Literal["none", "rule", "fit"] = "none"

    @field_validator("global_ambient", "background")
    @classmethod
    def _colours(cls, value):
        return _non_negative(value)


class SubsurfaceSpec(Strict):
    albedo: Optional[Colour] = None
    mean_free_path: Optional[Colour] = None
    sigma_s: Optional[Colour] = None
    sigma_a: Optional[Colour] = None
    anisotropy: Real = Field(0.0, gt=-1, lt=1)

    @model_validator(mode="after")
    def _one_parameterisation(self):
        by_albedo = self.albedo is not None or self.mean_free_path is not None
        by_sigma = self.sigma_s is not None or self.sigma_a is not None
        if by_albedo and by_sigma:
            raise ValueError("give albedo and mean_free_path, or sigma_s and sigma_a, not both")
        for name in ("albedo", "mean_free_path", "sigma_s", "sigma_a"):
            value = getattr(self, name)
            if value is not None:
                _non_negative(value, MAX_COORDINATE)
        if self.albedo is not None:
            items = self.albedo if isinstance(self.albedo, tuple) else (self.albedo,)
            if any(a > 1 for a in items):
                raise ValueError(f"albedo must lie in [0, 1] (got {self.albedo!r})")
        return self


class MaterialSpec(Strict):
    ambient: NonNegativeColour = 0.2
    diffuse: NonNegativeColour = 0.8
    specular: NonNegativeColour = 0.0
    shininess: Exponent = 0.0
    emission: NonNegativeColour = 0.0
    specular_model: Optional[Literal["blinn", "phong"]] = None
    back: Optional[str] = None
    mirror: NonNegativeColour = 0.0
    transmission: NonNegativeColour = 0.0
    ior: Real = Field(1.0, ge=MIN_IOR, le=MAX_IOR, allow_inf_nan=False)
    subsurface: Optional[SubsurfaceSpec] = None

    @field_validator("ambient", "diffuse", "specular", "emission")
    @classmethod
    def _colours(cls, value):
        return _non_negative(value)

    @field_validator("mirror", "transmission")
    @classmethod
    def _fractions(cls, value):
        return _non_negative(value, MAX_REFLECTANCE)

    @field_validator("shininess", "ior")
    @classmethod
    def _finite_scalars(cls, value):
        return _finite(value)


Attenuation = Union[Literal["constant", "inverse", "physical"], tuple[float, float, float]]


class _LightColours(Strict):
    ambient: NonNegativeColour = 0.0
    diffuse: Optional[NonNegativeColour] = None
    specular: Optional[NonNegativeColour] = None
    color: NonNegativeColour = 1.0
    intensity: Intensity = 1.0

    @field_validator("ambient", "diffuse", "specular", "color")
    @classmethod
    def _colours(cls, value):
        return _non_negative(value) if value is not None else value


def _attenuation(value):
    if isinstance(value, tuple):
        _non_negative(value)
        if not any(value):
            raise ValueError("coefficients must not all be zero")
    return value


class DirectionalLightSpec(_LightColours):
    type: Literal["directional"]
    direction: Vector3 = (0.0, 0.0, -1.0)

    _direction = field_validator("direction")(classmethod(lambda cls, v: _non_zero(v)))


class PointLightSpec(_LightColours):
    type: Literal["point"]
    position: Vector3 = (0.0, 0.0, 1.0)
    attenuation: Attenuation = "constant"
    distance_falloff: Literal["lecture", "windowed"] = "lecture"
    range: Optional[Length] = Field(None, description="windowed falloff: where d reaches 0 (none: 1/r²)")

    _position = field_validator("position")(classmethod(lambda cls, v: _finite(v)))
    _att = field_validator("attenuation")(classmethod(lambda cls, v: _attenuation(v)))


class SpotLightSpec(PointLightSpec):
    type: Literal["spot"]
    direction: Vector3 = (0.0, 0.0, -1.0)
    spot_exponent: Exponent = 0.0
    spot_cutoff: Real = Field(180.0, description="degrees, in [0, 90] or 180 for none")
    cone_falloff: Literal["lecture", "smooth"] = "lecture"
    inner_cone: float = Field(0.0, ge=0, lt=90, description="smooth cone: degrees where C_spot reaches 1")

    _direction = field_validator("direction")(classmethod(lambda cls, v: _non_zero(v)))

    @field_validator("spot_cutoff")
    @classmethod
    def _cutoff(cls, value):
        if not (0 <= value <= 90 or value == 180):
            raise ValueError(f"must lie in [0, 90] degrees or be 180 (got {value})")
        return value


class _Emitter(Strict):
    radiance: NonNegativeColour = 1.0
    intensity: Intensity = 1.0

    @field_validator("radiance")
    @classmethod
    def _radiance(cls, value):
        return _non_negative(value)


class RectLightSpec(_Emitter):
    type: Literal["rect"]
    position: Vector3
    normal: Vector3 = (0.0, -1.0, 0.0)
    size: tuple[Real, Real] = Field((1.0, 1.0), description="each > 0 (checked by RectLight)")
    two_sided: bool = False

    _normal = field_validator("normal")(classmethod(lambda cls, v: _non_zero(v)))


class DiskLightSpec(_Emitter):
    type: Literal["disk"]
    position: Vector3
    normal: Vector3 = (0.0, -1.0, 0.0)
    radius: Real = Field(0.5, description="> 0 (checked by the light)")

    _normal = field_validator("normal")(classmethod(lambda cls, v: _non_zero(v)))


class SphereLightSpec(_Emitter):
    type: Literal["sphere"]
    position: Vector3
    radius: Real = Field(0.5, description="> 0 (checked by the light)")


class SkyLightSpec(_Emitter):
    type: Literal["sky"]


class GradientSkySpec(Strict):
    type: Literal["gradient_sky"]
    zenith: NonNegativeColour = (0.3, 0.5, 1.0)
    horizon: NonNegativeColour = (1.0, 1.0, 1.0)
    ground: NonNegativeColour = 0.0
    up: Vector3 = (0.0, 1.0, 0.0)
    intensity: Intensity = 1.0

    @field_validator("zenith", "horizon", "ground")
    @classmethod
    def _colours(cls, value):
        return _non_negative(value)


class SunLightSpec(_Emitter):
    type: Literal["sun"]
    direction: Vector3 = (0.0, -1.0, 0.0)
    angular_diameter: Real = Field(0.53, ge=MIN_SUN_DIAMETER, lt=180, description="degrees")
    irradiance: Optional[NonNegativeColour] = Field(
        None, description="W/m² on a surface facing the sun; replaces radiance (the disk's) when given")

    _direction = field_validator("direction")(classmethod(lambda cls, v: _non_zero(v)))
    _irradiance = field_validator("irradiance")(classmethod(lambda cls, v: _non_negative(v) if v is not None else v))


class EnvironmentMapSpec(Strict):
    type: Literal["envmap"]
    path: str
    intensity: Intensity = 1.0
    rotation: Real = Field(0.0, ge=-MAX_COORDINATE, le=MAX_COORDINATE, allow_inf_nan=False,
                           description="degrees about the up axis")


LightSpec = Annotated[
    Union[DirectionalLightSpec, PointLightSpec, SpotLightSpec, RectLightSpec, DiskLightSpec,
          SphereLightSpec, SkyLightSpec, GradientSkySpec, SunLightSpec, EnvironmentMapSpec],
    Field(discriminator="type"),
]

class ObjectSpec(Strict):
    mesh: Optional[str] = None
    primitive: Optional[Literal["sphere", "plane", "box", "teapot"]] = None
    material: Optional[str] = None
    materials: dict[str, str] = Field({}, description="a mesh file's own materials replaced by scene materials: "
                                                       "{MESH_MATERIAL = SCENE_MATERIAL}")
    translate: Vector3 = (0.0, 0.0, 0.0)
    rotate: Vector3 = Field((0.0, 0.0, 0.0), description="degrees about x, then y, then z")
    scale: Union[Real, Vector3] = 1.0
    normals: Literal["smooth", "flat"] = "smooth"
    radius: Optional[Length] = None
    segments: Optional[Annotated[int, StrictType()]] = Field(None, ge=3, le=MAX_SUBDIVISIONS)
    rings: Optional[Annotated[int, StrictType()]] = Field(None, ge=2, le=MAX_SUBDIVISIONS)
    size: Optional[Union[Real, tuple[Real, Real], Vector3]] = Field(
        None, description="box: (x, y, z); plane: (x, z) or a scalar; each > 0")
    subdivisions: Optional[Annotated[int, StrictType()]] = Field(None, ge=1, le=MAX_SUBDIVISIONS)
    name: Optional[str] = None

    @field_validator("translate", "rotate")
    @classmethod
    def _vectors(cls, value):
        return _finite(value)

    @field_validator("size")
    @classmethod
    def _size(cls, value):
        if value is not None:
            _finite(value)
            items = value if isinstance(value, tuple) else (value,)
            if any(item <= 0 for item in items):
                raise ValueError(f"must be > 0 (got {value!r})")
        return value

    @field_validator("scale")
    @classmethod
    def _scale(cls, value):
        _finite(value)
        items = value if isinstance(value, tuple) else (value,)
        if any(item == 0 for item in items):
            raise ValueError(f"must not be zero (got {value!r})")
        return value

    @model_validator(mode="after")
    def _one_source(self):
        if (self.mesh is None) == (self.primitive is None):
            raise ValueError("give exactly one of 'mesh' (a file) or 'primitive'")
        if self.materials and (self.mesh is None or self.material is not None):
            raise ValueError("'materials' replaces a mesh file's own materials: not with 'primitive' or 'material'")
        return self


class SceneSpec(Strict):
    camera: CameraSpec = CameraSpec()
    render: RenderSpec = RenderSpec()
    materials: dict[str, MaterialSpec] = {}
    lights: list[LightSpec] = Field([], max_length=MAX_LIGHTS)
    objects: list[ObjectSpec] = []
    title: Optional[str] = None
    description: Optional[str] = None


def _tuples_as_draft_7(node):
    """pydantic's tuples (``prefixItems``, draft 2020-12) as draft 7's ``items`` arrays, everywhere in ``node``."""
    if isinstance(node, dict):
        node = {key: _tuples_as_draft_7(value) for key, value in node.items()}
        if "prefixItems" in node:
            node["items"] = node.pop("prefixItems")
        return node
    if isinstance(node, list):
        return [_tuples_as_draft_7(item) for item in node]
    return node


def scene_json_schema() -> dict:
    """The JSON Schema (draft 7) of a scene file, from :class:`SceneSpec`: every table, key, default and bound.

    Draft 7, the newest that TOML editors' schema support (Taplo, Even Better TOML) reads in
    full, so that they complete and check scene files with it; ``inei schema`` prints it.
    """
    document = _tuples_as_draft_7(SceneSpec.model_json_schema(mode="validation"))
    document["title"] = "inei scene file"
    document["description"] = "A scene for the inei renderer: camera, render settings, materials, lights, objects."
    return {"$schema": "http://json-schema.org/draft-07/schema#", **document}
