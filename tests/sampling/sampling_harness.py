"""Batch wrappers around the numba sampling routines, and a chi-square test of their densities.

Every sampling routine ``sample(u) -> direction`` with a density ``pdf(direction)`` is
checked as Mitsuba's ``ChiSquareTest`` does (Mitsuba 3, ``mitsuba.chi2``): directions are
binned over a grid of (cos θ, φ) cells of equal solid angle (θ measured from +x), the expected count of each
cell is the pdf integrated over the cell (midpoint rule on a finer grid) times the sample
count, cells expecting fewer than :data:`MIN_EXPECTED` samples are pooled, and Pearson's
statistic must not be significant at level :data:`SIGNIFICANCE`. The integrated pdf must
also match the fraction of samples that were not rejected.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from inei.materials.bsdf import eval_bsdf, sample_bsdf
from inei.lights.dispatch import infinite_emission, intersect_shape, mesh_pdf, sample_light, shape_pdf
from inei.lights.kinds import DISK, MESH, RECT, SPHERE
from inei.vecmath import dot, normalize

SIGNIFICANCE = 0.01
MIN_EXPECTED = 5.0
THETA_BINS = 24            # cells in cos θ over [−1, 1]
PHI_BINS = 48              # cells in φ over [0, 2π)
SUBDIVISIONS = 6           # midpoint rule per cell and axis for the expected counts
REFINED_SUBDIVISIONS = 128  # ... in cells where the pdf jumps


# --- batch wrappers (numba) -------------------------------------------------------------------

@njit(cache=True)
def sample_bsdf_batch(mats, m, n, ng, wo, u):
    """(N, 3) sampled directions (NaN where the sample failed or was a delta), (N,) weights, pdfs."""
    count = u.shape[0]
    out = np.full((count, 3), np.nan)
    weight = np.zeros((count, 3))
    pdf = np.zeros(count)
    delta = np.zeros(count, np.bool_)
    for i in range(count):
        wi, w, wd, p, is_delta, kind, eta = sample_bsdf(mats, m, n, ng, wo, u[i, 0], u[i, 1], u[i, 2])
        delta[i] = is_delta
        pdf[i] = p
        weight[i, 0], weight[i, 1], weight[i, 2] = w
        if kind != 0 and (w[0] > 0.0 or w[1] > 0.0 or w[2] > 0.0):
            out[i, 0], out[i, 1], out[i, 2] = wi
    return out, weight, pdf, delta


@njit(cache=True)
def eval_bsdf_batch(mats, m, n, ng, wo, wi):
    """(N, 3) f_r and (N,) pdfs of directions ``wi`` (N, 3)."""
    count = wi.shape[0]
    f = np.zeros((count, 3))
    pdf = np.zeros(count)
    for i in range(count):
        value, diffuse_part, p = eval_bsdf(mats, m, n, ng, wo, (wi[i, 0], wi[i, 1], wi[i, 2]))
        f[i, 0], f[i, 1], f[i, 2] = value
        pdf[i] = p
    return f, pdf


def sample_emitter_batch(em, triangles, e, ref, n, u):
    """(N, 3) directions toward emitter ``e`` (NaN where the sample failed), (N, 3) L_i, (N,) pdf, (N,) distance."""
    from inei.integrators.packed import geometric_normals

    return _sample_emitter_batch(em, triangles, geometric_normals(triangles), e, ref, n, u)


@njit(cache=True)
def _sample_emitter_batch(em, triangles, triangle_normals, e, ref, n, u):
    count = u.shape[0]
    out = np.full((count, 3), np.nan)
    radiance = np.zeros((count, 3))
    pdf = np.zeros(count)
    distance = np.zeros(count)
    for i in range(count):
        wi, dist, Li, p, delta = sample_light(em, triangles, triangle_normals, e, ref, n, u[i, 0], u[i, 1])
        pdf[i] = p
        distance[i] = dist
        radiance[i, 0], radiance[i, 1], radiance[i, 2] = Li
        if p > 0.0:
            out[i, 0], out[i, 1], out[i, 2] = wi
    return out, radiance, pdf, distance


@njit(cache=True)
def emitter_pdf_batch(em, triangles, triangle_emitters, e, ref, n, directions):
    """Solid-angle density with which :func:`sample_emitter` picks each direction (N, 3).

    Infinite emitters use their own density; analytic shapes and emissive meshes the one of
    the point the direction hits on them (0 where it misses).
    """
    count = directions.shape[0]
    pdf = np.zeros(count)
    kind = em.kind[e]
    for i in range(count):
        d = (directions[i, 0], directions[i, 1], directions[i, 2])
        if kind == RECT or kind == DISK or kind == SPHERE:
            t = intersect_shape(em, e, ref, d, 0.0, np.inf)
            if t < np.inf:
                x = (ref[0] + t * d[0], ref[1] + t * d[1], ref[2] + t * d[2])
                pdf[i] = shape_pdf(em, e, ref, x, d)
        elif kind == MESH:
            # Nearest emissive triangle of this mesh along d (brute force)
            best = np.inf
            best_normal = (0.0, 0.0, 1.0)
            for tri in range(triangles.shape[0]):
                if triangle_emitters[tri] != e:
                    continue
                v0 = (float(triangles[tri, 0, 0]), float(triangles[tri, 0, 1]), float(triangles[tri, 0, 2]))
                e1 = (float(triangles[tri, 1, 0]), float(triangles[tri, 1, 1]), float(triangles[tri, 1, 2]))
                e2 = (float(triangles[tri, 2, 0]), float(triangles[tri, 2, 1]), float(triangles[tri, 2, 2]))
                p = (d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0])
                det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2]
                if abs(det) < 1e-14:
                    continue
                s = (ref[0] - v0[0], ref[1] - v0[1], ref[2] - v0[2])
                uu = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) / det
                q = (s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0])
                vv = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det
                t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det
                if uu >= 0.0 and vv >= 0.0 and uu + vv <= 1.0 and 0.0 < t < best:
                    best = t
                    best_normal = normalize((e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                                             e1[0] * e2[1] - e1[1] * e2[0]))
            if best < np.inf and -dot(d, best_normal) > 0.0:
                x = (ref[0] + best * d[0], ref[1] + best * d[1], ref[2] + best * d[2])
                pdf[i] = mesh_pdf(em, e, ref, x, d, best_normal)
        else:
            radiance, p = infinite_emission(em, e, d, n)
            pdf[i] = p
    return pdf


# --- chi-square test --------------------------------------------------------------------------

# The grid's pole lies along +x, away from the lights above the shading points (+z), so
# that no light straddles a pole, where the cells become too thin to integrate.
GRID_AXIS, GRID_E1, GRID_E2 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])


def _cell_index(directions: np.ndarray) -> np.ndarray:
    cos_theta = np.clip(directions @ GRID_AXIS, -1.0, 1.0)
    phi = np.mod(np.arctan2(directions @ GRID_E2, directions @ GRID_E1), 2 * math.pi)
    i = np.minimum(((cos_theta + 1.0) / 2.0 * THETA_BINS).astype(int), THETA_BINS - 1)
    j = np.minimum((phi / (2 * math.pi) * PHI_BINS).astype(int), PHI_BINS - 1)
    return i * PHI_BINS + j


def _cell_directions(z_lo, z_hi, phi_lo, phi_hi, subdivisions):
    """Midpoints (k, s², 3) of an s × s grid in (cos θ, φ) inside each of k cells, and the area of one."""
    t = (np.arange(subdivisions) + 0.5) / subdivisions
    z = z_lo[:, None] + (z_hi - z_lo)[:, None] * t[None, :]
    phi = phi_lo[:, None] + (phi_hi - phi_lo)[:, None] * t[None, :]
    Z = np.repeat(z[:, :, None], subdivisions, axis=2)
    PHI = np.repeat(phi[:, None, :], subdivisions, axis=1)
    r = np.sqrt(np.maximum(0.0, 1.0 - Z ** 2))
    directions = (Z[..., None] * GRID_AXIS + (r * np.cos(PHI))[..., None] * GRID_E1
                  + (r * np.sin(PHI))[..., None] * GRID_E2).reshape(len(z_lo), -1, 3)
    area = (z_hi - z_lo) * (phi_hi - phi_lo) / subdivisions ** 2
    return directions, area


def integrated_pdf(pdf_of_directions, subdivisions: int = SUBDIVISIONS,
                   refined: int = REFINED_SUBDIVISIONS) -> np.ndarray:
    """(THETA_BINS × PHI_BINS,) integral of the pdf over each (cos θ, φ) cell.

    Midpoint rule on ``subdivisions``² points per cell; cells where the pdf jumps (a light's
    edge: some points zero, others not, or values differing by more than a factor 2), and
    empty cells next to non-empty ones or at a pole, are integrated again with ``refined``²
    points.
    """
    i, j = np.meshgrid(np.arange(THETA_BINS), np.arange(PHI_BINS), indexing="ij")
    i, j = i.ravel(), j.ravel()
    z_lo, z_hi = -1.0 + 2.0 * i / THETA_BINS, -1.0 + 2.0 * (i + 1) / THETA_BINS
    phi_lo, phi_hi = 2 * math.pi * j / PHI_BINS, 2 * math.pi * (j + 1) / PHI_BINS

    def integrate(cells, s):
        directions, area = _cell_directions(z_lo[cells], z_hi[cells], phi_lo[cells], phi_hi[cells], s)
        values = np.asarray(pdf_of_directions(np.ascontiguousarray(directions.reshape(-1, 3))), float)
        values = values.reshape(len(cells), s * s)
        return values.sum(axis=1) * area, values

    every = np.arange(THETA_BINS * PHI_BINS)
    integral, values = integrate(every, subdivisions)
    low, high = values.min(axis=1), values.max(axis=1)
    jumps = ((high > 0) & ((low == 0) | (high > 2 * low))).reshape(THETA_BINS, PHI_BINS)
    nonzero = (high > 0).reshape(THETA_BINS, PHI_BINS)

    def dilate(mask):
        out = mask.copy()
        for di in (-1, 0, 1):
            shifted = np.roll(mask, di, axis=0)
            if di == 1:
                shifted[0] = False
            elif di == -1:
                shifted[-1] = False
            for dj in (-1, 0, 1):
                out |= np.roll(shifted, dj, axis=1)
        return out

    # Refine the jumps, their neighbours (an edge may cut a corner between the points),
    # empty cells next to non-empty ones (a sliver may miss every point), and the rows
    # at the poles, whose cells all touch each other
    refine = dilate(jumps) | (dilate(nonzero) & ~nonzero)
    refine[0] |= nonzero[0].any()
    refine[-1] |= nonzero[-1].any() | nonzero[-2].any()
    refine[0] |= nonzero[1].any()
    jumps = np.flatnonzero(refine.ravel())
    for chunk in np.array_split(jumps, max(1, len(jumps) // 64)):
        if len(chunk):
            integral[chunk] = integrate(chunk, refined)[0]
    return integral


@dataclass
class ChiSquareResult:
    statistic: float
    dof: int
    p_value: float
    integral: float
    accepted_fraction: float

    @property
    def passed(self) -> bool:
        return self.p_value > SIGNIFICANCE

    def __str__(self):
        return (f"chi2 = {self.statistic:.1f} with {self.dof} dof, p = {self.p_value:.3g}; "
                f"∫pdf = {self.integral:.4f}, accepted = {self.accepted_fraction:.4f}")


def chi_square(directions: np.ndarray, pdf_of_directions, subdivisions: int = SUBDIVISIONS,
               refined: int = REFINED_SUBDIVISIONS) -> ChiSquareResult:
    """Pearson's test of sampled unit ``directions`` (N, 3; NaN rows = rejected samples) against a density."""
    from scipy.stats import chi2

    total = len(directions)
    valid = np.all(np.isfinite(directions), axis=1)
    observed = np.bincount(_cell_index(directions[valid]), minlength=THETA_BINS * PHI_BINS).astype(float)
    expected = integrated_pdf(pdf_of_directions, subdivisions, refined) * total
    # Pool the cells that expect too few samples into one
    small = expected < MIN_EXPECTED
    big_e, big_o = expected[~small], observed[~small]
    pooled_expected, pooled_observed = expected[small].sum(), observed[small].sum()
    if pooled_expected > 0 or pooled_observed > 0:
        big_e = np.append(big_e, max(pooled_expected, 1e-300))
        big_o = np.append(big_o, pooled_observed)
    statistic = float(np.sum((big_o - big_e) ** 2 / big_e))
    dof = len(big_e) - 1
    return ChiSquareResult(statistic, dof, float(chi2.sf(statistic, dof)), float(expected.sum() / total),
                           float(valid.mean()))
