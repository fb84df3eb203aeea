"""The local model's textures: UVs at the samples, texel lookups, textured materials and normals.

Shading reads textures as material parameters (``docs/textures.md``): at each evaluation
point (a sample under Phong shading, a Gouraud corner, a flat face's centroid) with
material m and texels τ,

    K_amb ⊗ τ_amb,  K_diff ⊗ τ_diff,  K_spec ⊗ τ_spec,  K_shi · τ_shi,  L_emi ⊗ τ_emi,

and the normal is the normal map's N' = normalize(x T + y B + z N) with (x, y, z) = 2τ − 1
(x and y times the map's scale), or the bump map's N' = normalize(N − bm (∂h/∂u T + ∂h/∂v B))
with h in texel units. A glTF material's metallicRoughness texture gives m = m_factor · τ_B
and ρ = ρ_factor · τ_G, and the metallic-roughness rule runs per point on them
(:func:`_metallic_roughness_texels`). The equation is then the untextured one on these values: each
textured point gets its own rows in the material table the kernels read
(:func:`textured_shading`), and its perturbed normal in the G-buffer.

Footprints. A sample's texture derivatives are those of its camera ray moved by one
sample spacing, 1/√spp pixel (the samples lie on a √spp grid): its ray and the two shifted
rays meet the plane of its face at three points whose UVs differ by (∂s/∂x, ∂t/∂x) and
(∂s/∂y, ∂t/∂y) (a ray differential, exact for the plane). Gouraud corners and flat
centroids have no footprint: they read level 0 through the magnification filter.

Alpha. A material with an ``alpha`` texture is alpha-tested per sample: where the texel's
alpha is below the cutoff, the sample's ray goes on past that surface (Embree) to the next
one, up to ``MAX_ALPHA_LAYERS`` surfaces.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence

import numpy as np
from numba import njit, prange

from ..budget import require
from ..geometry import visibility
from ..geometry.raster import RayBasis, SampleOffsets, moller_trumbore, readonly
from ..materials import MaterialTable
from ..materials.metallic_roughness import DIELECTRIC_F0, MIN_ALPHA
from ..materials.textures import TEXTURE_SLOTS
from ..textures import TextureTable, pack_textures
from ..textures.sampling import level_of_detail, sample

MAX_ALPHA_LAYERS = 16
ALPHA_RAY_OFFSET = 1e-5   # a continued ray starts this far past the surface, times the scene's size (Embree is float32)
COLOUR_SLOTS = {"ambient": "ambient", "diffuse": "diffuse", "specular": "specular", "emission": "emission"}
SCALAR_DEFAULT_CHANNEL = 0   # R, for K_shi and bump heights
ALPHA_CHANNEL = 3
ROUGHNESS_CHANNEL, METALLIC_CHANNEL = 1, 2   # glTF's metallicRoughness texture: G the roughness, B the metalness
TEXTURED_ROW_BYTES = 2 * (4 * 3 * 4 + 4 + 1 + 4 + 4)  # front and back rows of the columns the local kernels read


class SurfaceUVs(NamedTuple):
    """Texture coordinates at E evaluation points and their footprints.

    Attributes
    ----------
    uv : (E, 2) float64
        (s, t).
    derivatives : (E, 4) float64
        (∂s/∂x, ∂t/∂x, ∂s/∂y, ∂t/∂y) over one sample spacing; 0 where there is no footprint.
    """

    uv: np.ndarray
    derivatives: np.ndarray


@dataclass
class MaterialTextureTable:
    """Every texture the materials use, and which one each material row reads per slot.

    Attributes
    ----------
    textures : TextureTable
    slot_texture : (2M, len(TEXTURE_SLOTS)) int32
        Texture index per material row (fronts then backs, as in the MaterialTable) and
        slot of ``TEXTURE_SLOTS``; −1 where the row has no texture there.
    channel : (T,) int32
        The channel a scalar slot reads from each texture.
    scale : (T,) float64
        Each texture's ``scale``.
    alpha_cutoff : (2M,) float64
    metallic_factor, roughness_factor : (2M,) float64
        glTF's metallicFactor m and roughnessFactor ρ of each row (1 for a classic material),
        which the ``metallic_roughness`` texture's B and G multiply.
    """

    textures: TextureTable
    slot_texture: np.ndarray
    channel: np.ndarray
    scale: np.ndarray
    alpha_cutoff: np.ndarray
    metallic_factor: np.ndarray
    roughness_factor: np.ndarray

    def rows_with(self, slot: str) -> np.ndarray:
        """(2M,) bool: the rows that have a texture in ``slot``."""
        return self.slot_texture[:, TEXTURE_SLOTS.index(slot)] >= 0

    @property
    def textured_rows(self) -> np.ndarray:
        return (self.slot_texture >= 0).any(axis=1)

    @property
    def perturbs_normals(self) -> bool:
        """Whether some row has a normal or bump map (and so needs tangent frames)."""
        return bool(self.rows_with("normal").any() or self.rows_with("bump").any())


def _default_channel(slot: str, ref) -> int:
    if ref.channel is not None:
        return ref.channel
    if slot == "alpha":
        return ALPHA_CHANNEL if ref.image.has_alpha else 0
    return SCALAR_DEFAULT_CHANNEL


def metallic_roughness_factors(rows: Sequence) -> tuple[np.ndarray, np.ndarray]:
    """(m, ρ) of each material row: its glTF factors, 1 for a classic material."""
    metallic = [row.metallic_roughness.metallic if row.metallic_roughness is not None else 1.0 for row in rows]
    roughness = [row.metallic_roughness.roughness if row.metallic_roughness is not None else 1.0 for row in rows]
    return np.array(metallic, np.float64), np.array(roughness, np.float64)


def pack_material_textures(materials: Sequence) -> Optional[MaterialTextureTable]:
    """The textures of ``materials`` and their back materials (rows as ``pack_materials``'),
    or ``None`` when none has any."""
    rows = list(materials) + [material.back_material for material in materials]
    if not any(material.textures for material in rows):
        return None
    refs, index = [], {}
    slot_texture = np.full((len(rows), len(TEXTURE_SLOTS)), -1, np.int32)
    channel, scale = [], []
    for row, material in enumerate(rows):
        for slot, ref in material.textures.items():
            key = (ref, id(ref.image), _default_channel(slot, ref))
            if key not in index:
                index[key] = len(refs)
                refs.append(ref)
                channel.append(key[2])
                scale.append(ref.scale)
            slot_texture[row, TEXTURE_SLOTS.index(slot)] = index[key]
    return MaterialTextureTable(pack_textures(refs), slot_texture, np.array(channel, np.int32),
                                np.array(scale, np.float64),
                                np.array([material.textures.alpha_cutoff for material in rows], np.float64),
                                *metallic_roughness_factors(rows))


INTEGRATORS_WITH_TEXTURES = ("local", "path")


def warn_unread_textures(objects, integrator: str, file: Optional[str] = None) -> bool:
    """Warn, once, when the objects' materials have textures that ``integrator`` does not read yet."""
    if integrator in INTEGRATORS_WITH_TEXTURES:
        return False
    textured = sorted({material.name or "(unnamed)" for scene_object in objects
                       for material in scene_object.mesh.materials if material.textures})
    if textured:
        where = f"{file}: " if file else ""
        warnings.warn(f"{where}materials {', '.join(map(repr, textured[:3]))}{' ...' if len(textured) > 3 else ''}: "
                      f"textures are not used by the {integrator} integrator yet (the local model reads them)",
                      stacklevel=3)
    return bool(textured)


# --- UVs and their footprints ----------------------------------------------------------------

@njit(cache=True, inline="always")
def _ray(rays, x, y, width, height):
    """(origin x, y, z, unit direction x, y, z) of the camera ray through raster point (x, y),
    as Camera.ray_directions (orthographic: from the image plane along −backward)."""
    ndc_x = (x / width * 2.0 - 1.0) * rays.half_width
    ndc_y = (1.0 - y / height * 2.0) * rays.half_height
    right, up, backward, origin = rays.right, rays.up, rays.backward, rays.origin
    d_x = ndc_x * right[0] + ndc_y * up[0] - backward[0]
    d_y = ndc_x * right[1] + ndc_y * up[1] - backward[1]
    d_z = ndc_x * right[2] + ndc_y * up[2] - backward[2]
    o_x, o_y, o_z = origin[0], origin[1], origin[2]
    if rays.orthographic:
        o_x, o_y, o_z = o_x + d_x + backward[0], o_y + d_y + backward[1], o_z + d_z + backward[2]
        d_x, d_y, d_z = -backward[0], -backward[1], -backward[2]
    inverse_length = 1.0 / np.sqrt(d_x * d_x + d_y * d_y + d_z * d_z)
    return o_x, o_y, o_z, d_x * inverse_length, d_y * inverse_length, d_z * inverse_length


@njit(cache=True, inline="always")
def _uv_on_face(ray, positions, faces, uvs, f):
    """(s, t, ok) where ``ray`` (:func:`_ray`'s origin and direction) meets the plane of face f."""
    a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
    t, u, v, ok = moller_trumbore((ray[0], ray[1], ray[2]), (ray[3], ray[4], ray[5]),
                                  (positions[a, 0], positions[a, 1], positions[a, 2]),
                                  (positions[b, 0], positions[b, 1], positions[b, 2]),
                                  (positions[c, 0], positions[c, 1], positions[c, 2]))
    w = 1.0 - u - v
    return (w * uvs[a, 0] + u * uvs[b, 0] + v * uvs[c, 0], w * uvs[a, 1] + u * uvs[b, 1] + v * uvs[c, 1], ok)


@njit(parallel=True, cache=True, error_model="numpy")
def _sample_uvs(face_id, index, shape, positions, faces, uvs, rays, samples, spacing, uv_out, derivatives_out):
    """UVs of the samples ``index`` (flat into (S, H, W) ``shape``) and their ray differentials."""
    sample_count, height, width = shape
    sample_x = samples.x
    sample_y = samples.y
    for m in prange(index.shape[0]):
        n = index[m]
        s_index, pixel = n // (height * width), n % (height * width)
        x, y = pixel % width + sample_x[s_index], pixel // width + sample_y[s_index]
        f = face_id[n]
        s, t, ok = _uv_on_face(_ray(rays, x, y, width, height), positions, faces, uvs, f)
        s_x, t_x, ok_x = _uv_on_face(_ray(rays, x + spacing, y, width, height), positions, faces, uvs, f)
        s_y, t_y, ok_y = _uv_on_face(_ray(rays, x, y + spacing, width, height), positions, faces, uvs, f)
        uv_out[m, 0], uv_out[m, 1] = s, t
        if ok and ok_x and ok_y:
            derivatives_out[m, 0], derivatives_out[m, 1] = s_x - s, t_x - t
            derivatives_out[m, 2], derivatives_out[m, 3] = s_y - s, t_y - t
        else:
            for k in range(4):
                derivatives_out[m, k] = 0.0


def sample_uvs(geometry, hits: visibility.Hits, index, camera, sample_offsets) -> SurfaceUVs:
    """:class:`SurfaceUVs` of the samples ``index`` (flat) of ``hits``."""
    index = readonly(index, np.int64).reshape(-1)
    offsets = np.asarray(sample_offsets, np.float64).reshape(-1, 2)
    spacing = 1.0 / math.sqrt(len(offsets))
    right, up, backward = (readonly(axis, np.float64) for axis in camera.basis())
    half_width, half_height = camera.half_extent
    rays = RayBasis(readonly(camera.position, np.float64), right, up, backward, float(half_width),
                    float(half_height), bool(camera.orthographic))
    uv = np.empty((len(index), 2))
    derivatives = np.empty((len(index), 4))
    _sample_uvs(readonly(hits.face_id, np.int32).reshape(-1), index, hits.shape,
                readonly(geometry.positions, np.float64), readonly(geometry.faces, np.int32),
                readonly(geometry.uvs, np.float64), rays,
                SampleOffsets(readonly(offsets[:, 0], np.float64), readonly(offsets[:, 1], np.float64)),
                spacing, uv, derivatives)
    return SurfaceUVs(uv, derivatives)


def evaluation_uvs(geometry, samples, mode: str, camera, sample_offsets) -> SurfaceUVs:
    """:class:`SurfaceUVs` at a shading mode's evaluation points (samples, corners or centroids)."""
    if mode == "phong":
        return sample_uvs(geometry, samples.hits, samples.sample_index, camera, sample_offsets)
    corners = geometry.uvs[geometry.faces]
    uv = corners.reshape(-1, 2) if mode == "gouraud" else corners.mean(axis=1)
    return SurfaceUVs(np.ascontiguousarray(uv), np.zeros((len(uv), 4)))


def evaluation_tangents(geometry, samples, mode: str) -> np.ndarray:
    """(E, 4) tangents with handedness at a shading mode's evaluation points: interpolated
    at samples (w from the face's first corner), the corners' own, or a face's mean."""
    tangents = geometry.tangents
    corners = tangents[geometry.faces]
    if mode == "phong":
        directions = visibility.interpolate_normals(samples.hits, tangents[:, :3], geometry.faces,
                                                    samples.sample_index, np.float64)
        return np.concatenate([directions, corners[samples.face_ids, 0, 3:]], axis=1)
    if mode == "gouraud":
        return corners.reshape(-1, 4)
    return np.concatenate([corners[:, :, :3].mean(axis=1), corners[:, 0, 3:]], axis=1)


def ensure_uvs(geometry) -> None:
    """Give a geometry without texture coordinates (0, 0) at every vertex."""
    if geometry.uvs is None:
        geometry.uvs = np.zeros((len(geometry.positions), 2))


# --- lookups --------------------------------------------------------------------------------

@njit(parallel=True, cache=True, error_model="numpy")
def _lookups(table, texture_of_row, rows, uv, derivatives, out):
    """out[m] = the texture of row rows[m] at uv[m] (RGBA); 1 where the row has none."""
    for m in prange(rows.shape[0]):
        texture = texture_of_row[rows[m]]
        if texture < 0:
            for c in range(4):
                out[m, c] = 1.0
            continue
        lod = level_of_detail(table, texture, derivatives[m, 0], derivatives[m, 1], derivatives[m, 2],
                              derivatives[m, 3])
        out[m, 0], out[m, 1], out[m, 2], out[m, 3] = sample(table, texture, uv[m, 0], uv[m, 1], lod)


def texels(textures: MaterialTextureTable, slot: str, rows, surface: SurfaceUVs) -> np.ndarray:
    """(E, 4) float32: the ``slot`` texture of each point's material row (1 where it has none)."""
    rows = readonly(rows, np.int64).reshape(-1)
    out = np.empty((len(rows), 4), np.float32)
    table = type(textures.textures)(*(readonly(field, field.dtype) for field in textures.textures))
    _lookups(table, readonly(textures.slot_texture[:, TEXTURE_SLOTS.index(slot)], np.int32), rows,
             readonly(surface.uv, np.float64), readonly(surface.derivatives, np.float64), out)
    return out


def scalar_texels(textures: MaterialTextureTable, slot: str, rows, surface: SurfaceUVs) -> np.ndarray:
    """(E,) float32: each point's scalar of the ``slot`` texture, from its channel (1 where none)."""
    values = texels(textures, slot, rows, surface)
    texture = textures.slot_texture[np.asarray(rows), TEXTURE_SLOTS.index(slot)]
    channel = np.where(texture >= 0, textures.channel[np.maximum(texture, 0)] if len(textures.channel) else 0, 0)
    return np.take_along_axis(values, channel[:, None].astype(np.int64), axis=1)[:, 0]


# --- alpha testing --------------------------------------------------------------------------

def alpha_tested(samples, geometry, textures: MaterialTextureTable, camera, sample_offsets, make_visibility):
    """The visibility with alpha-masked samples' rays continued to the next surface.

    ``make_visibility(hits)`` rebuilds the Visibility from updated hits.
    """
    has_alpha = textures.rows_with("alpha")
    if not has_alpha.any():
        return samples
    hits = samples.hits
    face_id, t, u, v = (array.reshape(-1) for array in (hits.face_id, hits.t, hits.u, hits.v))
    directions = camera.ray_directions(np.asarray(sample_offsets, np.float64).reshape(-1, 2)).reshape(-1, 3)
    extent = float(np.ptp(geometry.positions, axis=0).max()) if len(geometry.positions) else 1.0
    offset = ALPHA_RAY_OFFSET * max(extent, 1e-30)
    caster = None
    pending = hits.covered()
    for _ in range(MAX_ALPHA_LAYERS):
        pending = pending[has_alpha[geometry.face_materials[face_id[pending]]]]
        if len(pending) == 0:
            break
        rows = geometry.face_materials[face_id[pending]]
        surface = sample_uvs(geometry, hits, pending, camera, sample_offsets)
        alpha = scalar_texels(textures, "alpha", rows, surface)
        masked = pending[alpha < textures.alpha_cutoff[rows]]
        if len(masked) == 0:
            break
        caster = caster or visibility.RayCaster(geometry.positions, geometry.faces)
        start = t[masked].astype(np.float64) + offset
        origins = np.asarray(camera.position) + start[:, None] * directions[masked]
        next_face, next_t, next_u, next_v = caster.intersect(origins, directions[masked])
        face_id[masked] = next_face
        t[masked] = np.where(next_face >= 0, start + next_t, np.inf)
        u[masked], v[masked] = next_u, next_v
        pending = masked[next_face >= 0]
    if caster is not None:
        caster.close()
    return make_visibility(hits)


# --- textured materials and normals ---------------------------------------------------------

@dataclass
class TexturedShading:
    """What the kernels shade a textured frame with, and the texels it came from.

    Attributes
    ----------
    materials : MaterialTable
        The scene's rows, then one front row per textured point (and its back row) with
        the textured values. Only the columns the local kernels read have the new rows.
    material_ids : (E,) int32
        Each evaluation point's front row.
    normals : (E, 3) float32
        Normals, normal- or bump-mapped where the material has such a map.
    texels : dict of str to (K, 4) float32
        The texels per slot at the K textured points (front material), for ``explain``.
    textured : (E,) bool
        Which points are textured (their rows follow the scene's).
    """

    materials: MaterialTable
    material_ids: np.ndarray
    normals: np.ndarray
    texels: dict
    textured: np.ndarray


LOCAL_COLUMNS = ("ambient", "diffuse", "specular", "shininess", "emission", "specular_model", "phong")


def _perturbed_normals(textures, rows, surface, normals, tangent_frames):
    """Normal-mapped and bump-mapped normals at the points (module docstring)."""
    normals = np.asarray(normals, np.float64).copy()
    mapped = textures.rows_with("normal")[rows]
    bumped = textures.rows_with("bump")[rows] & ~mapped
    if not (mapped.any() or bumped.any()):
        return normals, {}
    N = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    tangents = np.asarray(tangent_frames, np.float64)
    T = tangents[:, :3] - np.einsum("ec,ec->e", tangents[:, :3], N)[:, None] * N   # Gram-Schmidt at the point
    T /= np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-30)
    B = np.where(tangents[:, 3:] < 0, -1.0, 1.0) * np.cross(N, T)
    found = {}
    if mapped.any():
        texel = texels(textures, "normal", rows[mapped], SurfaceUVs(surface.uv[mapped], surface.derivatives[mapped]))
        scale = textures.scale[textures.slot_texture[rows[mapped], TEXTURE_SLOTS.index("normal")]]
        x, y, z = (2.0 * texel[:, c] - 1.0 for c in range(3))
        x, y = x * scale, y * scale
        normals[mapped] = x[:, None] * T[mapped] + y[:, None] * B[mapped] + z[:, None] * N[mapped]
        found["normal"] = (mapped, texel)
    if bumped.any():
        bump_rows = rows[bumped]
        texture = textures.slot_texture[bump_rows, TEXTURE_SLOTS.index("bump")]
        first = textures.textures.first_level[texture]
        texel_size = np.stack([1.0 / textures.textures.level_width[first],
                               1.0 / textures.textures.level_height[first]], axis=1)
        uv = surface.uv[bumped]
        no_footprint = np.zeros((len(uv), 4))
        height = lambda du, dv: scalar_texels(textures, "bump", bump_rows, SurfaceUVs(  # noqa: E731
            uv + texel_size * (du, dv), no_footprint)).astype(np.float64)
        dh_du = 0.5 * (height(1, 0) - height(-1, 0))   # per texel, central differences on level 0
        dh_dv = 0.5 * (height(0, 1) - height(0, -1))
        bm = textures.scale[texture]
        normals[bumped] = N[bumped] - (bm * dh_du)[:, None] * T[bumped] - (bm * dh_dv)[:, None] * B[bumped]
        found["bump"] = (bumped, np.stack([dh_du, dh_dv, height(0, 0), np.ones(len(uv))], axis=1).astype(np.float32))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=N.copy(), where=length > 0), found


def _metallic_roughness_texels(table, textures, rows, uv: SurfaceUVs, mapped, columns, side) -> np.ndarray:
    """Apply the metallic-roughness rule per texel to the points ``mapped`` (their rows have a
    metallicRoughness texture) in ``columns``' ``side`` entries; return the texels (1 elsewhere).

    With c = c_factor ⊗ τ_base, m = m_factor · τ_B and ρ = ρ_factor · τ_G (glTF's channels),
    the rule of :mod:`inei.materials.metallic_roughness` gives K_diff = K_amb = (1 − m) c,
    K_spec = F0 = (1 − m) 0.04 + m c and K_shi = 2/α² − 2, α = max(ρ², α_min).
    """
    points = np.flatnonzero(mapped)
    where = SurfaceUVs(uv.uv[points], uv.derivatives[points])
    point_rows = rows[points]
    texel = texels(textures, "metallic_roughness", point_rows, where).astype(np.float64)
    c = table.base_color[point_rows].astype(np.float64) * texels(textures, "diffuse", point_rows, where)[:, :3]
    m = (textures.metallic_factor[point_rows] * texel[:, METALLIC_CHANNEL])[:, None]
    rho = textures.roughness_factor[point_rows] * texel[:, ROUGHNESS_CHANNEL]
    alpha = np.maximum(rho ** 2, MIN_ALPHA)
    values = {"diffuse": (1.0 - m) * c, "ambient": (1.0 - m) * c, "specular": (1.0 - m) * DIELECTRIC_F0 + m * c,
              "shininess": 2.0 / alpha ** 2 - 2.0}
    for name, value in values.items():
        column = np.array(columns[name][side], copy=True)
        column[points] = value
        columns[name][side] = column
    found = np.ones((len(rows), 4), np.float32)
    found[points] = texel
    return found


def textured_shading(table: MaterialTable, textures: MaterialTextureTable, material_ids, normals, surface: SurfaceUVs,
                     tangent_frames=None) -> TexturedShading:
    """The material rows and normals of textured evaluation points (module docstring).

    Parameters
    ----------
    table : MaterialTable
        The scene's materials (2M rows), as the local kernels take them.
    textures : MaterialTextureTable
        Their textures.
    material_ids : (E,) int
        Each point's front row.
    normals : (E, 3)
        Each point's normal as seen from the front.
    surface : SurfaceUVs
        The points' UVs.
    tangent_frames : (E, 4) or None
        Interpolated tangents with handedness; needed where a material has a normal or bump map.
    """
    material_ids = np.asarray(material_ids, np.int64)
    count = table.material_count
    textured = textures.textured_rows[material_ids] | textures.textured_rows[count + material_ids]
    points = np.flatnonzero(textured)
    require(len(points) * TEXTURED_ROW_BYTES, f"material rows for {len(points)} textured points")
    fronts = material_ids[points]
    backs = count + fronts
    uv = SurfaceUVs(surface.uv[points], surface.derivatives[points])
    found: dict = {}
    columns = {}
    for name in LOCAL_COLUMNS:
        base = getattr(table, name)
        columns[name] = [base[:count], base[fronts], base[count:], base[backs]]
    # A back row without textures of its own (no back material) reads the front's texels again.
    same_back = {slot: np.array_equal(textures.slot_texture[fronts, k], textures.slot_texture[backs, k])
                 for k, slot in enumerate(TEXTURE_SLOTS)}
    for side, rows in ((1, fronts), (3, backs)):  # the textured front rows, then the back rows
        for slot, column in COLOUR_SLOTS.items():
            if textures.rows_with(slot)[rows].any():
                texel = found[slot] if side == 3 and same_back[slot] else texels(textures, slot, rows, uv)
                columns[column][side] = columns[column][side] * texel[:, :3]   # K ⊗ τ
                if side == 1:
                    found[slot] = texel
        if textures.rows_with("shininess")[rows].any():
            value = found["shininess"][:, 0] if side == 3 and same_back["shininess"] else \
                scalar_texels(textures, "shininess", rows, uv)
            columns["shininess"][side] = columns["shininess"][side] * value   # K_shi · τ
            if side == 1:
                found["shininess"] = np.repeat(value[:, None], 4, axis=1)
        mapped = textures.rows_with("metallic_roughness")[rows] & table.microfacet[rows].astype(bool)
        if mapped.any():
            texel = _metallic_roughness_texels(table, textures, rows, uv, mapped, columns, side)
            if side == 1:
                found["metallic_roughness"] = texel
    new = {name: np.ascontiguousarray(np.concatenate(parts).astype(getattr(table, name).dtype))
           for name, parts in columns.items()}
    rows_total = count + len(points)
    new["back"] = np.concatenate([np.arange(rows_total, 2 * rows_total)] * 2).astype(np.int32)
    ids = material_ids.copy()
    ids[points] = count + np.arange(len(points))
    out_normals = np.asarray(normals, np.float32)
    if len(points) and tangent_frames is not None:
        perturbed, maps = _perturbed_normals(textures, fronts, uv, np.asarray(normals)[points],
                                             np.asarray(tangent_frames)[points])
        out_normals = out_normals.copy()
        out_normals[points] = perturbed
        for slot, (where, texel) in maps.items():
            full = np.ones((len(points), 4), np.float32)
            full[where] = texel
            found[slot] = full
    return TexturedShading(table._replace(**new), ids.astype(np.int32), np.ascontiguousarray(out_normals, np.float32),
                           found, textured)
