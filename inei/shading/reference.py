"""The lecture's local illumination model as pure, vectorised NumPy functions.

This module is the readable reference: each function is one term of the lecture's
equation, and :func:`terms` / :func:`shade` put them together. The fused kernels in
:mod:`inei.shading.kernels` must agree with it.

Conventions
-----------
N, L, V, R and H are unit world-space vectors pointing *away* from the shaded point:
N the surface normal, L toward the light, V toward the eye, R the mirror direction of L
about N, H the half vector between L and V. ⊗ is the per-channel (RGB) product.
Arrays may have any leading shape ``(...)``; vectors are ``(..., 3)``, colours ``(..., 3)``
or ``(3,)``, scalars ``(...)``. A zero vector stays zero when normalised, so degenerate
geometry (a point at the light, a zero normal) gives zero, never NaN.

Two conventions are implemented:

``"lecture"``
    I_tot = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + d^k (I_diff^k + I_spec^k) },
    no clamping.
``"opengl"``
    The OpenGL 2.1 fixed-function equation (spec §2.14.1): the attenuation also scales the
    per-light ambient, c = e + a_cm a_cs + Σ_k d^k C_spot^k (I_amb^k + I_diff^k + f^k I_spec^k)
    where f^k = 1 if N·L > 0 else 0, and C_spot = 1 for a spot cutoff of 180° (the spot
    exponent only acts inside a cone); the result is clamped to [0, 1] unless ``clamp=False``;
    with ``separate_specular`` the result is clamp(clamp(primary) + clamp(secondary)).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from ..lights import DirectionalLight, LocalLight, SpotLight, falloff
from ..materials import DEFAULT_SPECULAR_MODEL, SPECULAR_MODELS, Material, resolve_specular_model  # noqa: F401

CONVENTIONS = ("lecture", "opengl")


# --- vector helpers -------------------------------------------------------------------

def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the last axis: (..., 3) · (..., 3) -> (...)."""
    return np.sum(a * b, axis=-1)


def normalize(v: np.ndarray) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero."""
    v = np.asarray(v, dtype=np.float64)
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, length, out=np.zeros(np.broadcast_shapes(v.shape, length.shape)), where=length > 0)


def positive_power(base: np.ndarray, exponent: float) -> np.ndarray:
    """max(base, 0)^exponent with 0^0 = 1 (the lecture's max(x, 0)^K_shi)."""
    return np.power(np.maximum(base, 0.0), exponent)


# --- the lecture's terms --------------------------------------------------------------

def diffuse(normal, to_light, K_diff, L_diff) -> np.ndarray:
    """Lambert diffuse term: I_diff = max(N·L, 0) K_diff ⊗ L_diff."""
    N_dot_L = dot(normal, to_light)
    return np.maximum(N_dot_L, 0.0)[..., None] * (np.asarray(K_diff) * np.asarray(L_diff))


def reflect(to_light, normal) -> np.ndarray:
    """Mirror direction of L about N: R = 2(L·N)N − L."""
    return 2.0 * dot(to_light, normal)[..., None] * normal - to_light


def half_vector(to_light, to_eye) -> np.ndarray:
    """Half vector H = (L + V) / |L + V| (zero where L = −V)."""
    return normalize(np.asarray(to_light) + np.asarray(to_eye))


def phong_specular(normal, to_light, to_eye, K_spec, L_spec, K_shi) -> np.ndarray:
    """Phong specular term: I_spec = max(R·V, 0)^K_shi K_spec ⊗ L_spec, R = 2(L·N)N − L."""
    R_dot_V = dot(reflect(to_light, normal), to_eye)
    return positive_power(R_dot_V, K_shi)[..., None] * (np.asarray(K_spec) * np.asarray(L_spec))


def blinn_specular(normal, to_light, to_eye, K_spec, L_spec, K_shi) -> np.ndarray:
    """Blinn-Phong specular term: I_spec = max(N·H, 0)^K_shi K_spec ⊗ L_spec, H = (L+V)/|L+V|."""
    N_dot_H = dot(normal, half_vector(to_light, to_eye))
    return positive_power(N_dot_H, K_shi)[..., None] * (np.asarray(K_spec) * np.asarray(L_spec))


def ambient(K_amb, L_amb) -> np.ndarray:
    """Per-light ambient term: I_amb = K_amb ⊗ L_amb."""
    return np.asarray(K_amb, dtype=np.float64) * np.asarray(L_amb, dtype=np.float64)


def global_ambient(L_glob, K_amb) -> np.ndarray:
    """Global ambient term: L_glob ⊗ K_amb."""
    return np.asarray(L_glob, dtype=np.float64) * np.asarray(K_amb, dtype=np.float64)


global_ambient_term = global_ambient  # shade()'s keyword of the same name shadows it


def distance_attenuation(distance, attenuation) -> np.ndarray:
    """Distance attenuation d = 1 / (s_c + s_l r + s_q r²), ``attenuation = (s_c, s_l, s_q)``
    (:func:`inei.lights.falloff.distance_attenuation` over arrays)."""
    s_c, s_l, s_q = attenuation
    return falloff.distance_attenuation_array(s_c, s_l, s_q, np.asarray(distance, dtype=np.float64))


def spot_factor(to_light, spot_direction, spot_exponent, cos_cutoff=-1.0) -> np.ndarray:
    """Spot factor C_spot = max(−L·L_dir, 0)^s_exp inside the cone, 0 outside
    (:func:`inei.lights.falloff.spot_factor` over arrays).

    ``cos_cutoff`` is the cosine of the cutoff half-angle; a point is inside when
    −L·L_dir >= cos_cutoff (−1: no cone, OpenGL's 180°).
    """
    cos_to_axis = -dot(to_light, np.asarray(spot_direction, dtype=np.float64))
    return falloff.spot_factor_array(cos_to_axis, float(cos_cutoff), float(spot_exponent))


def windowed_attenuation(distance, range_) -> np.ndarray:
    """KHR_lights_punctual's d = clamp(1 − (r/range)⁴, 0, 1) / r² (``range`` = ∞: 1/r²)
    (:func:`inei.lights.falloff.windowed_attenuation` over arrays)."""
    return falloff.windowed_attenuation_array(np.asarray(distance, dtype=np.float64), falloff.inverse_range(range_))


def smooth_cone_factor(to_light, spot_direction, cos_outer, cos_inner) -> np.ndarray:
    """KHR_lights_punctual's C_spot = t², t = clamp((−L·L_dir − cos θ_o)/(cos θ_i − cos θ_o), 0, 1)
    (:func:`inei.lights.falloff.smooth_cone_factor` over arrays)."""
    cos_to_axis = -dot(to_light, np.asarray(spot_direction, dtype=np.float64))
    return falloff.smooth_cone_factor_array(cos_to_axis, float(cos_outer), float(cos_inner))


def light_attenuation(light, distance) -> np.ndarray:
    """d of a point or spot light, by its ``distance_falloff``."""
    if light.distance_falloff == "windowed":
        return windowed_attenuation(distance, light.range)
    return distance_attenuation(distance, light.attenuation)


def light_cone_factor(light: SpotLight, to_light) -> np.ndarray:
    """C_spot of a spot light, by its ``cone_falloff``."""
    if light.cone_falloff == "smooth":
        return smooth_cone_factor(to_light, light.direction, light.cos_cutoff, light.cos_inner)
    return spot_factor(to_light, light.direction, light.spot_exponent, light.cos_cutoff)


# --- the whole equation ---------------------------------------------------------------

@dataclass
class LightTerms:
    """One light's terms at every shaded point, and the vectors that made them.

    ``ambient``, ``diffuse`` and ``specular`` are I_amb, I_diff and I_spec (for the
    ``opengl`` convention, I_spec already includes the f rule); ``spot`` is C_spot and
    ``attenuation`` is d. ``contribution`` is what this light adds to I_tot.
    """

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    spot: np.ndarray
    attenuation: np.ndarray
    to_light: np.ndarray
    reflected: np.ndarray
    half: np.ndarray
    N_dot_L: np.ndarray
    R_dot_V: np.ndarray
    N_dot_H: np.ndarray
    distance: np.ndarray
    convention: str = "lecture"

    @property
    def weighted_ambient(self) -> np.ndarray:
        """This light's ambient as it enters the sum (C_spot I_amb; OpenGL: d C_spot I_amb)."""
        weight = self.spot if self.convention == "lecture" else self.spot * self.attenuation
        return weight[..., None] * self.ambient

    @property
    def weighted_diffuse(self) -> np.ndarray:
        """C_spot d I_diff."""
        return (self.spot * self.attenuation)[..., None] * self.diffuse

    @property
    def weighted_specular(self) -> np.ndarray:
        """C_spot d I_spec."""
        return (self.spot * self.attenuation)[..., None] * self.specular

    @property
    def contribution(self) -> np.ndarray:
        return self.weighted_ambient + self.weighted_diffuse + self.weighted_specular


@dataclass
class ShadingTerms:
    """Every term of the equation at every shaded point (see :func:`terms`)."""

    emission: np.ndarray
    global_ambient: np.ndarray
    lights: list[LightTerms]
    normal: np.ndarray
    to_eye: np.ndarray
    convention: str = "lecture"
    clamp: bool = False
    separate_specular: bool = False

    def primary(self) -> np.ndarray:
        """Everything but the specular terms."""
        total = self.emission + self.global_ambient
        for light in self.lights:
            total = total + light.weighted_ambient + light.weighted_diffuse
        return total

    def secondary(self) -> np.ndarray:
        """The sum of the weighted specular terms."""
        total = np.zeros_like(self.emission)
        for light in self.lights:
            total = total + light.weighted_specular
        return total

    def unclamped_total(self) -> np.ndarray:
        """I_tot before any clamping: the plain sum of every weighted term."""
        return self.primary() + self.secondary()

    def total(self) -> np.ndarray:
        """I_tot, clamped the way the convention says."""
        if not self.clamp:
            return self.unclamped_total()
        if self.separate_specular:
            return np.clip(np.clip(self.primary(), 0, 1) + np.clip(self.secondary(), 0, 1), 0, 1)
        return np.clip(self.unclamped_total(), 0, 1)


def _light_geometry(light: LocalLight, points: np.ndarray):
    """L, r and the attenuation d of one light at every point."""
    if isinstance(light, DirectionalLight):
        to_light = np.broadcast_to(-np.asarray(light.direction), points.shape)
        distance = np.full(points.shape[:-1], np.inf)
        return np.array(to_light), distance, np.ones(points.shape[:-1])
    offset = np.asarray(light.position) - points
    distance = np.linalg.norm(offset, axis=-1)
    return normalize(offset), distance, light_attenuation(light, distance)



def terms(points, normals, eye, material: Material, lights: Sequence[LocalLight], *,
          global_ambient=(0.0, 0.0, 0.0), specular: Optional[str] = None,
          convention: str = "lecture", local_viewer: bool = True, viewer_direction=None,
          two_sided: bool = False, back_facing=None, clamp: Optional[bool] = None,
          separate_specular: bool = False) -> ShadingTerms:
    """Every term of the local model at ``points`` (see :func:`shade` for the arguments)."""
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    points = np.asarray(points, dtype=np.float64)
    normals = normalize(np.broadcast_to(np.asarray(normals, dtype=np.float64), points.shape))
    if local_viewer:
        to_eye = normalize(np.asarray(eye, dtype=np.float64) - points)
    else:
        if viewer_direction is None:
            raise ValueError("local_viewer=False needs viewer_direction (the camera's backward axis)")
        to_eye = np.broadcast_to(normalize(np.asarray(viewer_direction, dtype=np.float64)), points.shape)

    # Two-sided lighting: back faces use the flipped normal and the back material.
    if two_sided:
        if back_facing is None:
            back_facing = dot(normals, to_eye) < 0
        back_facing = np.asarray(back_facing, dtype=bool)
        normals = np.where(back_facing[..., None], -normals, normals)
        front, back = material, material.back_material
        choose = lambda name: np.where(back_facing[..., None], np.asarray(getattr(back, name)),  # noqa: E731
                                       np.asarray(getattr(front, name)))
        K_amb, K_diff, K_spec, L_emi = (choose(n) for n in ("ambient", "diffuse", "specular", "emission"))
        K_shi = np.where(back_facing, back.shininess, front.shininess)
    else:
        K_amb, K_diff, K_spec, L_emi = (np.asarray(getattr(material, n), dtype=np.float64)
                                        for n in ("ambient", "diffuse", "specular", "emission"))
        K_shi = material.shininess
    model = resolve_specular_model(material, specular)
    leading = points.shape[:-1]

    light_terms = []
    for light in lights:
        to_light, distance, attenuation = _light_geometry(light, points)
        N_dot_L = dot(normals, to_light)
        reflected = reflect(to_light, normals)
        half = half_vector(to_light, to_eye)
        R_dot_V = dot(reflected, to_eye)
        N_dot_H = dot(normals, half)
        cosine = R_dot_V if model == "phong" else N_dot_H
        I_spec = positive_power(cosine, K_shi)[..., None] * (K_spec * np.asarray(light.specular))
        if convention == "opengl":
            I_spec = np.where((N_dot_L > 0)[..., None], I_spec, 0.0)  # the spec's f_i rule
        # OpenGL's spot factor is 1 for a cutoff of 180°, whatever the exponent (§2.14.1).
        gl_no_cone = convention == "opengl" and isinstance(light, SpotLight) and light.cos_cutoff <= -1.0
        if isinstance(light, SpotLight) and not gl_no_cone:
            C_spot = light_cone_factor(light, to_light)
        else:
            C_spot = np.ones(leading)
        light_terms.append(LightTerms(
            ambient=np.broadcast_to(ambient(K_amb, light.ambient), leading + (3,)).copy(),
            diffuse=np.maximum(N_dot_L, 0.0)[..., None] * (K_diff * np.asarray(light.diffuse)),
            specular=I_spec, spot=C_spot, attenuation=attenuation,
            to_light=to_light, reflected=reflected, half=half,
            N_dot_L=N_dot_L, R_dot_V=R_dot_V, N_dot_H=N_dot_H, distance=distance,
            convention=convention))

    return ShadingTerms(
        emission=np.broadcast_to(L_emi, leading + (3,)).astype(np.float64),
        global_ambient=np.broadcast_to(global_ambient_term(global_ambient, K_amb), leading + (3,)).astype(np.float64),
        lights=light_terms, normal=normals, to_eye=np.asarray(to_eye), convention=convention,
        clamp=(convention == "opengl") if clamp is None else bool(clamp),
        separate_specular=separate_specular)


def shade(points, normals, eye, material: Material, lights: Sequence[LocalLight], *,
          global_ambient=(0.0, 0.0, 0.0), specular: Optional[str] = None,
          convention: str = "lecture", local_viewer: bool = True, viewer_direction=None,
          two_sided: bool = False, back_facing=None, clamp: Optional[bool] = None,
          separate_specular: bool = False) -> np.ndarray:
    """Shade points with the local illumination model; returns linear RGB ``(..., 3)``.

    I_tot = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + d^k (I_diff^k + I_spec^k) }

    Parameters
    ----------
    points : (..., 3) float
        World-space positions of the shaded points.
    normals : (..., 3) float
        Surface normals N (normalised here).
    eye : (3,) float
        Eye position; V = normalize(eye − point) when ``local_viewer``.
    material : Material
        K_amb, K_diff, K_spec, K_shi and L_emi.
    lights : sequence of DirectionalLight, PointLight, SpotLight
        Any number of lights.
    global_ambient : (3,) float
        L_glob, the scene's global ambient light.
    specular : {"blinn", "phong"} or None
        Highlight model; ``None`` uses the material's, else Blinn-Phong.
    convention : {"lecture", "opengl"}
        The lecture's equation, or OpenGL 2.1 fixed-function lighting.
    local_viewer : bool
        False makes V the constant ``viewer_direction`` (OpenGL: (0, 0, 1) in eye space).
    viewer_direction : (3,) float
        The camera's backward axis, used when ``local_viewer`` is False.
    two_sided : bool
        Light back faces with the flipped normal and ``material.back``.
    back_facing : (...) bool or None
        Which points are seen from behind; ``None`` takes N·V < 0.
    clamp : bool or None
        Clamp to [0, 1]; ``None``: only for the ``opengl`` convention.
    separate_specular : bool
        OpenGL's GL_SEPARATE_SPECULAR_COLOR: clamp(clamp(primary) + clamp(secondary)).
    """
    return terms(points, normals, eye, material, lights, global_ambient=global_ambient,
                 specular=specular, convention=convention, local_viewer=local_viewer,
                 viewer_direction=viewer_direction, two_sided=two_sided, back_facing=back_facing,
                 clamp=clamp, separate_specular=separate_specular).total()
