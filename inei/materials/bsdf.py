"""Scattering at surfaces for the path tracer: the classic material as a BSDF, in numba.

A :class:`~inei.materials.Material` becomes the sum of up to four components:

=============  ==========================================================================
component      f_r(ω_o, ω_i) (ω_o toward the viewer, ω_i toward the light, both away from
               the surface, n the shading normal)
=============  ==========================================================================
diffuse        Lambert: K_diff / π
glossy         Phong: K_spec (n+2)/(2π) max(R·ω_i, 0)^K_shi, R = 2(ω_o·n)n − ω_o;
               or Blinn-Phong: K_spec c_B(K_shi) max(n·h, 0)^K_shi, h = (ω_o+ω_i)/|ω_o+ω_i|,
               c_B(k) = (k+2)(k+4) / (8π (2^(−k/2) + k))
mirror         K_mirror δ(ω_i − R): a perfect mirror without Fresnel
dielectric     smooth glass of index ``ior``: reflects with the exact Fresnel
               reflectance F, refracts with (1 − F) K_trans (Snell's law)
=============  ==========================================================================

Normalisation. Both glossy lobes are normalised so that at normal incidence a white lobe
(K_spec = 1) reflects exactly all light: ∫ f_r cos θ_i dω_i = K_spec when ω_o = n. For
Phong this is the classic (n+2)/(2π) (Lafortune & Willems 1994). For Blinn-Phong the
integral has the closed form above (substitute x = cos(θ_i/2)), which behaves as
(k+6)/(8π) for large k; the popular (k+8)/(8π) (Akenine-Möller et al., Real-Time
Rendering) is a little larger (7 % at k = 10), so its lobe would reflect more than K_spec. Away from normal incidence part of a lobe falls below the horizon, so
the albedo only drops: the lobes never create energy (tests/materials/test_white_furnace.py).

Sampling. One component is chosen with probability proportional to the luminance of its
colour (K_diff, K_spec, K_mirror, K_trans); diffuse and glossy are sampled by their own
lobes (cosine hemisphere; cos^n about R; cos^n θ_h for the half vector), and the returned
pdf is the *combined* density p_diff pdf_diff + p_glossy pdf_glossy of both non-delta
components, so that the weight f cos θ_i / pdf is that of one-sample MIS over the lobes.
Delta components return their discrete probability as ``pdf`` and ``delta = True``.

Sidedness. Opaque components are two-sided: normals are flipped to the side of ω_o. The
dielectric uses the geometric normal's side (it points out of the object) to tell
entering from leaving. Transmitted radiance is scaled by 1/η² (η = η_t/η_i), as in pbrt
and Mitsuba (radiance, not importance, is transported).

A subsurface material is a dielectric boundary (K_trans = 1) around its medium; its
diffuse, glossy and mirror colours are not used.
"""
from __future__ import annotations

import math

from numba import njit

from ..sampling import cosine_hemisphere_pdf, power_cosine_pdf, square_to_cosine_hemisphere, square_to_power_cosine
from ..vecmath import FASTMATH, INV_PI, add, dot, neg, normalize, reflect, scale, to_world

# Sampled component kinds
ABSORBED = 0
DIFFUSE_REFLECTION = 1
GLOSSY_REFLECTION = 2
MIRROR_REFLECTION = 3
DIELECTRIC_REFLECTION = 4
DIELECTRIC_TRANSMISSION = 5

MIN_COSINE = 1e-9      # cosines below this count as grazing (no scattering)


def phong_normalisation(shininess: float) -> float:
    """(n+2)/(2π): the modified Phong lobe reflects K_spec at normal incidence."""
    return (shininess + 2.0) / (2.0 * math.pi)


def blinn_phong_normalisation(shininess: float) -> float:
    """c_B(n) = (n+2)(n+4) / (8π (2^(−n/2) + n)): Blinn-Phong reflects K_spec at normal incidence."""
    n = shininess
    return (n + 2.0) * (n + 4.0) / (8.0 * math.pi * (2.0 ** (-n / 2.0) + n))


# --- Fresnel ---------------------------------------------------------------------------------

@njit(fastmath=FASTMATH, cache=True)
def fresnel_dielectric(cos_theta_i, eta):
    """Unpolarised Fresnel reflectance of a smooth dielectric interface.

    ``cos_theta_i`` is the cosine on the incident side (> 0), ``eta`` = η_t / η_i.
    Returns ``(F, cos_theta_t)``; F = 1 and cos_theta_t = 0 under total internal reflection.

        r_∥ = (η cos θ_i − cos θ_t) / (η cos θ_i + cos θ_t),
        r_⊥ = (cos θ_i − η cos θ_t) / (cos θ_i + η cos θ_t),   F = (r_∥² + r_⊥²) / 2
    """
    cos_i = min(max(cos_theta_i, 0.0), 1.0)
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return 1.0, 0.0
    cos_t = math.sqrt(1.0 - sin2_t)
    r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return 0.5 * (r_parl * r_parl + r_perp * r_perp), cos_t


@njit(fastmath=FASTMATH, cache=True, inline="always")
def refract(wo, n, eta, cos_o, cos_t):
    """Refracted direction of ω_o (n on ω_o's side, η = η_t/η_i): −ω_o/η + (cos θ_o/η − cos θ_t) n."""
    return normalize(add(scale(wo, -1.0 / eta), scale(n, cos_o / eta - cos_t)))


# --- the non-delta lobes ----------------------------------------------------------------------

@njit(fastmath=FASTMATH, cache=True, inline="always")
def _glossy_lobe(mats, m, n, wo, wi):
    """(lobe value without K_spec, pdf of the lobe's own sampling) for ω_i."""
    exponent = mats.shininess[m]
    if mats.phong[m]:
        R_dot_wi = dot(reflect(wo, n), wi)
        if R_dot_wi <= 0.0:
            return 0.0, 0.0
        lobe = R_dot_wi ** exponent
        return mats.lobe_normalisation[m] * lobe, power_cosine_pdf(R_dot_wi, exponent)
    h = normalize(add(wo, wi))
    N_dot_H = dot(n, h)
    wo_dot_h = dot(wo, h)
    if N_dot_H <= 0.0 or wo_dot_h <= 0.0:
        return 0.0, 0.0
    return (mats.lobe_normalisation[m] * N_dot_H ** exponent,
            power_cosine_pdf(N_dot_H, exponent) / (4.0 * wo_dot_h))


@njit(fastmath=FASTMATH, cache=True, inline="always")
def facing(n, ng, wo):
    """Shading and geometric normals flipped to the side of ω_o (two-sided surfaces)."""
    if dot(wo, ng) < 0.0:
        return neg(n), neg(ng)
    return n, ng


@njit(fastmath=FASTMATH, cache=True, inline="always")
def eval_bsdf(mats, m, n, ng, wo, wi):
    """The non-delta part of f_r(ω_o, ω_i) and the density with which :func:`sample_bsdf` picks ω_i.

    Parameters
    ----------
    mats : MaterialTable
    m : int
        Material row.
    n, ng : 3-tuples
        Shading and geometric normals (any side).
    wo, wi : 3-tuples
        Unit directions toward the viewer and toward the light.

    Returns
    -------
    f : 3-tuple
        f_r without the cosine (1/sr).
    f_diffuse : 3-tuple
        The diffuse component's share of ``f``.
    pdf : float
        Solid-angle density of sampling ω_i (p_diff pdf_diff + p_glossy pdf_glossy).
    """
    p_diffuse, p_glossy = mats.p_diffuse[m], mats.p_glossy[m]
    zero = (0.0, 0.0, 0.0)
    if p_diffuse + p_glossy <= 0.0:
        return zero, zero, 0.0
    n, ng = facing(n, ng, wo)
    cos_i = dot(n, wi)
    if cos_i <= MIN_COSINE or dot(n, wo) <= MIN_COSINE or dot(wi, ng) <= 0.0:
        return zero, zero, 0.0
    # Lambert: K_diff / π
    k = INV_PI
    f_diffuse = (mats.diffuse[m, 0] * k, mats.diffuse[m, 1] * k, mats.diffuse[m, 2] * k)
    pdf = p_diffuse * cosine_hemisphere_pdf(cos_i)
    f = f_diffuse
    if p_glossy > 0.0:
        lobe, lobe_pdf = _glossy_lobe(mats, m, n, wo, wi)
        f = (f[0] + mats.specular[m, 0] * lobe, f[1] + mats.specular[m, 1] * lobe, f[2] + mats.specular[m, 2] * lobe)
        pdf += p_glossy * lobe_pdf
    return f, f_diffuse, pdf


@njit(fastmath=FASTMATH, cache=True, inline="always")
def sample_bsdf(mats, m, n, ng, wo, u_component, u1, u2):
    """Sample ω_i for ω_o.

    Parameters
    ----------
    mats, m, n, ng, wo
        As in :func:`eval_bsdf`.
    u_component, u1, u2 : float
        Uniform numbers: the component choice and the direction.

    Returns
    -------
    wi : 3-tuple
        The sampled direction (toward the light).
    weight : 3-tuple
        f_r cos θ_i / pdf (0 when the sample failed).
    weight_diffuse : 3-tuple
        The diffuse component's share of ``weight``.
    pdf : float
        Solid-angle density (non-delta) or discrete probability (delta).
    delta : bool
        Whether a delta component was sampled.
    kind : int
        One of the sampled component kinds (ABSORBED ... DIELECTRIC_TRANSMISSION).
    eta : float
        η_t/η_i of a refraction, else 1.
    """
    zero = (0.0, 0.0, 0.0)
    p_diffuse, p_glossy = mats.p_diffuse[m], mats.p_glossy[m]
    p_mirror, p_dielectric = mats.p_mirror[m], mats.p_dielectric[m]
    if p_diffuse == 1.0:
        # Lambert alone: cosine sampling makes the weight f cos θ_i / pdf exactly K_diff
        nf, ngf = facing(n, ng, wo)
        wi = to_world(square_to_cosine_hemisphere(u1, u2), nf)
        cos_i = dot(nf, wi)
        if cos_i <= MIN_COSINE or dot(nf, wo) <= MIN_COSINE or dot(wi, ngf) <= 0.0:
            return wi, zero, zero, 0.0, False, ABSORBED, 1.0
        weight = (mats.diffuse[m, 0], mats.diffuse[m, 1], mats.diffuse[m, 2])
        return wi, weight, weight, cos_i * INV_PI, False, DIFFUSE_REFLECTION, 1.0
    if u_component < p_diffuse + p_glossy:
        # Diffuse or glossy: sample one lobe, weight by the combined density of both
        nf, ngf = facing(n, ng, wo)
        if u_component < p_diffuse:
            wi = to_world(square_to_cosine_hemisphere(u1, u2), nf)
            kind = DIFFUSE_REFLECTION
        else:
            exponent = mats.shininess[m]
            if mats.phong[m]:
                wi = to_world(square_to_power_cosine(u1, u2, exponent), reflect(wo, nf))
            else:
                h = to_world(square_to_power_cosine(u1, u2, exponent), nf)
                wi = reflect(wo, h)
            kind = GLOSSY_REFLECTION
        f, f_diffuse, pdf = eval_bsdf(mats, m, n, ng, wo, wi)
        if pdf <= 0.0:
            return wi, zero, zero, 0.0, False, ABSORBED, 1.0
        cos_i = dot(nf, wi)
        k = cos_i / pdf
        return wi, scale(f, k), scale(f_diffuse, k), pdf, False, kind, 1.0
    if u_component < p_diffuse + p_glossy + p_mirror:
        # Perfect mirror: ω_i = R, weight K_mirror / p_mirror
        nf, ngf = facing(n, ng, wo)
        wi = reflect(wo, nf)
        if dot(wi, ngf) <= 0.0 or dot(nf, wo) <= MIN_COSINE:
            return wi, zero, zero, 0.0, True, ABSORBED, 1.0
        k = 1.0 / p_mirror
        return (wi, (mats.mirror[m, 0] * k, mats.mirror[m, 1] * k, mats.mirror[m, 2] * k), zero,
                p_mirror, True, MIRROR_REFLECTION, 1.0)
    if p_dielectric <= 0.0:
        return wo, zero, zero, 0.0, False, ABSORBED, 1.0
    # Dielectric: the geometric normal points outside; η = η_t/η_i across the interface
    if dot(wo, ng) >= 0.0:
        eta = mats.ior[m]
        nf = n
    else:
        eta = 1.0 / mats.ior[m]
        nf = neg(n)
    cos_o = max(dot(wo, nf), MIN_COSINE)
    F, cos_t = fresnel_dielectric(cos_o, eta)
    if u1 < F:
        # Reflect with probability F: weight F / (p_dielectric F)
        k = 1.0 / p_dielectric
        return reflect(wo, nf), (k, k, k), zero, p_dielectric * F, True, DIELECTRIC_REFLECTION, 1.0
    # Refract with probability 1 − F: weight (1 − F) K_trans / (η² p_dielectric (1 − F))
    wi = refract(wo, nf, eta, cos_o, cos_t)
    k = 1.0 / (eta * eta * p_dielectric)
    return (wi, (mats.transmission[m, 0] * k, mats.transmission[m, 1] * k, mats.transmission[m, 2] * k), zero,
            p_dielectric * (1.0 - F), True, DIELECTRIC_TRANSMISSION, eta)


@njit(fastmath=FASTMATH, cache=True, inline="always")
def has_smooth_component(mats, m):
    """Whether next-event estimation can see the material (it has a diffuse or glossy lobe)."""
    return mats.p_diffuse[m] + mats.p_glossy[m] > 0.0
