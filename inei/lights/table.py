"""One table of every light in a scene: typed, named arrays, one row per light, for the kernels.

Every kernel reads lights from a :class:`LightTable`: the local model's float32 kernels
(directional, point and spot lights only), Whitted and the path tracer (float64, every
kind). Each field has one meaning; a light leaves the fields its kind does not use at 0.
:func:`pack_lights` fills the table by asking each light's own module (``PACKERS``) to
write its row.
"""
from __future__ import annotations

from typing import NamedTuple, Optional, Sequence

import numpy as np

from . import directional, disk, envmap, gradient_sky, mesh, point, rect, sphere, spot, sun, uniform_sky
from .kinds import INFINITE_KINDS, LOCAL_KINDS, SHAPE_KINDS


class LightTable(NamedTuple):
    """Every light of a scene (E rows), packed for numba.

    Float fields have the table's float type (float32 for the local model, else float64).

    Attributes
    ----------
    kind : (E,) int32
        A code of :mod:`inei.lights.kinds`.
    position : (E, 3)
        Point and spot lights: where the light is; rect, disk and sphere lights: the centre.
    direction : (E, 3)
        Unit. Directional light and sun: the way the light travels; spot light: its axis
        L_dir; rect and disk lights: the normal of the emitting side.
    attenuation : (E, 3)
        (s_c, s_l, s_q) of point and spot lights; (1, 0, 0) for the others.
    spot_exponent : (E,)
        s_exp.
    cos_cutoff : (E,)
        cos(spot_cutoff); −1 (no cone) for every light but a spot light with a cone.
    distance_model, cone_model : (E,) int32
        The falloff models of point and spot lights (:mod:`.falloff`: 0 the lecture's, 1 glTF's).
    inverse_range : (E,)
        1/range of the windowed distance falloff; 0: no range.
    cos_inner : (E,)
        cos(inner_cone) of a smooth spot cone.
    ambient, diffuse, specular : (E, 3)
        L_amb, L_diff and L_spec of the local model's lights.
    intensity : (E, 3)
        Point and spot lights in the path tracer, W/sr: π L_diff (the unit bridge).
    irradiance : (E, 3)
        A directional light in the path tracer, W/m²: π L_diff.
    radiance : (E, 3)
        W/(m² sr) emitted by rect, disk, sphere and mesh lights, the uniform sky and the sun.
    half_u, half_v : (E, 3)
        Half edges of a rect light.
    radius : (E,)
        Disk and sphere lights.
    area : (E,)
        Emitting area of rect, disk, sphere and mesh lights.
    two_sided : (E,) bool
        A rect light that emits from both sides.
    up, zenith, horizon, ground : (E, 3)
        Gradient sky: its up axis and its three radiances.
    cos_half_angle : (E,)
        Sun: cosine of half its angular diameter.
    radiance_scale, cos_rotation, sin_rotation : (E,)
        Environment map: its intensity factor and its rotation about +y.
    envmap_weight : (E,)
        Environment map: the total sampling weight of its texels (0: black, never sampled).
    first_triangle, triangle_count : (E,) int64
        Emissive mesh: its run of rows in ``mesh_triangle`` and ``mesh_cdf``.
    shapes : (S,) int64 or None
        Rows of the lights with an analytic shape (rect, disk, sphere), which rays can hit.
    infinite : (I,) int64 or None
        Rows of the lights at infinity (skies, sun, environment map), seen by escaping rays.
    local : (D,) int64 or None
        Rows of the lecture's lights (directional, point, spot).

    ``shapes``, ``infinite`` and ``local`` are None where the scene has no such light: the
    kernels then compile none of that family's code (:mod:`.dispatch`).
    mesh_triangle : (K,) int64
        Every emissive mesh's triangles (rows of the scene's triangle arrays), run by run.
    mesh_cdf : (K,) float64
        The cumulative area fraction of each triangle within its mesh's run (ending at 1).
    envmap_texels : (H, W + 1, 3) float32
        The environment map's texels, its first column repeated at the end (periodic in u).
    envmap_luminance : (H, W + 1) float32
        The luminance of those texels that sampling follows (MIS-compensated: :mod:`inei.lights.envmap`).
    envmap_cdf : (H − 1, W + 1) float64
        The patches between texel centres: column 0 the cumulative distribution of the
        rows, columns 1 … W the cumulative distribution within each row.
    envmap_guide : (H − 1, 1 + W / 16) int32
        The guide tables of those CDFs: column 0 the rows', the others each row's
        (:func:`inei.lights.envmap._guide`).
    envmap_patch_density : (H − 1, W) float64
        Each patch's P(row) P(column | row) W (H − 1) (:func:`inei.lights.envmap._patch_pdf`).
    """

    kind: np.ndarray
    position: np.ndarray
    direction: np.ndarray
    attenuation: np.ndarray
    spot_exponent: np.ndarray
    cos_cutoff: np.ndarray
    distance_model: np.ndarray
    cone_model: np.ndarray
    inverse_range: np.ndarray
    cos_inner: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    intensity: np.ndarray
    irradiance: np.ndarray
    radiance: np.ndarray
    half_u: np.ndarray
    half_v: np.ndarray
    radius: np.ndarray
    area: np.ndarray
    two_sided: np.ndarray
    up: np.ndarray
    zenith: np.ndarray
    horizon: np.ndarray
    ground: np.ndarray
    cos_half_angle: np.ndarray
    radiance_scale: np.ndarray
    cos_rotation: np.ndarray
    sin_rotation: np.ndarray
    envmap_weight: np.ndarray
    first_triangle: np.ndarray
    triangle_count: np.ndarray
    shapes: Optional[np.ndarray]
    infinite: Optional[np.ndarray]
    local: Optional[np.ndarray]
    mesh_triangle: np.ndarray
    mesh_cdf: np.ndarray
    envmap_texels: np.ndarray
    envmap_luminance: np.ndarray
    envmap_cdf: np.ndarray
    envmap_guide: np.ndarray
    envmap_patch_density: np.ndarray

    def __len__(self) -> int:  # the number of lights, not of fields
        return len(self.kind)


VECTOR_FIELDS = ("position", "direction", "attenuation", "ambient", "diffuse", "specular", "intensity", "irradiance",
                 "radiance", "half_u", "half_v", "up", "zenith", "horizon", "ground")
SCALAR_FIELDS = ("spot_exponent", "cos_cutoff", "inverse_range", "cos_inner", "radius", "area", "cos_half_angle", "radiance_scale", "cos_rotation",
                 "sin_rotation", "envmap_weight")
INDEX_FIELDS = ("first_triangle", "triangle_count")
MODEL_FIELDS = ("distance_model", "cone_model")

# Each light description's module writes its row (``module.pack(light, rows, e)``).
PACKERS = {
    directional.DirectionalLight: directional.pack,
    point.PointLight: point.pack,
    spot.SpotLight: spot.pack,
    rect.RectLight: rect.pack,
    disk.DiskLight: disk.pack,
    sphere.SphereLight: sphere.pack,
    mesh.MeshEmitter: mesh.pack,
    uniform_sky.UniformSky: uniform_sky.pack,
    gradient_sky.GradientSky: gradient_sky.pack,
    sun.SunLight: sun.pack,
    envmap.EnvironmentMap: envmap.pack,
}


class TableRows:
    """The writable arrays of a table being packed, and its runs of mesh triangles and its environment map."""

    def __init__(self, count: int, dtype):
        self.kind = np.zeros(count, np.int32)
        for name in VECTOR_FIELDS:
            setattr(self, name, np.zeros((count, 3), dtype))
        for name in SCALAR_FIELDS:
            setattr(self, name, np.zeros(count, dtype))
        for name in INDEX_FIELDS:
            setattr(self, name, np.zeros(count, np.int64))
        for name in MODEL_FIELDS:
            setattr(self, name, np.zeros(count, np.int32))
        self.two_sided = np.zeros(count, np.bool_)
        self.attenuation[:, 0] = 1.0
        self.cos_cutoff[:] = -1.0
        self.mesh_runs: list[tuple[np.ndarray, np.ndarray]] = []   # (triangles, cdf) per mesh
        self.envmap_tables = None                                 # (texels, luminance, cdf, guide, patch density) of the one map


def pack_lights(lights: Sequence, dtype=np.float64) -> LightTable:
    """Pack lights (any of the kinds in ``PACKERS``) into a :class:`LightTable`, in the given order.

    Raises
    ------
    InputError
        More than one environment map.
    TypeError
        Something that is not a light.
    """
    rows = TableRows(len(lights), dtype)
    for e, light in enumerate(lights):
        packer = PACKERS.get(type(light))
        if packer is None:
            raise TypeError(f"not a light: {light!r}")
        packer(light, rows, e)
    kinds = rows.kind.astype(np.int64)
    if rows.mesh_runs:
        mesh_triangle = np.concatenate([triangles for triangles, _ in rows.mesh_runs]).astype(np.int64)
        mesh_cdf = np.concatenate([cdf for _, cdf in rows.mesh_runs]).astype(np.float64)
    else:
        mesh_triangle, mesh_cdf = np.zeros(0, np.int64), np.zeros(0, np.float64)
    texels, luminance, cdf, guide, density = rows.envmap_tables if rows.envmap_tables is not None else envmap.NO_MAP
    fields = {name: np.ascontiguousarray(getattr(rows, name)) for name in LightTable._fields if hasattr(rows, name)}
    fields.update(shapes=_rows_of(kinds, SHAPE_KINDS), infinite=_rows_of(kinds, INFINITE_KINDS),
                  local=_rows_of(kinds, LOCAL_KINDS), mesh_triangle=np.ascontiguousarray(mesh_triangle),
                  mesh_cdf=np.ascontiguousarray(mesh_cdf), envmap_texels=np.ascontiguousarray(texels),
                  envmap_luminance=np.ascontiguousarray(luminance),
                  envmap_cdf=np.ascontiguousarray(cdf), envmap_guide=np.ascontiguousarray(guide),
                  envmap_patch_density=np.ascontiguousarray(density))
    return LightTable(**fields)


def _rows_of(kinds: np.ndarray, family) -> Optional[np.ndarray]:
    """The rows of the lights whose kind is in ``family``, None if there are none."""
    rows = np.flatnonzero(np.isin(kinds, family)).astype(np.int64)
    return rows if len(rows) else None
