"""An environment map: an equirectangular HDR image around the scene, times ``intensity``.

Environment maps use Mitsuba 3's frame: y is up, a direction d = (x, y, z) is looked up
at u = atan2(x, −z) / 2π (mod 1), v = arccos(y) / π, with texel centres at
u = (i + ½)/W and v = j/(H − 1), bilinearly interpolated (as Mitsuba's ``envmap``), and
then rotated by ``rotation`` degrees about +y. Directions are sampled ∝ luminance × sin θ:
a patch between four texel centres by the row, then the column CDF, then inside it ∝ the
bilinear luminance of its corners, so that the sampled density follows the bilinearly
interpolated radiance, as Mitsuba's hierarchical warp does (uniformly inside the patch, a
sun a few texels wide gave L / pdf from 0 to 4 times its mean, and most of a sunlit scene's noise).

MIS compensation (Karlík et al. 2019, "MIS Compensation: Optimizing Sampling Techniques in
Multiple Importance Sampling"): the luminance that sampling follows is max(Y − Ȳ, 0), Ȳ the
map's mean over the sphere. BSDF sampling, MIS-weighted against it, already finds the
even part of the sky well; light samples then go to what stands out of it (the sun, bright
clouds, windows), which lowered the direct light's variance on a sunlit HDR by about a
third. The radiance is not changed, and where the compensated weights are all zero (a
uniform map) sampling follows Y itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..errors import InputError
from ..inlined import inlined
from ..limits import MAX_COORDINATE, MAX_INTENSITY, bounded_number
from ..sampling import bilinear_pdf, cdf_guide, guided_search_cdf, rescale_in_step, square_to_bilinear
from ..vecmath import FASTMATH, LUMINANCE_WEIGHTS, TWO_PI
from .kinds import ENVMAP

# The texel and CDF tables of a scene without an environment map (never read).
NO_MAP = (np.zeros((2, 3, 3), np.float32), np.zeros((2, 3), np.float32), np.ones((1, 3)), np.zeros((1, 2), np.int32),
          np.zeros((1, 2)))
COLUMNS_PER_BUCKET = 16   # columns of a row CDF per entry of its guide table


@dataclass(frozen=True)
class EnvironmentMap:
    """An equirectangular HDR ``image`` (H, W, 3) around the scene; ``path`` names where it came from."""

    path: str
    intensity: float = 1.0
    rotation: float = 0.0
    image: np.ndarray = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        image = None if self.image is None else np.asarray(self.image, np.float32)
        if image is None or image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 2 or image.shape[1] < 1:
            shape = getattr(image, "shape", None)
            raise InputError(None, "image", f"must be an (H, W, 3) array with H >= 2, got shape {shape}")
        if not np.all(np.isfinite(image)) or np.any(image < 0):
            raise InputError(None, "image", "must hold finite radiances >= 0")
        object.__setattr__(self, "image", image)
        object.__setattr__(self, "intensity", bounded_number(self.intensity, "intensity", 0.0, MAX_INTENSITY))
        object.__setattr__(self, "rotation", bounded_number(self.rotation, "rotation", -MAX_COORDINATE, MAX_COORDINATE))


def tables(image: np.ndarray, compensate: bool = True):
    """(texels, sampled luminance, cdf, guide, patch density, total weight) of an (H, W, 3) image.

    ``texels`` are Mitsuba-style padded texels (H, W + 1, 3); ``sampled luminance`` (H, W + 1)
    float32 the texels' luminance that sampling follows (MIS-compensated, module docstring,
    unless ``compensate`` is false); ``cdf`` the patch distribution; ``guide`` (int32) the guide
    tables of its row CDF and column CDFs (:func:`_guide`); ``patch density`` (H − 1, W)
    P(row) P(column | row) W (H − 1), the density in the unit square of the patch chosen,
    before the bilinear density inside it (:func:`_patch_pdf`).

    A patch lies between four texel centres; its weight is the mean sampled luminance of its
    corners times sin θ at its centre, so that sampling ∝ weight is ∝ Y sin θ.
    """
    height, width = image.shape[:2]
    texels = np.concatenate([image, image[:, :1]], axis=1).astype(np.float32)
    luminance = texels.astype(np.float64) @ np.array(LUMINANCE_WEIGHTS)
    theta_centre = math.pi * (np.arange(height - 1) + 0.5) / (height - 1)
    sin_theta = np.sin(theta_centre)[:, None]
    if compensate:
        mean = (_corner_mean(luminance) * sin_theta).sum() / (sin_theta.sum() * width)   # Ȳ over the sphere
        compensated = np.maximum(luminance - mean, 0.0)
        if compensated.any():      # a uniform map has nothing above its mean: it is sampled ∝ Y
            luminance = compensated
    sampled = luminance.astype(np.float32)
    # The CDFs follow the float32 corners that the kernels read
    weights = _corner_mean(sampled.astype(np.float64)) * sin_theta
    row_weight = weights.sum(axis=1)
    total = float(row_weight.sum())
    cdf = np.empty((height - 1, width + 1))
    if total <= 0:
        cdf[:, 0] = np.linspace(1.0 / (height - 1), 1.0, height - 1)
        cdf[:, 1:] = np.linspace(1.0 / width, 1.0, width)
        return texels, sampled, cdf, _guide(cdf), np.zeros((height - 1, width)), 0.0
    cdf[:, 0] = np.cumsum(row_weight) / total
    safe = np.where(row_weight > 0, row_weight, 1.0)
    cdf[:, 1:] = np.cumsum(weights, axis=1) / safe[:, None]
    cdf[row_weight <= 0, 1:] = np.linspace(1.0 / width, 1.0, width)
    cdf[-1, 0] = 1.0
    cdf[:, -1] = 1.0
    return texels, sampled, cdf, _guide(cdf), _patch_density(cdf), total


def _corner_mean(values: np.ndarray) -> np.ndarray:
    """The mean of each patch's four corners, (H − 1, W) of (H, W + 1)."""
    return 0.25 * (values[:-1, :-1] + values[:-1, 1:] + values[1:, :-1] + values[1:, 1:])


def _patch_density(cdf: np.ndarray) -> np.ndarray:
    """P(row) P(column | row) W (H − 1) of every patch, from the CDFs, as :func:`_patch_pdf` used to take it."""
    rows, width = cdf.shape[0], cdf.shape[1] - 1
    p_row = np.diff(cdf[:, 0], prepend=0.0)
    p_column = np.diff(cdf[:, 1:], axis=1, prepend=0.0)
    return p_row[:, None] * p_column * float(width) * float(rows)


def _guide(cdf: np.ndarray) -> np.ndarray:
    """Column 0: the row CDF's guide, one bucket per row; columns 1 …: each row's column guide, one
    bucket per COLUMNS_PER_BUCKET columns (small enough to stay in the cache)."""
    rows, width = cdf.shape[0], cdf.shape[1] - 1
    buckets = max(1, width // COLUMNS_PER_BUCKET)
    guide = np.empty((rows, 1 + buckets), np.int32)
    guide[:, 0] = cdf_guide(cdf[:, 0], rows)
    for row in range(rows):
        guide[row, 1:] = cdf_guide(cdf[row, 1:], buckets)
    return guide


def pack(light: EnvironmentMap, rows, e: int) -> None:
    if rows.envmap_tables is not None:
        raise InputError(None, "lights", "a scene may have one environment map")
    texels, sampled, cdf, guide, density, total = tables(light.image)
    rotation = math.radians(light.rotation)
    rows.kind[e] = ENVMAP
    rows.radiance_scale[e] = light.intensity
    rows.cos_rotation[e] = math.cos(rotation)
    rows.sin_rotation[e] = math.sin(rotation)
    rows.envmap_weight[e] = total
    rows.envmap_tables = (texels, sampled, cdf, guide, density)


@inlined(fastmath=FASTMATH)
def _to_map(lights, e, d):
    """World direction to the map's own frame (undo the rotation about +y)."""
    c, s = lights.cos_rotation[e], lights.sin_rotation[e]
    return (c * d[0] - s * d[2], d[1], s * d[0] + c * d[2])


@inlined(fastmath=FASTMATH)
def _to_world(lights, e, d):
    c, s = lights.cos_rotation[e], lights.sin_rotation[e]
    return (c * d[0] + s * d[2], d[1], -s * d[0] + c * d[2])


@njit(fastmath=FASTMATH, cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _uv(local):
    u = math.atan2(local[0], -local[2]) * (0.5 / math.pi)
    u -= math.floor(u)
    v = math.acos(min(1.0, max(-1.0, local[1]))) / math.pi
    return u, v


@njit(fastmath=FASTMATH, cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _patch(texels, u, v):
    """(column x, row y, fractional parts) of (u, v) on the texel-centre grid."""
    width = texels.shape[1] - 1
    height = texels.shape[0]
    x = u * width - 0.5
    x -= math.floor(x / width) * width
    y = v * (height - 1)
    ix = min(int(x), width - 1)
    iy = min(int(y), height - 2)
    return ix, iy, x - ix, y - iy


@inlined(fastmath=FASTMATH)
def _corner_luminances(sampled, ix, iy):
    """Sampled luminance of the patch's corners (x, y) = (0, 0), (1, 0), (0, 1), (1, 1): the bilinear
    sampling weights."""
    return (float(sampled[iy, ix]), float(sampled[iy, ix + 1]), float(sampled[iy + 1, ix]),
            float(sampled[iy + 1, ix + 1]))


@inlined(fastmath=FASTMATH)
def _patch_radiance(lights, e, ix, iy, fx, fy):
    """The radiance at (fx, fy) inside patch (ix, iy), interpolated bilinearly between its corners."""
    g = lights.envmap_texels
    k = lights.radiance_scale[e]
    w00, w10, w01, w11 = (1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy
    out0 = k * (w00 * g[iy, ix, 0] + w10 * g[iy, ix + 1, 0] + w01 * g[iy + 1, ix, 0] + w11 * g[iy + 1, ix + 1, 0])
    out1 = k * (w00 * g[iy, ix, 1] + w10 * g[iy, ix + 1, 1] + w01 * g[iy + 1, ix, 1] + w11 * g[iy + 1, ix + 1, 1])
    out2 = k * (w00 * g[iy, ix, 2] + w10 * g[iy, ix + 1, 2] + w01 * g[iy + 1, ix, 2] + w11 * g[iy + 1, ix + 1, 2])
    return (out0, out1, out2)


@inlined(fastmath=FASTMATH)
def _patch_pdf(lights, e, ix, iy, fx, fy, sin_theta):
    """Solid-angle density of :func:`sample` at (fx, fy) inside patch (ix, iy), sin θ of that direction.

    p(ω) = p(u, v) / (2π² sin θ) with p(u, v) = P(row) P(column | row) W (H − 1) p_bilinear:
    the probability of the patch over its area 1 / (W (H − 1)) in the unit square (the table
    ``envmap_patch_density``, one read instead of four of the CDFs), times the bilinear
    density inside it.
    """
    if lights.envmap_weight[e] <= 0.0 or sin_theta <= 0.0:
        return 0.0
    w00, w10, w01, w11 = _corner_luminances(lights.envmap_luminance, ix, iy)
    pdf_uv = lights.envmap_patch_density[iy, ix] * bilinear_pdf(fx, fy, w00, w10, w01, w11)
    return pdf_uv / (2.0 * math.pi * math.pi * sin_theta)


@inlined(fastmath=FASTMATH)
def _lookup(lights, e, d):
    """(patch column, row, fx, fy, sin θ) of world direction ``d`` on the map."""
    local = _to_map(lights, e, d)
    u, v = _uv(local)
    ix, iy, fx, fy = _patch(lights.envmap_texels, u, v)
    return ix, iy, fx, fy, math.sqrt(max(0.0, 1.0 - local[1] * local[1]))


@njit(fastmath=FASTMATH, cache=True, _nrt=False)
def radiance(lights, e, d):
    """Bilinearly interpolated radiance of the map toward world direction ``d``."""
    ix, iy, fx, fy, _ = _lookup(lights, e, d)
    return _patch_radiance(lights, e, ix, iy, fx, fy)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def pdf(lights, e, d):
    """Solid-angle density of :func:`sample` toward world direction ``d`` (see :func:`_patch_pdf`)."""
    if lights.envmap_weight[e] <= 0.0:
        return 0.0
    ix, iy, fx, fy, sin_theta = _lookup(lights, e, d)
    return _patch_pdf(lights, e, ix, iy, fx, fy, sin_theta)


@inlined(fastmath=FASTMATH)
def emission(lights, e, d, n):
    """(L toward ``d``, density of :func:`sample`), from one lookup of ``d`` on the map."""
    ix, iy, fx, fy, sin_theta = _lookup(lights, e, d)
    return _patch_radiance(lights, e, ix, iy, fx, fy), _patch_pdf(lights, e, ix, iy, fx, fy, sin_theta)


@njit(fastmath=FASTMATH, cache=True, _nrt=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def sample_patch(lights, e, u1, u2):
    """A direction toward the map ∝ luminance × sin θ: a patch by the row then column CDF, bilinear
    inside it. Returns (ω_i, patch column, row, fx, fy, sin θ)."""
    cdf, guide = lights.envmap_cdf, lights.envmap_guide
    width = lights.envmap_texels.shape[1] - 1
    rows = lights.envmap_texels.shape[0] - 1
    row_cdf = cdf[:, 0]
    iy = guided_search_cdf(row_cdf, guide[:, 0], rows, u1)
    fy = rescale_in_step(u1, row_cdf, iy, 0)
    column_cdf = cdf[iy, 1:]
    ix = guided_search_cdf(column_cdf, guide[iy, 1:], width, u2)
    w00, w10, w01, w11 = _corner_luminances(lights.envmap_luminance, ix, iy)
    fx, fy = square_to_bilinear(rescale_in_step(u2, column_cdf, ix, 0), fy, w00, w10, w01, w11)
    u = (ix + 0.5 + fx) / width
    u -= math.floor(u)
    v = (iy + fy) / rows
    theta = math.pi * v
    phi = TWO_PI * u
    sin_theta = math.sin(theta)
    local = (sin_theta * math.sin(phi), math.cos(theta), -sin_theta * math.cos(phi))
    return _to_world(lights, e, local), ix, iy, fx, fy, sin_theta


@inlined(fastmath=FASTMATH)
def sample(lights, e, n, u1, u2):
    """(ω_i, L, pdf) of a direction sampled ∝ luminance × sin θ, L and the pdf taken from the
    sampled patch itself (no lookup of ω_i on the map)."""
    wi, ix, iy, fx, fy, sin_theta = sample_patch(lights, e, u1, u2)
    return wi, _patch_radiance(lights, e, ix, iy, fx, fy), _patch_pdf(lights, e, ix, iy, fx, fy, sin_theta)
