"""Texture lookups as numba functions, for every renderer: wrap, fetch, filter, mipmaps.

The formulas are OpenGL's (the OpenGL 4.6 core specification, §8.14 "Texture
Minification" and §8.15 "Texture Magnification"), which glTF's sampler names follow. For a
level of w × h texels and texture coordinates (s, t), u = s·w and v = t·h:

* ``nearest``: the texel (⌊u⌋, ⌊v⌋), wrapped;
* ``linear`` (bilinear): i₀ = ⌊u − ½⌋, α = frac(u − ½) (j₀, β likewise), and
  τ = (1−α)(1−β) τ_{i₀j₀} + α(1−β) τ_{i₁j₀} + (1−α)β τ_{i₀j₁} + αβ τ_{i₁j₁}, i₁ = i₀ + 1;
* the level of detail λ = log₂ ρ with ρ = max(√((w ∂s/∂x)² + (h ∂t/∂x)²),
  √((w ∂s/∂y)² + (h ∂t/∂y)²)) over the screen's x and y (eq. 8.7, 8.8);
* λ ≤ 0 magnifies (``mag_filter`` on level 0); λ > 0 minifies with ``min_filter``:
  ``*_mipmap_nearest`` reads level d = ⌈λ + ½⌉ − 1 (0 while λ ≤ ½), ``*_mipmap_linear``
  (trilinear for ``linear_mipmap_linear``) blends levels ⌊λ⌋ and ⌊λ⌋ + 1 by frac(λ);
  levels past the last are the last.

Wrap modes take a texel index i of a level n texels wide: ``repeat`` i mod n,
``clamp_to_edge`` min(max(i, 0), n − 1), ``mirrored_repeat`` m = i mod 2n, then m if m < n
else 2n − 1 − m.

Every function takes the :class:`~inei.textures.table.TextureTable` and returns linear
RGBA as a 4-tuple of float64.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..inlined import inlined
from .table import CLAMP_TO_EDGE, LINEAR, LINEAR_MIPMAP_LINEAR, LINEAR_MIPMAP_NEAREST, NEAREST, \
    NEAREST_MIPMAP_LINEAR, REPEAT

OPTIONS = dict(error_model="numpy")
NO_FOOTPRINT_LOD = -np.inf  # the level of detail of a lookup with no footprint: magnification


@inlined(**OPTIONS)
def wrap(i, n, mode):
    """Texel index ``i`` of a level ``n`` texels wide, wrapped by ``mode``."""
    if mode == REPEAT:
        return i % n
    if mode == CLAMP_TO_EDGE:
        return min(max(i, 0), n - 1)
    m = i % (2 * n)
    return m if m < n else 2 * n - 1 - m


@inlined(**OPTIONS)
def fetch(table, level, i, j, wrap_s, wrap_t):
    """Texel (i, j) of ``level`` (a row of the level arrays), wrapped: (r, g, b, a)."""
    width, height = table.level_width[level], table.level_height[level]
    row = table.level_start[level] + wrap(j, height, wrap_t) * width + wrap(i, width, wrap_s)
    texels = table.texels
    return (np.float64(texels[row, 0]), np.float64(texels[row, 1]), np.float64(texels[row, 2]),
            np.float64(texels[row, 3]))


@inlined(**OPTIONS)
def nearest(table, level, s, t, wrap_s, wrap_t):
    """The nearest texel to (s, t) on ``level``."""
    u, v = s * table.level_width[level], t * table.level_height[level]
    return fetch(table, level, np.int64(np.floor(u)), np.int64(np.floor(v)), wrap_s, wrap_t)


@inlined(**OPTIONS)
def bilinear(table, level, s, t, wrap_s, wrap_t):
    """The four texels around (s, t) on ``level``, weighted bilinearly."""
    u = s * table.level_width[level] - 0.5
    v = t * table.level_height[level] - 0.5
    i0, j0 = np.floor(u), np.floor(v)
    alpha, beta = u - i0, v - j0
    i, j = np.int64(i0), np.int64(j0)
    r00, g00, b00, a00 = fetch(table, level, i, j, wrap_s, wrap_t)
    r10, g10, b10, a10 = fetch(table, level, i + 1, j, wrap_s, wrap_t)
    r01, g01, b01, a01 = fetch(table, level, i, j + 1, wrap_s, wrap_t)
    r11, g11, b11, a11 = fetch(table, level, i + 1, j + 1, wrap_s, wrap_t)
    w00, w10, w01, w11 = (1 - alpha) * (1 - beta), alpha * (1 - beta), (1 - alpha) * beta, alpha * beta
    return (w00 * r00 + w10 * r10 + w01 * r01 + w11 * r11, w00 * g00 + w10 * g10 + w01 * g01 + w11 * g11,
            w00 * b00 + w10 * b10 + w01 * b01 + w11 * b11, w00 * a00 + w10 * a10 + w01 * a01 + w11 * a11)


@inlined(**OPTIONS)
def _filtered(table, level, s, t, wrap_s, wrap_t, linear):
    if linear:
        return bilinear(table, level, s, t, wrap_s, wrap_t)
    return nearest(table, level, s, t, wrap_s, wrap_t)


@inlined(**OPTIONS)
def level_of_detail(table, texture, ds_dx, dt_dx, ds_dy, dt_dy):
    """λ = log₂ ρ of ``texture`` for the screen derivatives of (s, t) (−inf for no footprint)."""
    level = table.first_level[texture]
    width, height = table.level_width[level], table.level_height[level]
    rho_x = np.sqrt((width * ds_dx) ** 2 + (height * dt_dx) ** 2)
    rho_y = np.sqrt((width * ds_dy) ** 2 + (height * dt_dy) ** 2)
    rho = max(rho_x, rho_y)
    return np.log2(rho) if rho > 0.0 else NO_FOOTPRINT_LOD


@inlined(**OPTIONS)
def sample(table, texture, s, t, lod):
    """Texture ``texture`` at (s, t) for level of detail ``lod`` (λ): (r, g, b, a), linear."""
    first = table.first_level[texture]
    wrap_s, wrap_t = table.wrap_s[texture], table.wrap_t[texture]
    if not lod > 0.0:  # magnification (and nan)
        return _filtered(table, first, s, t, wrap_s, wrap_t, table.mag_filter[texture] == LINEAR)
    min_filter = table.min_filter[texture]
    if min_filter == NEAREST or min_filter == LINEAR:
        return _filtered(table, first, s, t, wrap_s, wrap_t, min_filter == LINEAR)
    last = table.level_count[texture] - 1
    linear_texels = min_filter == LINEAR_MIPMAP_NEAREST or min_filter == LINEAR_MIPMAP_LINEAR
    if not (min_filter == NEAREST_MIPMAP_LINEAR or min_filter == LINEAR_MIPMAP_LINEAR):
        d = 0 if lod <= 0.5 else min(np.int64(np.ceil(lod + 0.5)) - 1, last)
        return _filtered(table, first + d, s, t, wrap_s, wrap_t, linear_texels)
    lower = min(np.int64(np.floor(lod)), last)
    upper = min(lower + 1, last)
    weight = lod - np.floor(lod) if lower < last else 0.0
    r0, g0, b0, a0 = _filtered(table, first + lower, s, t, wrap_s, wrap_t, linear_texels)
    r1, g1, b1, a1 = _filtered(table, first + upper, s, t, wrap_s, wrap_t, linear_texels)
    return ((1 - weight) * r0 + weight * r1, (1 - weight) * g0 + weight * g1, (1 - weight) * b0 + weight * b1,
            (1 - weight) * a0 + weight * a1)


@njit(cache=True, error_model="numpy")
def sample_many(table, texture, s, t, lod, out):
    """``out[n]`` = :func:`sample` at (s[n], t[n], lod[n]): the lookup over arrays (tests, tools)."""
    for n in range(s.shape[0]):
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = sample(table, texture, s[n], t[n], lod[n])
