"""What a job file may say: the scene, the sweeps and animations over its keys, and the outputs.

A job is a TOML file validated with pydantic (unknown keys are errors, as in scene files);
every problem is one :class:`~inei.errors.InputError` line ``job.toml: field: problem``.
Paths in a job are relative to the job file. The format, with examples, is in
``docs/batch.md``; the items a job stands for are planned by :mod:`inei.batch.plan`.

Example::

    scene = "../shininess_series.toml"
    formats = ["png"]

    [set]                               # changed in every item
    "camera.resolution" = [160, 120]

    [sweep.product]                     # every combination
    "materials.shiny.shininess" = [5, 20, 100]
    "lights.0.diffuse" = [[1, 1, 1], [1, 0.6, 0.3]]
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import InputError

MAX_ITEMS = 10_000          # a job with more items needs --yes (yes=True)
MAX_RETRIES = 10
DEFAULT_RETRIES = 2
SCENE_KEY = "scene"         # a sweep over this key renders several scene files
BUFFER_NAMES = ("normal", "depth", "mask")
FORMATS = ("png", "exr")


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class DirectionsSpec(Strict):
    """Unit vectors spread evenly (a Fibonacci lattice) over the sphere, or over the hemisphere around ``pole``."""

    sphere: Optional[int] = Field(None, ge=1, description="this many directions over the whole sphere")
    hemisphere: Optional[int] = Field(None, ge=1, description="this many directions with d · pole ≥ 0")
    pole: tuple[float, float, float] = (0.0, 1.0, 0.0)

    @model_validator(mode="after")
    def _one_count(self):
        if (self.sphere is None) == (self.hemisphere is None):
            raise ValueError("give exactly one of 'sphere' or 'hemisphere' (a number of directions)")
        if not any(self.pole):
            raise ValueError("pole must not have zero length")
        return self


Axis = Union[DirectionsSpec, list[Any]]


def _non_empty(values: dict, what: str) -> dict:
    for key, axis in values.items():
        if isinstance(axis, list) and not axis:
            raise ValueError(f"{what} over '{key}' has no values")
    return values


class SweepSpec(Strict):
    """Keys to vary: ``product`` takes every combination, ``zip`` steps its lists together (one axis)."""

    product: dict[str, Axis] = {}
    zip: dict[str, Axis] = {}

    @field_validator("product")
    @classmethod
    def _product(cls, value):
        return _non_empty(value, "the sweep")

    @field_validator("zip")
    @classmethod
    def _zip(cls, value):
        return _non_empty(value, "the zipped sweep")

    @model_validator(mode="after")
    def _something(self):
        if not self.product and not self.zip:
            raise ValueError("the sweep is empty: give [sweep.product] or [sweep.zip] keys")
        both = set(self.product) & set(self.zip)
        if both:
            raise ValueError(f"'{sorted(both)[0]}' is both in sweep.product and sweep.zip")
        return self


class OrbitSpec(Strict):
    """Turn the scene's value of the key (a point) about ``axis`` through ``center`` by ``degrees`` over the frames."""

    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    degrees: float = 360.0

    @field_validator("axis")
    @classmethod
    def _axis(cls, value):
        if not any(value):
            raise ValueError("must not have zero length")
        return value


class TrackSpec(Strict):
    """One animated key: ``keyframes`` [[frame, value], …] interpolated linearly, or an ``orbit``."""

    key: str
    keyframes: Optional[list[tuple[float, Any]]] = None
    orbit: Optional[OrbitSpec] = None

    @model_validator(mode="after")
    def _one_motion(self):
        if (self.keyframes is None) == (self.orbit is None):
            raise ValueError("give exactly one of 'keyframes' or 'orbit'")
        if self.keyframes is not None:
            if not self.keyframes:
                raise ValueError("keyframes is empty")
            frames = [frame for frame, _ in self.keyframes]
            if frames != sorted(frames) or len(set(frames)) != len(frames):
                raise ValueError("keyframe frames must increase")
        return self


class AnimationSpec(Strict):
    frames: int = Field(..., ge=1, le=MAX_ITEMS)
    fps: float = Field(24.0, gt=0, le=240)
    tracks: list[TrackSpec] = Field(..., min_length=1)


class JobSpec(Strict):
    scene: str
    root: str = Field(".", description="the folder, relative to the job file, that its scenes and every file "
                                       "they name must lie in (symlinks followed)")
    output: Optional[str] = None
    formats: list[Literal["png", "exr"]] = Field(["png"], min_length=1)
    buffers: list[Literal["normal", "depth", "mask"]] = []
    manifest: Literal["parquet", "jsonl"] = "parquet"
    retries: int = Field(DEFAULT_RETRIES, ge=0, le=MAX_RETRIES)
    title: Optional[str] = None
    set: dict[str, Any] = {}
    sweep: Optional[SweepSpec] = None
    animation: Optional[AnimationSpec] = None


class Job:
    """A validated job file: its spec, where it lives, and its folders resolved."""

    def __init__(self, spec: JobSpec, path: Path, output: Optional[Path] = None):
        self.spec = spec
        self.path = path
        self.folder = path.parent
        self.root = (self.folder / spec.root).resolve()
        self.output = Path(output) if output is not None else self.folder / (spec.output or f"{path.stem}_out")

    def resolve(self, relative: str) -> Path:
        """A path of the job file, relative to its folder."""
        return self.folder / relative


def _field(loc: tuple) -> str:
    parts = [str(part) for part in loc if not str(part).startswith(("function-", "list[", "DirectionsSpec"))]
    return ".".join(parts) or "job"


def read_job(path, output: Optional[Path] = None) -> Job:
    """Read and validate a job file; any problem is one :class:`InputError` naming the field."""
    from ..io.scene_file import read_toml

    path = Path(path)
    data = read_toml(path, "job")
    try:
        spec = JobSpec.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        problem = "unknown key" if first["type"] == "extra_forbidden" else first["msg"].removeprefix("Value error, ")
        raise InputError(path, _field(first["loc"]), problem) from None
    return Job(spec, path, output)
