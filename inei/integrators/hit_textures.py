"""Textures at ray hits, for the path tracer: UVs, the textured material, normal maps, cut-outs.

At a hit on triangle T with barycentrics (u, v) (Embree's, or the BVH's), the texture
coordinates are interpolated as the positions are, (s, t) = (1 − u − v) uv_0 + u uv_1 + v uv_2,
and every texture of the material row is read there by :func:`inei.textures.sampling.sample`
with the magnification filter on level 0 (bilinear for glTF's ``linear``, the sampler's wrap
modes honoured): the path tracer's many samples per pixel filter the image themselves.

The textured material (:func:`textured_material`) is the row with the texels applied, as in
the local model (``docs/textures.md``):

    K_amb ⊗ τ_amb,  K_diff ⊗ τ_diff,  K_spec ⊗ τ_spec,  K_shi · τ_shi,  L_emi ⊗ τ_emi,

and, for a glTF metallic-roughness row, c ⊗ τ_diff (the base colour texture),
m = m_factor · τ_B and ρ = ρ_factor · τ_G (the metallicRoughness texture, linear), so
α = max(ρ², α_min). The glossy lobe's normalisation follows the textured K_shi. A
metallic-roughness row's lobe probability is chosen again for the texel's m and c (a texel
may have a diffuse base where the factors have none); a classic row's component
probabilities stay the row's, which keeps the estimate unbiased (a texture only scales a
component that the factors already have).
The row is written into the thread's one-row table (:func:`new_material_row`), which the
BSDF then reads as row 0.

Normal maps: N' = normalize(x T + y B + z N), (x, y, z) = 2τ − 1 with x and y times the
map's scale, T the interpolated tangent made orthogonal to N again, B = w (N × T)
(MikkTSpace's convention, :mod:`inei.geometry.tangents`). Bump maps are not read here.

Cut-outs: where a material's alpha texel is below its cutoff (glTF MASK, MTL ``map_d``),
the surface is not there; the path goes on through it, and so do shadow rays
(:func:`occluded_through_cut_outs`), for at most ``MAX_CUT_OUTS`` surfaces in a row.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
from numba import types
from numba.extending import overload

from ..inlined import inlined
from ..materials.bsdf import blinn_phong_normalisation, phong_normalisation
from ..materials.metallic_roughness import DIELECTRIC_F0, MIN_GGX_ALPHA
from ..materials.table import FLAG_FIELDS, MaterialTable, ggx_probability
from ..materials.textures import TEXTURE_SLOTS
from ..textures.sampling import NO_FOOTPRINT_LOD, sample
from ..textures.table import TextureTable
from ..vecmath import FASTMATH, add, cross, dot, luminance, normalize, row3, scale, sub
from .kernels import intersect_scene, occluded, offset_origin
from .texturing import MAX_ALPHA_LAYERS, METALLIC_CHANNEL, ROUGHNESS_CHANNEL, metallic_roughness_factors, \
    pack_material_textures

MAX_CUT_OUTS = MAX_ALPHA_LAYERS   # surfaces a ray may pass through in a row, as in the local model
# Slots as int64, not int: numba would compile texel() once for each slot's Literal[int]
AMBIENT, DIFFUSE, SPECULAR, SHININESS, EMISSION, ALPHA, NORMAL, BUMP, METALLIC_ROUGHNESS = (
    np.int64(TEXTURE_SLOTS.index(slot)) for slot in ("ambient", "diffuse", "specular", "shininess", "emission",
                                                     "alpha", "normal", "bump", "metallic_roughness"))


class HitTextures(NamedTuple):
    """Every texture of a scene's materials, for the path tracer: a :class:`TextureTable`'s
    fields (so that :func:`~inei.textures.sampling.sample` takes it) and, per material row,
    which texture each slot reads.

    Attributes
    ----------
    texels, level_start, level_width, level_height, first_level, level_count, wrap_s, wrap_t, \
mag_filter, min_filter
        As in :class:`~inei.textures.table.TextureTable`.
    slot_texture : (2M, len(TEXTURE_SLOTS)) int32
        Texture of each row and slot, −1 for none.
    channel : (T,) int32
        The channel a scalar slot reads from each texture.
    scale : (T,) float64
        Each texture's scale (the normal map's xy).
    alpha_cutoff : (2M,) float64
    metallic_factor, roughness_factor : (2M,) float64
        glTF's factors m and ρ, which the metallicRoughness texture multiplies.
    textured : (2M,) bool
        The row has a texture.
    cut_outs : bool
        Some row has an alpha texture (shadow rays then look through cut-outs).
    """

    texels: np.ndarray
    level_start: np.ndarray
    level_width: np.ndarray
    level_height: np.ndarray
    first_level: np.ndarray
    level_count: np.ndarray
    wrap_s: np.ndarray
    wrap_t: np.ndarray
    mag_filter: np.ndarray
    min_filter: np.ndarray
    slot_texture: np.ndarray
    channel: np.ndarray
    scale: np.ndarray
    alpha_cutoff: np.ndarray
    metallic_factor: np.ndarray
    roughness_factor: np.ndarray
    textured: np.ndarray
    cut_outs: bool


def pack_hit_textures(materials: Sequence) -> HitTextures:
    """The :class:`HitTextures` of ``materials`` (rows as ``pack_materials``'), empty when untextured."""
    rows = list(materials) + [material.back_material for material in materials]
    packed = pack_material_textures(materials)
    if packed is None:
        metallic, roughness = metallic_roughness_factors(rows)
        table = TextureTable(np.zeros((0, 4), np.float32), *(np.zeros(0, np.int64) for _ in range(5)),
                             *(np.zeros(0, np.int32) for _ in range(4)))
        slot_texture = np.full((len(rows), len(TEXTURE_SLOTS)), -1, np.int32)
        return HitTextures(*table, slot_texture, np.zeros(0, np.int32), np.zeros(0), np.zeros(len(rows)),
                           metallic, roughness, np.zeros(len(rows), np.bool_), False)
    return HitTextures(*packed.textures, packed.slot_texture, packed.channel, packed.scale, packed.alpha_cutoff,
                       packed.metallic_factor, packed.roughness_factor, np.ascontiguousarray(packed.textured_rows),
                       bool(packed.rows_with("alpha").any()))


def triangle_uvs(geometry, order) -> np.ndarray:
    """(T, 3, 2) float64: each triangle's corner UVs in the tracer's ``order`` ((0, 0) without UVs)."""
    if geometry.uvs is None:
        return np.zeros((len(order), 3, 2))
    return np.ascontiguousarray(geometry.uvs[geometry.faces[order]], np.float64)


def triangle_tangents(geometry, order) -> np.ndarray:
    """(T, 3, 4) float64: each triangle's corner tangents with handedness, in the tracer's ``order``."""
    return np.ascontiguousarray(geometry.tangents[geometry.faces[order]], np.float64)


# --- lookups at a hit -----------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def hit_uv(surfaces, tri, u, v):
    """(s, t) at barycentrics (u, v) of triangle ``tri``."""
    uvs = surfaces.uvs
    w = 1.0 - u - v
    return (w * uvs[tri, 0, 0] + u * uvs[tri, 1, 0] + v * uvs[tri, 2, 0],
            w * uvs[tri, 0, 1] + u * uvs[tri, 1, 1] + v * uvs[tri, 2, 1])


@inlined(fastmath=FASTMATH)
def texel(textures, m, slot, s, t):
    """Row m's ``slot`` texture at (s, t), bilinear (or nearest) on level 0: (r, g, b, a); 1 where it has none."""
    texture = textures.slot_texture[m, slot]
    if texture < 0:
        return 1.0, 1.0, 1.0, 1.0
    return sample(textures, texture, s, t, NO_FOOTPRINT_LOD)


@inlined(fastmath=FASTMATH)
def _channel(rgba, channel):
    if channel == 0:
        return rgba[0]
    if channel == 1:
        return rgba[1]
    if channel == 2:
        return rgba[2]
    return rgba[3]


@inlined(fastmath=FASTMATH)
def is_cut_out(textures, m, s, t):
    """Whether row m's alpha texel at (s, t) is below its cutoff (the surface is not there)."""
    texture = textures.slot_texture[m, ALPHA]
    if texture < 0:
        return False
    alpha = _channel(sample(textures, texture, s, t, NO_FOOTPRINT_LOD), textures.channel[texture])
    return alpha < textures.alpha_cutoff[m]


# --- the textured material row --------------------------------------------------------------

def copy_row(source, m, target):
    """``target``'s row 0 = ``source``'s row m, every field of a :class:`MaterialTable`."""


@overload(copy_row, inline="always")
def _copy_row(source, m, target):
    if not isinstance(source, types.BaseNamedTuple):
        return None
    lines = []
    for name, field_type in zip(source.fields, source.types):
        if name in FLAG_FIELDS:
            continue
        if field_type.ndim == 2:
            lines += [f"    target.{name}[0, {c}] = source.{name}[m, {c}]" for c in range(3)]
        else:
            lines.append(f"    target.{name}[0] = source.{name}[m]")
    namespace: dict = {}
    exec("def implementation(source, m, target):\n" + "\n".join(lines) + "\n", namespace)
    return namespace["implementation"]


def new_material_row(mats: MaterialTable) -> MaterialTable:
    """A one-row table of the type of ``mats`` (its flags, zeros elsewhere): where a thread of the path
    tracer writes the textured material of a hit."""
    return MaterialTable(**{name: getattr(mats, name) if name in FLAG_FIELDS else
                            np.zeros((1,) + getattr(mats, name).shape[1:], getattr(mats, name).dtype)
                            for name in MaterialTable._fields})


@inlined(fastmath=FASTMATH)
def _modulate(column, rgba):
    """column[0] ⊗= the texel's RGB."""
    column[0, 0] *= rgba[0]
    column[0, 1] *= rgba[1]
    column[0, 2] *= rgba[2]


@inlined(fastmath=FASTMATH)
def textured_material(mats, m, textures, s, t, row):
    """Write row m of ``mats`` with its texels at (s, t) applied (module docstring) into ``row``'s row 0."""
    copy_row(mats, m, row)
    _modulate(row.ambient, texel(textures, m, AMBIENT, s, t))
    diffuse = texel(textures, m, DIFFUSE, s, t)
    _modulate(row.diffuse, diffuse)
    _modulate(row.specular, texel(textures, m, SPECULAR, s, t))
    _modulate(row.emission, texel(textures, m, EMISSION, s, t))
    shininess_texture = textures.slot_texture[m, SHININESS]
    if shininess_texture >= 0:
        row.shininess[0] *= _channel(texel(textures, m, SHININESS, s, t), textures.channel[shininess_texture])
        K_shi = row.shininess[0]
        row.lobe_normalisation[0] = phong_normalisation(K_shi) if row.phong[0] else blinn_phong_normalisation(K_shi)
    if mats.microfacet[m]:
        _modulate(row.base_color, diffuse)   # c ⊗ τ_base
        if textures.slot_texture[m, METALLIC_ROUGHNESS] >= 0:
            rgba = texel(textures, m, METALLIC_ROUGHNESS, s, t)
            row.metallic[0] = textures.metallic_factor[m] * rgba[METALLIC_CHANNEL]
            rho = textures.roughness_factor[m] * rgba[ROUGHNESS_CHANNEL]
            row.alpha[0] = max(rho * rho, MIN_GGX_ALPHA)
        # The lobe's probability for this texel's base (1 − m) c and F0 = (1 − m) 0.04 + m c
        c, m_texel = row3(row.base_color, 0), row.metallic[0]
        base = luminance(scale(c, 1.0 - m_texel))
        lobe = luminance(add(scale((1.0, 1.0, 1.0), (1.0 - m_texel) * DIELECTRIC_F0), scale(c, m_texel)))
        row.p_glossy[0] = ggx_probability(base, lobe)
        row.p_diffuse[0] = 1.0 - row.p_glossy[0]


@inlined(fastmath=FASTMATH)
def normal_mapped(textures, surfaces, m, tri, u, v, s, t, ns):
    """The shading normal ``ns`` perturbed by row m's normal map at (s, t) (``ns`` itself without one)."""
    texture = textures.slot_texture[m, NORMAL]
    if texture < 0:
        return ns
    # The tangent at the hit, orthogonal to N again; the handedness w of the first corner
    tangents = surfaces.tangents
    w = 1.0 - u - v
    T = (w * tangents[tri, 0, 0] + u * tangents[tri, 1, 0] + v * tangents[tri, 2, 0],
         w * tangents[tri, 0, 1] + u * tangents[tri, 1, 1] + v * tangents[tri, 2, 1],
         w * tangents[tri, 0, 2] + u * tangents[tri, 1, 2] + v * tangents[tri, 2, 2])
    T = sub(T, scale(ns, dot(T, ns)))
    if dot(T, T) <= 0.0:
        return ns
    T = normalize(T)
    B = scale(cross(ns, T), -1.0 if tangents[tri, 0, 3] < 0.0 else 1.0)
    rgba = sample(textures, texture, s, t, NO_FOOTPRINT_LOD)
    k = textures.scale[texture]
    x, y, z = (2.0 * rgba[0] - 1.0) * k, (2.0 * rgba[1] - 1.0) * k, 2.0 * rgba[2] - 1.0
    N = add(add(scale(T, x), scale(B, y)), scale(ns, z))
    if dot(N, N) <= 0.0:
        return ns
    return normalize(N)


# --- a hit, textured ---------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def textured_hit(textures, mats, m, surfaces, tri, u, v, ns, row):
    """``(cut_out, table, row index, ns)`` at a hit on triangle ``tri`` of material row ``m``.

    A textured row: whether the hit is on a cut-out, else the one-row table ``row`` with the
    texels applied (:func:`textured_material`) and the normal-mapped ``ns``. Otherwise
    ``(False, mats, m, ns)``. ``textures`` is None for a scene without textures, and then
    none of the texture code is compiled.
    """
    if textures is None:
        return False, mats, m, ns
    if not textures.textured[m]:
        return False, mats, m, ns
    s, t = hit_uv(surfaces, tri, u, v)
    if is_cut_out(textures, m, s, t):
        return True, mats, m, ns
    textured_material(mats, m, textures, s, t, row)
    return False, row, 0, normal_mapped(textures, surfaces, m, tri, u, v, s, t, ns)


# --- rays through cut-outs ------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def shadow_blocked(textures, scene, o, d, t_max, stack, words, floats):
    """Whether something blocks o + t d, t in (0, t_max), cut-outs let through (``textures``: the
    scene's, None without textures)."""
    if textures is None:
        return occluded(scene.tracer, scene.lights, o, d, t_max, stack, words, floats)
    if not textures.cut_outs:
        return occluded(scene.tracer, scene.lights, o, d, t_max, stack, words, floats)
    return occluded_through_cut_outs(scene, o, d, t_max, stack, words, floats)


@inlined(fastmath=FASTMATH)
def occluded_through_cut_outs(scene, o, d, t_max, stack, words, floats):
    """Whether a surface that is there (not cut out) or an analytic light lies on o + t d, t in (0, t_max)."""
    textures, surfaces = scene.textures, scene.surfaces
    for _ in range(MAX_CUT_OUTS):
        t, tri, u, v, shape = intersect_scene(scene.tracer, scene.lights, o, d, t_max, stack, words, floats)
        if t == np.inf:
            return False
        if shape >= 0:
            return True
        m = surfaces.material[tri]
        if not textures.textured[m]:
            return True
        s, t_uv = hit_uv(surfaces, tri, u, v)
        if not is_cut_out(textures, m, s, t_uv):
            return True
        # Through the cut-out, on along the same ray
        p = add(o, scale(d, t))
        ng = (float(surfaces.geometric_normals[tri, 0]), float(surfaces.geometric_normals[tri, 1]),
              float(surfaces.geometric_normals[tri, 2]))
        o_next = offset_origin(p, ng, d, scene.epsilon)
        t_max -= dot(sub(o_next, o), d)
        o = o_next
        if t_max <= 0.0:
            return False
    return True
