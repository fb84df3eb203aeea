"""Light sources of the path tracer: area lights, skies, the sun and environment maps.

Units: radiance L in W/(m² sr), intensity I in W/sr, irradiance E in W/m². Every emitter
has a Python description (a frozen dataclass, built from a scene file by
:func:`build_emitter`) and is packed into :class:`EmitterArrays`, which the numba
functions below sample and evaluate:

==================  ==================================================  =======================
emitter             emits                                               sampled (NEE) by
==================  ==================================================  =======================
RectLight           L on its front side (both with ``two_sided``)        area, uniform
DiskLight           L on its front side                                 area, concentric map
SphereLight         L outward                                           visible cone (outside)
emissive mesh       a material's emission L_emi (MTL ``Ke``), front     area, triangle ∝ area
                    faces (counter-clockwise winding) only
UniformSky          L from every direction                              cosine about the normal
GradientSky         zenith–horizon blend above the horizon, ground      cosine about the normal
                    below
SunLight            L inside a cone of ``angular_diameter``             uniform in the cone
EnvironmentMap      an equirectangular image × ``intensity``            ∝ luminance × sin θ
point, spot         I = π L_diff (see below), d(r) and C_spot           delta
directional         E = π L_diff                                        delta
==================  ==================================================  =======================

The unit bridge. The local model's diffuse term of a point light is
I_diff = K_diff L_diff cos θ · d(r); the path tracer's is f_r I cos θ d(r) with the
Lambert f_r = K_diff / π. They agree when the point light's intensity is I = π L_diff:
a local light of diffuse colour L_diff has intensity π L_diff W/sr here (a directional
light: irradiance π L_diff W/m²). The distance attenuation d = 1/(s_c + s_l r + s_q r²)
is kept as given; the ``physical`` preset (0, 0, 1) is the inverse-square law. The
lights' ambient and specular colours are not used by the path tracer.

Environment maps use Mitsuba 3's frame: y is up, a direction d = (x, y, z) is looked up
at u = atan2(x, −z) / 2π (mod 1), v = arccos(y) / π, with texel centres at
u = (i + ½)/W and v = j/(H − 1), bilinearly interpolated (as Mitsuba's ``envmap``), and
then rotated by ``rotation`` degrees about +y. Analytic area lights (rect, disk, sphere)
are black where they do not emit: they absorb and occlude but do not reflect.
"""
from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np
from numba import njit

from .errors import InputError
from .sampling import (square_to_cosine_hemisphere, square_to_triangle, square_to_uniform_cone,
                       square_to_uniform_disk_concentric, uniform_cone_pdf)
from .vecmath import FASTMATH, INV_PI, LUMINANCE_WEIGHTS, TWO_PI, add, dot, length, neg, normalize, scale, sub, to_world

UNIT_BRIDGE_FACTOR = math.pi
"""A local light of diffuse colour L_diff has intensity (irradiance) π L_diff in the path tracer."""

# --- emitter kinds and the columns of the emitter table -------------------------------------
RECT, DISK, SPHERE, MESH, POINT, SPOT, DIRECTIONAL, UNIFORM_SKY, GRADIENT_SKY, SUN, ENVMAP = range(11)
KIND_NAMES = ("rect", "disk", "sphere", "mesh", "point", "spot", "directional", "sky", "gradient_sky", "sun",
              "envmap")
SHAPE_KINDS = (RECT, DISK, SPHERE)
INFINITE_KINDS = (UNIFORM_SKY, GRADIENT_SKY, SUN, ENVMAP)
DELTA_KINDS = (POINT, SPOT, DIRECTIONAL)

KIND = 0                        # every row: the kind, then its parameters, then RADIANCE
RADIANCE = 17                   # L (area lights, skies, sun), π L_diff (local lights), intensity (envmap)
EMITTER_FIELDS = 20
# rect: centre, normal, half extents along the two edges, area, two-sided flag
CENTRE, NORMAL, HALF_U, HALF_V, AREA, TWO_SIDED = 1, 4, 7, 10, 13, 14
RADIUS = 7                      # disk (after CENTRE, NORMAL); sphere uses RADIUS too
MESH_OFFSET, MESH_COUNT, MESH_AREA = 1, 2, 3
POSITION, ATTENUATION, SPOT_DIRECTION, SPOT_EXPONENT, COS_CUTOFF = 1, 4, 7, 10, 11
TRAVEL_DIRECTION = 1            # directional
UP, ZENITH, HORIZON, GROUND = 1, 4, 7, 10
TO_SUN, COS_HALF_ANGLE = 1, 4
COS_ROTATION, SIN_ROTATION, ENV_WIDTH, ENV_HEIGHT, ENV_TOTAL_WEIGHT = 1, 2, 3, 4, 5
MESH_TRIANGLE, MESH_CDF = 0, 1  # columns of EmitterArrays.mesh

SHADOW_RAY_SHRINK = 1e-4        # shadow rays stop this fraction short of the light
DIRECTIONAL_DISTANCE = np.inf

EmitterArrays = namedtuple("EmitterArrays", ["table", "mesh", "lists", "env_grid", "env_dist"])
EmitterArrays.__doc__ = """Every emitter of a scene, packed for numba in few arrays (kernels pass them on cheaply).

table : (E, EMITTER_FIELDS) float64
    Per emitter: its kind, its geometry (see the column constants) and RADIANCE.
mesh : (K, 2) float64
    All emissive meshes' triangles, one run per mesh emitter: the BVH triangle index and
    the cumulative area fraction within the run (ending at 1).
lists : int64
    [S, I, the S emitters with an analytic shape (intersected by rays), the I infinite
    emitters (seen by rays that escape)].
env_grid : (H, W + 1, 3) float32
    Environment map texels, first column repeated at the end (periodic in u).
env_dist : (H − 1, W + 1) float64
    The patches between texel centres: column 0 the cumulative distribution of the rows,
    columns 1 … W the cumulative distribution within each row.
"""


# --- Python descriptions --------------------------------------------------------------------

def _rgb(value, name="radiance") -> tuple[float, float, float]:
    array = np.broadcast_to(np.asarray(value, dtype=float), (3,))
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if np.any(array < 0):
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


def _unit(value, name) -> tuple[float, float, float]:
    array = np.asarray(value, dtype=float).reshape(3)
    norm = float(np.linalg.norm(array))
    if not np.isfinite(norm) or norm == 0:
        raise ValueError(f"{name} must be a finite non-zero vector, got {value!r}")
    return tuple(float(c) for c in array / norm)


def rect_axes(normal) -> tuple[np.ndarray, np.ndarray]:
    """The edge directions (u, v) of a rectangle facing ``normal``: u ⟂ n, v = n × u.

    u = normalize(n × z), or n × x when n is (anti)parallel to z: a ceiling light facing
    −y gets edges along −x and −z, a light facing z edges along y and −x.
    """
    n = np.asarray(normal, dtype=float)
    reference = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    u = np.cross(n, reference)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


@dataclass(frozen=True)
class RectLight:
    """A rectangle of ``size`` = (width along u, height along v), centred at ``position``."""

    position: tuple
    normal: tuple = (0.0, -1.0, 0.0)
    size: tuple = (1.0, 1.0)
    radiance: tuple = (1.0, 1.0, 1.0)
    two_sided: bool = False

    def __post_init__(self):
        object.__setattr__(self, "normal", _unit(self.normal, "normal"))
        object.__setattr__(self, "radiance", _rgb(self.radiance))
        if not (len(self.size) == 2 and all(math.isfinite(s) and s > 0 for s in self.size)):
            raise ValueError(f"size must be two positive lengths (zero area otherwise), got {self.size!r}")

    @property
    def area(self) -> float:
        return float(self.size[0] * self.size[1])

    def corners(self) -> np.ndarray:
        """(4, 3) corners, counter-clockwise seen from the front."""
        u, v = rect_axes(self.normal)
        hu, hv = u * self.size[0] / 2, v * self.size[1] / 2
        c = np.asarray(self.position, float)
        return np.array([c - hu - hv, c + hu - hv, c + hu + hv, c - hu + hv])


@dataclass(frozen=True)
class DiskLight:
    """A disk of ``radius`` centred at ``position``, emitting toward ``normal``."""

    position: tuple
    normal: tuple = (0.0, -1.0, 0.0)
    radius: float = 0.5
    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "normal", _unit(self.normal, "normal"))
        object.__setattr__(self, "radiance", _rgb(self.radiance))
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"radius must be > 0 (zero area otherwise), got {self.radius!r}")

    @property
    def area(self) -> float:
        return math.pi * self.radius ** 2


@dataclass(frozen=True)
class SphereLight:
    """A sphere of ``radius`` at ``position`` emitting ``radiance`` outward."""

    position: tuple
    radius: float = 0.5
    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "radiance", _rgb(self.radiance))
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"radius must be > 0 (zero area otherwise), got {self.radius!r}")

    @property
    def area(self) -> float:
        return 4.0 * math.pi * self.radius ** 2


@dataclass(frozen=True)
class UniformSky:
    """Radiance ``radiance`` from every direction (Mitsuba's ``constant`` emitter)."""

    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "radiance", _rgb(self.radiance))


@dataclass(frozen=True)
class GradientSky:
    """L(ω) = horizon + (zenith − horizon) (ω·up) above the horizon, ``ground`` below."""

    zenith: tuple = (0.3, 0.5, 1.0)
    horizon: tuple = (1.0, 1.0, 1.0)
    ground: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)

    def __post_init__(self):
        for name in ("zenith", "horizon", "ground"):
            object.__setattr__(self, name, _rgb(getattr(self, name), name))
        object.__setattr__(self, "up", _unit(self.up, "up"))

    def radiance_at(self, directions) -> np.ndarray:
        """(…, 3) radiance toward unit ``directions`` (…, 3) (NumPy reference)."""
        s = np.asarray(directions) @ np.asarray(self.up)
        blend = np.asarray(self.horizon) + (np.asarray(self.zenith) - np.asarray(self.horizon)) * np.maximum(s, 0)[..., None]
        return np.where((s >= 0)[..., None], blend, np.asarray(self.ground))


@dataclass(frozen=True)
class SunLight:
    """The sun: radiance ``radiance`` inside a cone of ``angular_diameter`` degrees.

    ``direction`` is the way sunlight travels (−direction points at the sun). A surface
    facing the sun receives the irradiance E = π L sin²(angular_diameter / 2).
    """

    direction: tuple = (0.0, -1.0, 0.0)
    angular_diameter: float = 0.53
    radiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "direction", _unit(self.direction, "direction"))
        object.__setattr__(self, "radiance", _rgb(self.radiance))
        if not 0 < self.angular_diameter < 180:
            raise ValueError(f"angular_diameter must lie in (0, 180) degrees, got {self.angular_diameter!r}")

    @property
    def cos_half_angle(self) -> float:
        return math.cos(math.radians(self.angular_diameter) / 2)

    @property
    def irradiance(self) -> tuple:
        """E = π L sin²θ_s on a surface facing the sun (W/m²)."""
        factor = math.pi * math.sin(math.radians(self.angular_diameter) / 2) ** 2
        return tuple(c * factor for c in self.radiance)

    @staticmethod
    def radiance_for_irradiance(irradiance, angular_diameter: float) -> tuple:
        """The disk radiance L = E / (π sin²θ_s) that gives irradiance E."""
        factor = math.pi * math.sin(math.radians(angular_diameter) / 2) ** 2
        return tuple(float(c) / factor for c in np.broadcast_to(np.asarray(irradiance, float), (3,)))


@dataclass(frozen=True)
class EnvironmentMap:
    """An equirectangular HDR image around the scene (see the module docstring for the frame)."""

    path: str
    intensity: float = 1.0
    rotation: float = 0.0
    image: Optional[np.ndarray] = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.image is None:
            from .io.envmap import read_envmap

            object.__setattr__(self, "image", read_envmap(self.path))
        if not (math.isfinite(self.intensity) and self.intensity >= 0):
            raise ValueError(f"intensity must be >= 0, got {self.intensity!r}")


# --- scene file -> emitter ------------------------------------------------------------------

def build_emitter(spec, base_dir, file, field_name: str):
    """The emitter of a ``[[lights]]`` entry that is not a local light.

    Raises
    ------
    InputError
        ``(file, field, problem)``: zero area, negative radiance, a missing or corrupt
        environment map.
    """
    kind = spec.type
    try:
        if kind in ("rect", "disk", "sphere", "sky", "sun"):
            radiance = np.asarray(_rgb(spec.radiance)) * spec.intensity
        if kind == "rect":
            return RectLight(spec.position, spec.normal, tuple(spec.size), tuple(radiance), spec.two_sided)
        if kind == "disk":
            return DiskLight(spec.position, spec.normal, spec.radius, tuple(radiance))
        if kind == "sphere":
            return SphereLight(spec.position, spec.radius, tuple(radiance))
        if kind == "sky":
            return UniformSky(tuple(radiance))
        if kind == "gradient_sky":
            k = spec.intensity
            return GradientSky(tuple(np.asarray(_rgb(spec.zenith, "zenith")) * k),
                               tuple(np.asarray(_rgb(spec.horizon, "horizon")) * k),
                               tuple(np.asarray(_rgb(spec.ground, "ground")) * k), spec.up)
        if kind == "sun":
            irradiance = getattr(spec, "irradiance", None)
            if irradiance is not None:
                radiance = np.asarray(SunLight.radiance_for_irradiance(_rgb(irradiance, "irradiance"),
                                                                       spec.angular_diameter)) * spec.intensity
            return SunLight(spec.direction, spec.angular_diameter, tuple(radiance))
        if kind == "envmap":
            path = Path(base_dir) / spec.path
            if not path.is_file():
                raise InputError(file, f"{field_name}.path", f"environment map not found: {path}")
            try:
                return EnvironmentMap(str(path), spec.intensity, spec.rotation)
            except InputError as error:
                raise InputError(file, f"{field_name}.path", f"{path}: {error.problem}") from None
    except ValueError as error:
        if isinstance(error, InputError):
            raise
        problem = str(error)
        name = problem.split(" ", 1)[0]
        raise InputError(file, f"{field_name}.{name}" if hasattr(spec, name) else field_name, problem) from None
    raise InputError(file, f"{field_name}.type", f"unknown light type {kind!r}")


# --- packing --------------------------------------------------------------------------------

def _envmap_tables(image: np.ndarray):
    """Mitsuba-style padded grid and the patch distribution of an (H, W, 3) image.

    A patch lies between four texel centres; its weight is the mean luminance of its
    corners times sin θ at its centre, so that sampling ∝ weight is ∝ L sin θ and every
    patch where the bilinear radiance is not zero can be sampled.
    """
    height, width = image.shape[:2]
    grid = np.concatenate([image, image[:, :1]], axis=1).astype(np.float32)
    lum = grid.astype(np.float64) @ np.array(LUMINANCE_WEIGHTS)
    corner_mean = 0.25 * (lum[:-1, :-1] + lum[:-1, 1:] + lum[1:, :-1] + lum[1:, 1:])
    theta_centre = math.pi * (np.arange(height - 1) + 0.5) / (height - 1)
    weights = corner_mean * np.sin(theta_centre)[:, None]
    row_weight = weights.sum(axis=1)
    total = float(row_weight.sum())
    dist = np.empty((height - 1, width + 1))
    if total <= 0:
        dist[:, 0] = np.linspace(1.0 / (height - 1), 1.0, height - 1)
        dist[:, 1:] = np.linspace(1.0 / width, 1.0, width)
        return grid, dist, 0.0
    dist[:, 0] = np.cumsum(row_weight) / total
    safe = np.where(row_weight > 0, row_weight, 1.0)
    dist[:, 1:] = np.cumsum(weights, axis=1) / safe[:, None]
    dist[row_weight <= 0, 1:] = np.linspace(1.0 / width, 1.0, width)
    dist[-1, 0] = 1.0
    dist[:, -1] = 1.0
    return grid, dist, total


def pack_emitters(emitters, local_lights=(), mesh_emitters=()) -> EmitterArrays:
    """Pack emitters for the kernels.

    Parameters
    ----------
    emitters : sequence
        :class:`RectLight`, :class:`DiskLight`, :class:`SphereLight`, :class:`UniformSky`,
        :class:`GradientSky`, :class:`SunLight`, :class:`EnvironmentMap` (at most one).
    local_lights : sequence
        :class:`~inei.lights.PointLight`, ``SpotLight``, ``DirectionalLight`` (unit bridge).
    mesh_emitters : sequence of (triangles, areas, radiance)
        Per emissive mesh: BVH triangle indices (K,), their areas (K,) and L_emi.
    """
    from .lights import DirectionalLight, PointLight, SpotLight

    rows = []
    mesh_rows = []
    env = None

    def add_emitter(kind, values: dict, radiance):
        row = np.zeros(EMITTER_FIELDS)
        row[KIND] = kind
        for column, value in values.items():
            value = np.atleast_1d(np.asarray(value, float))
            row[column:column + len(value)] = value
        row[RADIANCE:RADIANCE + 3] = np.broadcast_to(np.asarray(radiance, float), (3,))
        rows.append(row)

    for emitter in emitters:
        if isinstance(emitter, RectLight):
            u, v = rect_axes(emitter.normal)
            add_emitter(RECT, {CENTRE: emitter.position, NORMAL: emitter.normal, HALF_U: u * emitter.size[0] / 2,
                               HALF_V: v * emitter.size[1] / 2, AREA: emitter.area,
                               TWO_SIDED: float(emitter.two_sided)}, emitter.radiance)
        elif isinstance(emitter, DiskLight):
            add_emitter(DISK, {CENTRE: emitter.position, NORMAL: emitter.normal, RADIUS: emitter.radius,
                               AREA: emitter.area}, emitter.radiance)
        elif isinstance(emitter, SphereLight):
            add_emitter(SPHERE, {CENTRE: emitter.position, RADIUS: emitter.radius, AREA: emitter.area},
                        emitter.radiance)
        elif isinstance(emitter, UniformSky):
            add_emitter(UNIFORM_SKY, {}, emitter.radiance)
        elif isinstance(emitter, GradientSky):
            add_emitter(GRADIENT_SKY, {UP: emitter.up, ZENITH: emitter.zenith, HORIZON: emitter.horizon,
                                       GROUND: emitter.ground}, emitter.zenith)
        elif isinstance(emitter, SunLight):
            add_emitter(SUN, {TO_SUN: -np.asarray(emitter.direction), COS_HALF_ANGLE: emitter.cos_half_angle},
                        emitter.radiance)
        elif isinstance(emitter, EnvironmentMap):
            if env is not None:
                raise InputError(None, "lights", "a scene may have one environment map")
            env = _envmap_tables(emitter.image)
            rotation = math.radians(emitter.rotation)
            height, width = emitter.image.shape[:2]
            add_emitter(ENVMAP, {COS_ROTATION: math.cos(rotation), SIN_ROTATION: math.sin(rotation),
                                 ENV_WIDTH: width, ENV_HEIGHT: height, ENV_TOTAL_WEIGHT: env[2]},
                        emitter.intensity)
        else:
            raise TypeError(f"not an emitter: {emitter!r}")
    for light in local_lights:
        power = UNIT_BRIDGE_FACTOR * np.asarray(light.diffuse, float)
        if isinstance(light, SpotLight):
            add_emitter(SPOT, {POSITION: light.position, ATTENUATION: light.attenuation,
                               SPOT_DIRECTION: light.direction, SPOT_EXPONENT: light.spot_exponent,
                               COS_CUTOFF: light.cos_cutoff}, power)
        elif isinstance(light, PointLight):
            add_emitter(POINT, {POSITION: light.position, ATTENUATION: light.attenuation}, power)
        elif isinstance(light, DirectionalLight):
            add_emitter(DIRECTIONAL, {TRAVEL_DIRECTION: light.direction}, power)
        else:
            raise TypeError(f"not a local light: {light!r}")
    offset = 0
    for triangles, areas, radiance in mesh_emitters:
        areas = np.asarray(areas, float)
        total = float(areas.sum())
        add_emitter(MESH, {MESH_OFFSET: offset, MESH_COUNT: len(areas), MESH_AREA: total}, radiance)
        cdf = np.cumsum(areas) / total
        cdf[-1] = 1.0
        mesh_rows.append(np.stack([np.asarray(triangles, float), cdf], axis=1))
        offset += len(areas)
    table = np.asarray(rows, float).reshape(-1, EMITTER_FIELDS)
    kinds = table[:, KIND].astype(int)
    shapes = np.flatnonzero(np.isin(kinds, SHAPE_KINDS))
    infinite = np.flatnonzero(np.isin(kinds, INFINITE_KINDS))
    if env is None:
        env = (np.zeros((2, 3, 3), np.float32), np.ones((1, 3)), 0.0)
    return EmitterArrays(
        table=np.ascontiguousarray(table),
        mesh=np.ascontiguousarray(np.concatenate(mesh_rows) if mesh_rows else np.zeros((0, 2))),
        lists=np.concatenate([[len(shapes), len(infinite)], shapes, infinite]).astype(np.int64),
        env_grid=np.ascontiguousarray(env[0]), env_dist=np.ascontiguousarray(env[1]))


# --- numba: helpers ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def unowned_emitters(em, unowned):
    """``em`` rebuilt from views that are not reference-counted (``unowned`` makes one)."""
    return EmitterArrays(unowned(em.table), unowned(em.mesh), unowned(em.lists), unowned(em.env_grid),
                         unowned(em.env_dist))


@njit(cache=True, inline="always")
def emitter_count(em):
    return em.table.shape[0]


@njit(cache=True, inline="always")
def kind_of(table, e):
    return int(table[e, KIND])


@njit(cache=True, inline="always")
def shape_count(em):
    """How many emitters have an analytic shape; the k-th is ``shape_at(em, k)``."""
    return em.lists[0]


@njit(cache=True, inline="always")
def shape_at(em, k):
    return em.lists[2 + k]


@njit(cache=True, inline="always")
def infinite_count(em):
    """How many infinite emitters there are; the k-th is ``infinite_at(em, k)``."""
    return em.lists[1]


@njit(cache=True, inline="always")
def infinite_at(em, k):
    return em.lists[2 + em.lists[0] + k]


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _vec(table, e, column):
    return (table[e, column], table[e, column + 1], table[e, column + 2])


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _radiance(table, e):
    return (table[e, RADIANCE], table[e, RADIANCE + 1], table[e, RADIANCE + 2])


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _search_cdf(cdf, column, start, count, u):
    """Smallest row i in [start, start + count) with u < cdf[i, column] (binary search)."""
    lo, hi = start, start + count - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if u < cdf[mid, column]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _rescale(u, cdf, column, row, first_row):
    """Reuse the uniform number that picked ``row``: its position inside the row's CDF step, in [0, 1]."""
    lo = cdf[row - 1, column] if row > first_row else 0.0
    return min(max((u - lo) / max(cdf[row, column] - lo, 1e-300), 0.0), 1.0)


@njit(fastmath=FASTMATH, cache=True)
def _intersect_sphere(centre, radius, o, d, t_min):
    """First t > t_min of the ray o + t d (d unit) on the sphere, inf if none."""
    oc = sub(o, centre)
    b = dot(oc, d)
    c = dot(oc, oc) - radius * radius
    disc = b * b - c
    if disc < 0.0:
        return np.inf
    root = math.sqrt(disc)
    t = -b - root
    if t > t_min:
        return t
    t = -b + root
    if t > t_min:
        return t
    return np.inf


# --- numba: analytic shapes -------------------------------------------------------------------

@njit(fastmath=FASTMATH, cache=True)
def intersect_shape(table, e, o, d, t_min, t_max):
    """Distance along the ray to analytic emitter ``e`` (rect, disk, sphere) in (t_min, t_max), else inf."""
    kind = kind_of(table, e)
    if kind == SPHERE:
        t = _intersect_sphere(_vec(table, e, CENTRE), table[e, RADIUS], o, d, t_min)
        return t if t < t_max else np.inf
    n = _vec(table, e, NORMAL)
    denominator = dot(d, n)
    if denominator == 0.0:
        return np.inf
    c = _vec(table, e, CENTRE)
    t = dot(sub(c, o), n) / denominator
    if not (t_min < t < t_max):
        return np.inf
    q = sub(add(o, scale(d, t)), c)
    if kind == RECT:
        hu = _vec(table, e, HALF_U)
        hv = _vec(table, e, HALF_V)
        if abs(dot(q, hu)) <= dot(hu, hu) and abs(dot(q, hv)) <= dot(hv, hv):
            return t
        return np.inf
    if dot(q, q) <= table[e, RADIUS] * table[e, RADIUS]:
        return t
    return np.inf


@njit(fastmath=FASTMATH, cache=True)
def shape_normal(table, e, x):
    """Outward (front) normal of analytic emitter ``e`` at its point ``x``."""
    if kind_of(table, e) == SPHERE:
        return normalize(sub(x, _vec(table, e, CENTRE)))
    return _vec(table, e, NORMAL)


@njit(fastmath=FASTMATH, cache=True)
def shape_emission(table, e, x, d):
    """Radiance leaving analytic emitter ``e`` at ``x`` back along the ray direction ``d``."""
    cos_light = -dot(d, shape_normal(table, e, x))
    if cos_light > 0.0 or (kind_of(table, e) == RECT and table[e, TWO_SIDED] > 0.5 and cos_light < 0.0):
        return _radiance(table, e)
    return (0.0, 0.0, 0.0)


@njit(fastmath=FASTMATH, cache=True)
def shape_pdf(table, e, ref, x, d):
    """Solid-angle density of :func:`sample_emitter` for analytic emitter ``e`` having hit ``x``
    from ``ref`` along ``d`` (not counting the emitter choice)."""
    if kind_of(table, e) == SPHERE:
        to_centre = sub(_vec(table, e, CENTRE), ref)
        dc2 = dot(to_centre, to_centre)
        r = table[e, RADIUS]
        if dc2 > r * r:
            return uniform_cone_pdf(math.sqrt(max(0.0, 1.0 - r * r / dc2)))
        return 0.0
    to_x = sub(x, ref)
    cos_light = abs(dot(d, _vec(table, e, NORMAL)))
    if cos_light == 0.0:
        return 0.0
    return dot(to_x, to_x) / (cos_light * table[e, AREA])


@njit(fastmath=FASTMATH, cache=True, inline="always")
def mesh_pdf(table, e, ref, x, d, n_light):
    """Solid-angle density of sampling mesh emitter ``e`` at ``x``: d² / (A_total |cos θ_l|)."""
    to_x = sub(x, ref)
    cos_light = abs(dot(d, n_light))
    if cos_light == 0.0:
        return 0.0
    return dot(to_x, to_x) / (cos_light * table[e, MESH_AREA])


# --- numba: infinite emitters ----------------------------------------------------------------

@njit(fastmath=FASTMATH, cache=True, inline="always")
def _env_local(table, e, d):
    """World direction to the map's own frame (undo the rotation about +y)."""
    c, s = table[e, COS_ROTATION], table[e, SIN_ROTATION]
    return (c * d[0] - s * d[2], d[1], s * d[0] + c * d[2])


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _env_world(table, e, d):
    c, s = table[e, COS_ROTATION], table[e, SIN_ROTATION]
    return (c * d[0] + s * d[2], d[1], -s * d[0] + c * d[2])


@njit(fastmath=FASTMATH, cache=True)
def _env_uv(local):
    u = math.atan2(local[0], -local[2]) * (0.5 / math.pi)
    u -= math.floor(u)
    v = math.acos(min(1.0, max(-1.0, local[1]))) / math.pi
    return u, v


@njit(fastmath=FASTMATH, cache=True)
def _env_patch(table, e, u, v):
    """(column x, row y, fractional parts) of (u, v) on the texel-centre grid."""
    width = int(table[e, ENV_WIDTH])
    height = int(table[e, ENV_HEIGHT])
    x = u * width - 0.5
    x -= math.floor(x / width) * width
    y = v * (height - 1)
    ix = min(int(x), width - 1)
    iy = min(int(y), height - 2)
    return ix, iy, x - ix, y - iy


@njit(fastmath=FASTMATH, cache=True)
def envmap_radiance(table, env_grid, e, d):
    """Bilinearly interpolated radiance of the environment map toward world direction ``d``."""
    u, v = _env_uv(_env_local(table, e, d))
    ix, iy, fx, fy = _env_patch(table, e, u, v)
    g = env_grid
    k = table[e, RADIANCE]
    w00, w10, w01, w11 = (1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy
    out0 = k * (w00 * g[iy, ix, 0] + w10 * g[iy, ix + 1, 0] + w01 * g[iy + 1, ix, 0] + w11 * g[iy + 1, ix + 1, 0])
    out1 = k * (w00 * g[iy, ix, 1] + w10 * g[iy, ix + 1, 1] + w01 * g[iy + 1, ix, 1] + w11 * g[iy + 1, ix + 1, 1])
    out2 = k * (w00 * g[iy, ix, 2] + w10 * g[iy, ix + 1, 2] + w01 * g[iy + 1, ix, 2] + w11 * g[iy + 1, ix + 1, 2])
    return (out0, out1, out2)


@njit(fastmath=FASTMATH, cache=True)
def envmap_pdf(table, env_dist, e, d):
    """Solid-angle density of :func:`sample_envmap` toward world direction ``d``.

    p(ω) = p(u, v) / (2π² sin θ) with p(u, v) = P(row) P(column | row) W (H − 1): the
    probability of the patch over its area 1 / (W (H − 1)) in the unit square.
    """
    if table[e, ENV_TOTAL_WEIGHT] <= 0.0:
        return 0.0
    local = _env_local(table, e, d)
    u, v = _env_uv(local)
    ix, iy, fx, fy = _env_patch(table, e, u, v)
    sin_theta = math.sqrt(max(0.0, 1.0 - local[1] * local[1]))
    if sin_theta <= 0.0:
        return 0.0
    p_row = env_dist[iy, 0] - (env_dist[iy - 1, 0] if iy > 0 else 0.0)
    p_column = env_dist[iy, 1 + ix] - (env_dist[iy, ix] if ix > 0 else 0.0)
    pdf_uv = p_row * p_column * table[e, ENV_WIDTH] * (table[e, ENV_HEIGHT] - 1.0)
    return pdf_uv / (2.0 * math.pi * math.pi * sin_theta)


@njit(fastmath=FASTMATH, cache=True)
def sample_envmap(table, env_dist, e, u1, u2):
    """Direction toward the map ∝ luminance × sin θ: a patch by the row then column CDF, uniform inside it."""
    width = int(table[e, ENV_WIDTH])
    rows = int(table[e, ENV_HEIGHT]) - 1
    iy = _search_cdf(env_dist, 0, 0, rows, u1)
    fy = _rescale(u1, env_dist, 0, iy, 0)
    # the column CDF of row iy lies in env_dist[iy, 1:]: search it as a one-row table
    lo, hi = 0, width - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if u2 < env_dist[iy, 1 + mid]:
            hi = mid
        else:
            lo = mid + 1
    ix = lo
    column_lo = env_dist[iy, ix] if ix > 0 else 0.0
    fx = min(max((u2 - column_lo) / max(env_dist[iy, 1 + ix] - column_lo, 1e-300), 0.0), 1.0)
    u = (ix + 0.5 + fx) / width
    u -= math.floor(u)
    v = (iy + fy) / rows
    theta = math.pi * v
    phi = TWO_PI * u
    sin_theta = math.sin(theta)
    local = (sin_theta * math.sin(phi), math.cos(theta), -sin_theta * math.cos(phi))
    return _env_world(table, e, local)


@njit(fastmath=FASTMATH, cache=True)
def gradient_sky_radiance(table, e, d):
    s = dot(d, _vec(table, e, UP))
    if s < 0.0:
        return _vec(table, e, GROUND)
    zenith = _vec(table, e, ZENITH)
    horizon = _vec(table, e, HORIZON)
    return add(horizon, scale(sub(zenith, horizon), s))


@njit(fastmath=FASTMATH, cache=True)
def _sky_emission(table, env_grid, env_dist, e, d, n):
    kind = kind_of(table, e)
    if kind == UNIFORM_SKY:
        return _radiance(table, e), max(dot(d, n), 0.0) * INV_PI
    if kind == GRADIENT_SKY:
        return gradient_sky_radiance(table, e, d), max(dot(d, n), 0.0) * INV_PI
    if kind == SUN:
        cos_max = table[e, COS_HALF_ANGLE]
        if dot(d, _vec(table, e, TO_SUN)) >= cos_max:
            return _radiance(table, e), uniform_cone_pdf(cos_max)
        return (0.0, 0.0, 0.0), 0.0
    return envmap_radiance(table, env_grid, e, d), envmap_pdf(table, env_dist, e, d)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def infinite_emission(em, e, d, n):
    """Radiance of infinite emitter ``e`` toward direction ``d`` and the density with which
    :func:`sample_emitter` (for a point with normal ``n``) picks ``d``, not counting the
    emitter choice."""
    return _sky_emission(em.table, em.env_grid, em.env_dist, e, d, n)


# --- numba: sampling ------------------------------------------------------------------------

@njit(fastmath=FASTMATH, cache=True, inline="always")
def _area_sample(y, n_light, ref, two_sided):
    """(ω_i, distance, solid-angle factor d²/|cos θ_l|, front-facing) for a point sampled on a surface."""
    to_light = sub(y, ref)
    dist2 = dot(to_light, to_light)
    dist = math.sqrt(dist2)
    if dist == 0.0:
        return (0.0, 0.0, 1.0), 0.0, 0.0, False
    wi = scale(to_light, 1.0 / dist)
    cos_light = -dot(wi, n_light)
    visible = cos_light > 0.0 or (two_sided and cos_light < 0.0)
    if cos_light == 0.0:
        return wi, dist, 0.0, False
    return wi, dist, dist2 / abs(cos_light), visible


@njit(fastmath=FASTMATH, cache=True)
def _sample_shape(table, e, ref, u1, u2):
    """Rect and disk: a uniform point on the area; sphere: a uniform direction in its cone."""
    zero = (0.0, 0.0, 0.0)
    kind = kind_of(table, e)
    if kind == SPHERE:
        c = _vec(table, e, CENTRE)
        r = table[e, RADIUS]
        to_centre = sub(c, ref)
        dc2 = dot(to_centre, to_centre)
        if dc2 <= r * r:
            # Inside the sphere: no light sampling (BSDF sampling finds the sphere, with MIS weight 1)
            return (0.0, 0.0, 1.0), 0.0, zero, 0.0
        cos_max = math.sqrt(max(0.0, 1.0 - r * r / dc2))
        axis = scale(to_centre, 1.0 / math.sqrt(dc2))
        wi = to_world(square_to_uniform_cone(u1, u2, cos_max), axis)
        t = _intersect_sphere(c, r, ref, wi, 0.0)
        if t == np.inf:  # grazing: numerically just outside
            t = math.sqrt(max(dc2 - r * r, 0.0))
        return wi, t, _radiance(table, e), uniform_cone_pdf(cos_max)
    n_light = _vec(table, e, NORMAL)
    if kind == RECT:
        y = add(_vec(table, e, CENTRE), add(scale(_vec(table, e, HALF_U), 2.0 * u1 - 1.0),
                                            scale(_vec(table, e, HALF_V), 2.0 * u2 - 1.0)))
        two_sided = table[e, TWO_SIDED] > 0.5
    else:
        dx, dy = square_to_uniform_disk_concentric(u1, u2)
        r = table[e, RADIUS]
        y = add(_vec(table, e, CENTRE), to_world((dx * r, dy * r, 0.0), n_light))
        two_sided = False
    wi, dist, factor, visible = _area_sample(y, n_light, ref, two_sided)
    if not visible:
        return wi, dist, zero, 0.0
    return wi, dist, _radiance(table, e), factor / table[e, AREA]


@njit(fastmath=FASTMATH, cache=True, inline="always")
def _sample_mesh(table, mesh, triangles, triangle_normals, e, ref, u1, u2):
    """A triangle ∝ area (the run's CDF), then a uniform point on it."""
    offset, count = int(table[e, MESH_OFFSET]), int(table[e, MESH_COUNT])
    k = _search_cdf(mesh, MESH_CDF, offset, count, u1)
    u1 = _rescale(u1, mesh, MESH_CDF, k, offset)
    tri = int(mesh[k, MESH_TRIANGLE])
    b1, b2 = square_to_triangle(u1, u2)
    y = (triangles[tri, 0, 0] + b1 * triangles[tri, 1, 0] + b2 * triangles[tri, 2, 0],
         triangles[tri, 0, 1] + b1 * triangles[tri, 1, 1] + b2 * triangles[tri, 2, 1],
         triangles[tri, 0, 2] + b1 * triangles[tri, 1, 2] + b2 * triangles[tri, 2, 2])
    n_light = (float(triangle_normals[tri, 0]), float(triangle_normals[tri, 1]), float(triangle_normals[tri, 2]))
    wi, dist, factor, visible = _area_sample(y, n_light, ref, False)
    if not visible:
        return wi, dist, (0.0, 0.0, 0.0), 0.0
    return wi, dist, _radiance(table, e), factor / table[e, MESH_AREA]


@njit(fastmath=FASTMATH, cache=True)
def _sample_delta(table, e, ref):
    """Point and spot: I d(r) C_spot toward the light; directional: E along −direction."""
    zero = (0.0, 0.0, 0.0)
    kind = kind_of(table, e)
    if kind == DIRECTIONAL:
        return neg(_vec(table, e, TRAVEL_DIRECTION)), DIRECTIONAL_DISTANCE, _radiance(table, e)
    to_light = sub(_vec(table, e, POSITION), ref)
    dist = length(to_light)
    if dist == 0.0:
        return (0.0, 0.0, 1.0), 0.0, zero
    wi = scale(to_light, 1.0 / dist)
    # d = 1 / (s_c + s_l r + s_q r²)
    denominator = table[e, ATTENUATION] + table[e, ATTENUATION + 1] * dist + table[e, ATTENUATION + 2] * dist * dist
    attenuation = 1.0 / max(denominator, 1e-12)
    if kind == SPOT:
        # C_spot = max(−L·L_dir, 0)^s_exp inside the cutoff cone
        cos_to_axis = -dot(wi, _vec(table, e, SPOT_DIRECTION))
        cos_cutoff = table[e, COS_CUTOFF]
        if cos_cutoff > -1.0 and cos_to_axis < cos_cutoff:
            return wi, dist, zero
        attenuation *= max(cos_to_axis, 0.0) ** table[e, SPOT_EXPONENT]
    return wi, dist, scale(_radiance(table, e), attenuation)


@njit(fastmath=FASTMATH, cache=True)
def _sample_sky(table, env_grid, env_dist, e, n, u1, u2):
    """Skies: cosine about the normal; sun: uniform in its cone; envmap: ∝ L sin θ."""
    kind = kind_of(table, e)
    if kind == SUN:
        cos_max = table[e, COS_HALF_ANGLE]
        wi = to_world(square_to_uniform_cone(u1, u2, cos_max), _vec(table, e, TO_SUN))
        return wi, _radiance(table, e), uniform_cone_pdf(cos_max)
    if kind == ENVMAP:
        wi = sample_envmap(table, env_dist, e, u1, u2)
    else:
        wi = to_world(square_to_cosine_hemisphere(u1, u2), n)
    L, pdf = _sky_emission(table, env_grid, env_dist, e, wi, n)
    return wi, L, pdf


@njit(fastmath=FASTMATH, cache=True, inline="always")
def sample_emitter(em, triangles, triangle_normals, e, ref, n, u1, u2):
    """Sample a direction from point ``ref`` (shading normal ``n``) toward emitter ``e``.

    ``triangles`` and ``triangle_normals`` are the scene's (T, 3, 3) v0/e1/e2 and (T, 3)
    unit geometric normals, for emissive meshes.

    Returns
    -------
    wi : 3-tuple
        Unit direction toward the light.
    distance : float
        To the sampled light point (inf for directional, sun, sky, envmap).
    Li : 3-tuple
        Incident radiance; for delta lights the intensity × d(r) C_spot (point, spot) or
        the irradiance (directional), so that the contribution is f_r Li cos θ / pdf.
    pdf : float
        Solid-angle density (1 for delta lights), not counting the emitter choice.
    delta : bool
        A delta light (point, spot, directional).
    """
    table = em.table
    kind = kind_of(table, e)
    if kind == RECT or kind == DISK or kind == SPHERE:
        wi, dist, Li, pdf = _sample_shape(table, e, ref, u1, u2)
        return wi, dist, Li, pdf, False
    if kind == MESH:
        wi, dist, Li, pdf = _sample_mesh(table, em.mesh, triangles, triangle_normals, e, ref, u1, u2)
        return wi, dist, Li, pdf, False
    if kind == POINT or kind == SPOT or kind == DIRECTIONAL:
        wi, dist, Li = _sample_delta(table, e, ref)
        return wi, dist, Li, 1.0, True
    wi, Li, pdf = _sample_sky(table, em.env_grid, em.env_dist, e, n, u1, u2)
    return wi, np.inf, Li, pdf, False
