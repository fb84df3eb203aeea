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

Metallic-roughness. A material that carries glTF's metallic-roughness description
(``MaterialTable.microfacet``) is not the classic sum above but the glTF BRDF (glTF 2.0,
appendix B), with c the base colour, m the metalness, α = ρ² the GGX roughness and
h = (ω_o+ω_i)/|ω_o+ω_i|:

    f_r = F(ω_o·h) D(h) G(ω_o, ω_i) / (4 cos θ_o cos θ_i)  +  (1 − m)(1 − F_d(ω_o·h)) c / π
    F   = F0 + (1 − F0)(1 − ω_o·h)^5,   F0 = (1 − m) 0.04 + m c          (Schlick)
    F_d = 0.04 + 0.96 (1 − ω_o·h)^5                                       (the dielectric base's F)
    D   = α² / (π ((n·h)² (α² − 1) + 1)²)                                 (GGX, Trowbridge-Reitz)
    G   = G_1(ω_o) G_1(ω_i),   G_1(ω) = 2 / (1 + √(1 + α² tan² θ))        (Smith, separable)

The masking-shadowing term is the *separable* Smith form (Walter et al. 2007, eq. 23), as
in Mitsuba 3's microfacet plugins, not the height-correlated one (Heitz 2014, eq. 99): it
is a little darker at grazing angles, and it lets the Mitsuba comparison be exact. Single
scattering only: a rough white metal loses the energy of multiple bounces between
microfacets (a few per cent at α = 0.5, tests/materials/test_white_furnace.py).

The GGX lobe is sampled by its distribution of visible normals (Heitz 2018, "Sampling the
GGX Distribution of Visible Normals", listing 1): h ∼ G_1(ω_o) max(ω_o·h, 0) D(h) / cos θ_o,
ω_i = reflect(ω_o, h), so pdf(ω_i) = G_1(ω_o) D(h) / (4 cos θ_o). The diffuse base is
cosine sampled; the lobe is chosen with probability ∝ luminance of F0 (``p_glossy``, at
least ``MIN_GGX_PROBABILITY`` in :mod:`.table`: Fresnel makes even a black base reflect at
grazing angles), the base with the rest (``p_diffuse``, 0 for a metal), and the pdf is the
combined density again.
"""
from __future__ import annotations

import math

from numba import njit

from ..inlined import inlined
from ..sampling import cosine_hemisphere_pdf, power_cosine_pdf, square_to_cosine_hemisphere, square_to_power_cosine
from .metallic_roughness import DIELECTRIC_F0
from ..vecmath import FASTMATH, INV_PI, add, cross, dot, neg, normalize, orthonormal_basis, reflect, scale, to_world

# Sampled component kinds
ABSORBED = 0
DIFFUSE_REFLECTION = 1
GLOSSY_REFLECTION = 2
MIRROR_REFLECTION = 3
DIELECTRIC_REFLECTION = 4
DIELECTRIC_TRANSMISSION = 5

MIN_COSINE = 1e-9      # cosines below this count as grazing (no scattering)


@njit(cache=True)
def phong_normalisation(shininess):
    """(n+2)/(2π): the modified Phong lobe reflects K_spec at normal incidence."""
    return (shininess + 2.0) / (2.0 * math.pi)


@njit(cache=True)
def blinn_phong_normalisation(shininess):
    """c_B(n) = (n+2)(n+4) / (8π (2^(−n/2) + n)): Blinn-Phong reflects K_spec at normal incidence."""
    n = shininess
    return (n + 2.0) * (n + 4.0) / (8.0 * math.pi * (2.0 ** (-0.5 * n) + n))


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


@inlined(fastmath=FASTMATH)
def refract(wo, n, eta, cos_o, cos_t):
    """Refracted direction of ω_o (n on ω_o's side, η = η_t/η_i): −ω_o/η + (cos θ_o/η − cos θ_t) n."""
    return normalize(add(scale(wo, -1.0 / eta), scale(n, cos_o / eta - cos_t)))


# --- the non-delta lobes ----------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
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


@inlined(fastmath=FASTMATH)
def facing(n, ng, wo):
    """Shading and geometric normals flipped to the side of ω_o (two-sided surfaces)."""
    if dot(wo, ng) < 0.0:
        return neg(n), neg(ng)
    return n, ng


# --- GGX microfacets (glTF metallic-roughness) ------------------------------------------------

@inlined(fastmath=FASTMATH)
def to_local(w, n):
    """``w`` in the frame (s, t, n) of :func:`~inei.vecmath.orthonormal_basis` (the inverse of ``to_world``)."""
    s, t = orthonormal_basis(n)
    return dot(w, s), dot(w, t), dot(w, n)


@inlined(fastmath=FASTMATH)
def ggx_distribution(N_dot_H, alpha):
    """D(h) = α² / (π ((n·h)² (α² − 1) + 1)²), the GGX density of microfacet normals (1/sr, projected)."""
    if N_dot_H <= 0.0:
        return 0.0
    a2 = alpha * alpha
    denominator = N_dot_H * N_dot_H * (a2 - 1.0) + 1.0
    return a2 / (math.pi * denominator * denominator)


@inlined(fastmath=FASTMATH)
def smith_masking(cos_theta, alpha):
    """G_1(ω) = 2 / (1 + √(1 + α² tan² θ)): the GGX microfacets seen from a direction at cos θ."""
    if cos_theta <= 0.0:
        return 0.0
    cos2 = cos_theta * cos_theta
    tan2 = max(1.0 - cos2, 0.0) / cos2
    return 2.0 / (1.0 + math.sqrt(1.0 + alpha * alpha * tan2))


@inlined(fastmath=FASTMATH)
def schlick_weight(cos_theta):
    """(1 − cos θ)^5, Schlick's weight of the white grazing reflection: F = F0 + (1 − F0)(1 − cos θ)^5."""
    x = min(max(1.0 - cos_theta, 0.0), 1.0)
    x2 = x * x
    return x2 * x2 * x


@inlined(fastmath=FASTMATH)
def sample_visible_normal(wo_local, alpha, u1, u2):
    """A GGX normal h (local frame) with density G_1(ω_o) max(ω_o·h, 0) D(h) / cos θ_o (Heitz 2018, listing 1)."""
    # Stretch ω_o to the hemisphere configuration (α = 1)
    Vh = normalize((alpha * wo_local[0], alpha * wo_local[1], wo_local[2]))
    lensq = Vh[0] * Vh[0] + Vh[1] * Vh[1]
    if lensq > 0.0:
        k = 1.0 / math.sqrt(lensq)
        T1 = (-Vh[1] * k, Vh[0] * k, 0.0)
    else:
        T1 = (1.0, 0.0, 0.0)
    T2 = cross(Vh, T1)
    # A point on the disk, squeezed onto the part of it that the visible half-sphere projects to
    r = math.sqrt(u1)
    phi = 2.0 * math.pi * u2
    t1 = r * math.cos(phi)
    t2 = r * math.sin(phi)
    s = 0.5 * (1.0 + Vh[2])
    t2 = (1.0 - s) * math.sqrt(max(1.0 - t1 * t1, 0.0)) + s * t2
    # Lift it onto the hemisphere, then unstretch
    t3 = math.sqrt(max(1.0 - t1 * t1 - t2 * t2, 0.0))
    Nh = add(add(scale(T1, t1), scale(T2, t2)), scale(Vh, t3))
    return normalize((alpha * Nh[0], alpha * Nh[1], max(Nh[2], 0.0)))


@inlined(fastmath=FASTMATH)
def eval_metallic_roughness(mats, m, n, ng, wo, wi):
    """f_r, its diffuse base's share and the sampling density of the glTF BRDF (module docstring).

    Arguments and results as in :func:`eval_bsdf`; the row's ``microfacet`` flag is set.
    """
    zero = (0.0, 0.0, 0.0)
    n, ng = facing(n, ng, wo)
    cos_i, cos_o = dot(n, wi), dot(n, wo)
    if cos_i <= MIN_COSINE or cos_o <= MIN_COSINE or dot(wi, ng) <= 0.0:
        return zero, zero, 0.0
    h = normalize(add(wo, wi))
    N_dot_H, wo_dot_h = dot(n, h), dot(wo, h)
    alpha, metallic = mats.alpha[m], mats.metallic[m]
    w = schlick_weight(wo_dot_h)
    # The diffuse base: (1 − m)(1 − F_d) c / π
    k = (1.0 - metallic) * (1.0 - (DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * w)) * INV_PI
    f_diffuse = (mats.base_color[m, 0] * k, mats.base_color[m, 1] * k, mats.base_color[m, 2] * k)
    # The GGX lobe: F D G / (4 cos θ_o cos θ_i)
    D = ggx_distribution(N_dot_H, alpha)
    G1_o = smith_masking(cos_o, alpha)
    lobe = D * G1_o * smith_masking(cos_i, alpha) / (4.0 * cos_o * cos_i)
    F0 = _metallic_F0(mats, m)
    F = (F0[0] + (1.0 - F0[0]) * w, F0[1] + (1.0 - F0[1]) * w, F0[2] + (1.0 - F0[2]) * w)
    f = add(f_diffuse, scale(F, lobe))
    pdf = mats.p_diffuse[m] * cosine_hemisphere_pdf(cos_i) + mats.p_glossy[m] * G1_o * D / (4.0 * cos_o)
    return f, f_diffuse, pdf


@inlined(fastmath=FASTMATH)
def _metallic_F0(mats, m):
    """F0 = (1 − m) 0.04 + m c: the reflectance at normal incidence of a metallic-roughness row."""
    metallic = mats.metallic[m]
    k = (1.0 - metallic) * DIELECTRIC_F0
    return (k + metallic * mats.base_color[m, 0], k + metallic * mats.base_color[m, 1],
            k + metallic * mats.base_color[m, 2])


@inlined(fastmath=FASTMATH)
def sample_metallic_roughness(mats, m, n, ng, wo, u_component, u1, u2):
    """ω_i for ω_o from the glTF BRDF: the GGX lobe by its visible normals, or the cosine-sampled base.

    Returns ``(wi, weight, weight_diffuse, pdf, kind)`` as :func:`sample_bsdf` does.
    """
    zero = (0.0, 0.0, 0.0)
    nf, ngf = facing(n, ng, wo)
    if u_component < mats.p_glossy[m]:
        h = to_world(sample_visible_normal(to_local(wo, nf), mats.alpha[m], u1, u2), nf)
        wi = reflect(wo, h)
        kind = GLOSSY_REFLECTION
    else:
        wi = to_world(square_to_cosine_hemisphere(u1, u2), nf)
        kind = DIFFUSE_REFLECTION
    f, f_diffuse, pdf = eval_metallic_roughness(mats, m, n, ng, wo, wi)
    if pdf <= 0.0:
        return wi, zero, zero, 0.0, ABSORBED
    k = dot(nf, wi) / pdf
    return wi, scale(f, k), scale(f_diffuse, k), pdf, kind


@inlined(fastmath=FASTMATH)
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
    return _eval_bsdf(mats.any_microfacet, mats, m, n, ng, wo, wi)


@inlined(fastmath=FASTMATH)
def _eval_bsdf(any_microfacet, mats, m, n, ng, wo, wi):
    if any_microfacet is not None:   # the GGX BRDF is compiled for tables that have such rows only
        if mats.microfacet[m]:
            return eval_metallic_roughness(mats, m, n, ng, wo, wi)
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


@inlined(fastmath=FASTMATH)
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
    return _sample_bsdf(mats.any_microfacet, mats, m, n, ng, wo, u_component, u1, u2)


@inlined(fastmath=FASTMATH)
def _sample_bsdf(any_microfacet, mats, m, n, ng, wo, u_component, u1, u2):
    zero = (0.0, 0.0, 0.0)
    if any_microfacet is not None:
        if mats.microfacet[m]:
            wi, weight, weight_diffuse, pdf, kind = sample_metallic_roughness(mats, m, n, ng, wo, u_component,
                                                                              u1, u2)
            return wi, weight, weight_diffuse, pdf, False, kind, 1.0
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


@inlined(fastmath=FASTMATH)
def has_smooth_component(mats, m):
    """Whether next-event estimation can see the material (it has a diffuse or glossy lobe)."""
    return mats.p_diffuse[m] + mats.p_glossy[m] > 0.0


@inlined(fastmath=FASTMATH)
def lambert_alone(mats, m):
    """Whether the material is Lambert's lobe alone, which :func:`sample_bsdf` samples cosine-weighted
    about the shading normal."""
    return _lambert_alone(mats.any_microfacet, mats, m)


@inlined(fastmath=FASTMATH)
def _lambert_alone(any_microfacet, mats, m):
    if any_microfacet is not None:
        if mats.microfacet[m]:
            return False
    return mats.p_diffuse[m] == 1.0
