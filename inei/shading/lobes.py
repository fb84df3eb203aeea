"""The lecture's specular lobes in the plane of incidence, and Blinn's exponent fitted to Phong's.

The lecture's two specular terms (both as ``max(·, 0)^K_shi``, K_shi the shininess):

- Phong: ``R = 2 (L·N) N - L``, ``I ∝ max(R·V, 0)^n``, a cone of cos^n around R;
- Blinn: ``H = (L + V) / |L + V|``, ``I ∝ max(N·H, 0)^n``, cos^n of the half vector around N.

The lobes live in the plane of incidence, a 2-D frame with x to the right and y up: the
normal is ``N = (0, 1)``, every direction points *away* from the surface point, and a
direction is given by its signed angle from N, positive toward the mirror direction R. The
light comes from angle ``-theta_in``, so ``L = (-sin theta_in, cos theta_in)`` and
``R = (sin theta_in, cos theta_in)``. Outgoing directions ``V`` cover the upper half-plane,
angles in [-90°, 90°].

In this plane the half vector lies halfway between L and V, so the Blinn lobe over V is
``cos^n((phi - theta_in) / 2)``: like Phong's ``cos^n(phi - theta_in)`` but twice as wide,
which is why ``n_Blinn ≈ 4 n_Phong`` gives a highlight of the same size.
:func:`blinn_exponent_for_phong` gives that rule or the exponent fitted in L2; the render
setting ``blinn_match`` (:mod:`inei.shading.matching`) and the figures of
:mod:`inei.figures.lobes` both use it. Pure NumPy, no I/O.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import InputError

NORMAL_2D = np.array([0.0, 1.0])  # N in the plane of incidence

DEFAULT_LOBE_SAMPLES = 361  # half a degree apart over the upper half-plane
DEFAULT_FIT_SAMPLES = 721  # quarter of a degree apart

BLINN_PER_PHONG_RULE = 4.0  # n_Blinn ≈ 4 n_Phong
MATCH_METHODS = ("rule", "fit")
FIT_SEARCH_RANGE = (1.0 / 8.0, 32.0)  # candidate n_Blinn / n_Phong for the coarse search
FIT_GRID_POINTS = 64
FIT_RELATIVE_TOLERANCE = 1e-9
GOLDEN_RATIO_CONJUGATE = (math.sqrt(5.0) - 1.0) / 2.0

LENGTH_EPSILON = 1e-12  # |L + V| below this: H undefined, taken as N (its limit)


class Lobe(NamedTuple):
    """A lobe sampled over outgoing directions (unpacks as ``angles, radii``).

    Attributes
    ----------
    angles : (n,) float
        Signed angle of each direction from N, radians, positive toward R.
    radii : (n,) float
        Relative intensity in that direction, in [0, 1].
    """

    angles: np.ndarray
    radii: np.ndarray


# --- the lecture's vectors in the plane of incidence ------------------------------------

def direction_2d(angle: np.ndarray) -> np.ndarray:
    """Unit vectors (..., 2) at signed angles (radians) from N = (0, 1), positive toward +x."""
    angle = np.asarray(angle, dtype=float)
    return np.stack([np.sin(angle), np.cos(angle)], axis=-1)


def reflect(to_light: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The mirror direction ``R = 2 (L·N) N - L`` of unit vectors (..., d)."""
    N_dot_L = np.sum(to_light * normal, axis=-1, keepdims=True)
    return 2.0 * N_dot_L * normal - to_light


def half_vector(to_light: np.ndarray, to_eye: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """``H = (L + V) / |L + V|`` of unit vectors (..., d); N where L + V vanishes."""
    L_plus_V = to_light + to_eye
    length = np.linalg.norm(L_plus_V, axis=-1, keepdims=True)
    degenerate = length < LENGTH_EPSILON
    H = L_plus_V / np.where(degenerate, 1.0, length)
    return np.where(degenerate, np.broadcast_to(normal, H.shape), H)


def _check_lobe_arguments(theta_in_deg: float, shininess: float, n_samples: int) -> None:
    if not (0.0 <= theta_in_deg <= 90.0):
        raise InputError(None, "theta_in_deg", f"incidence angle must be in [0, 90] degrees, got {theta_in_deg}")
    if not (shininess >= 0.0 and math.isfinite(shininess)):
        raise InputError(None, "shininess", f"shininess must be finite and >= 0, got {shininess}")
    if int(n_samples) != n_samples or n_samples < 2:
        raise InputError(None, "n_samples", f"need an integer >= 2 samples, got {n_samples}")


def outgoing_angles(n_samples: int) -> np.ndarray:
    """``n_samples`` angles (radians) evenly over [-90°, 90°], both ends included."""
    return np.linspace(-math.pi / 2.0, math.pi / 2.0, int(n_samples))


def incidence_vectors(theta_in_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(L, R) in the plane of incidence for light arriving at ``theta_in_deg`` from N."""
    L = direction_2d(-math.radians(theta_in_deg))
    return L, reflect(L, NORMAL_2D)


# --- lobes ---------------------------------------------------------------------------------

def phong_lobe(theta_in_deg: float, shininess: float, n_samples: int = DEFAULT_LOBE_SAMPLES) -> Lobe:
    """Phong's lobe ``max(R·V, 0)^n`` over outgoing directions V in the plane of incidence.

    Parameters
    ----------
    theta_in_deg : float
        Angle of incidence (between L and N), degrees, in [0, 90].
    shininess : float
        K_shi in the lecture (>= 0).
    n_samples : int
        Number of directions V, evenly over [-90°, 90°].

    Returns
    -------
    Lobe
        ``(angles, radii)``, each (n_samples,); peak 1 at V = R.
    """
    _check_lobe_arguments(theta_in_deg, shininess, n_samples)
    angles = outgoing_angles(n_samples)
    V = direction_2d(angles)
    _, R = incidence_vectors(theta_in_deg)
    R_dot_V = V @ R
    return Lobe(angles, np.maximum(R_dot_V, 0.0) ** shininess)


def blinn_lobe(theta_in_deg: float, shininess: float, n_samples: int = DEFAULT_LOBE_SAMPLES) -> Lobe:
    """Blinn's lobe ``max(N·H, 0)^n``, ``H = (L + V) / |L + V|``, over outgoing directions V.

    Parameters and result as :func:`phong_lobe`; the peak is also 1 at V = R (there H = N).
    """
    _check_lobe_arguments(theta_in_deg, shininess, n_samples)
    angles = outgoing_angles(n_samples)
    V = direction_2d(angles)
    L, _ = incidence_vectors(theta_in_deg)
    H = half_vector(L, V, NORMAL_2D)
    N_dot_H = H @ NORMAL_2D
    return Lobe(angles, np.maximum(N_dot_H, 0.0) ** shininess)


def half_vector_lobe(shininess: float, n_samples: int = DEFAULT_LOBE_SAMPLES) -> Lobe:
    """Blinn's term as a distribution of the half vector: ``max(N·H, 0)^n`` over H, around N.

    The angles are those of H (not of V); the lobe does not depend on the incidence.
    """
    _check_lobe_arguments(0.0, shininess, n_samples)
    angles = outgoing_angles(n_samples)
    N_dot_H = direction_2d(angles) @ NORMAL_2D
    return Lobe(angles, np.maximum(N_dot_H, 0.0) ** shininess)


# --- Blinn's exponent matched to Phong's ----------------------------------------------------

def lobe_mismatch(
    n_phong: float,
    n_blinn: float,
    theta_in_deg: float = 0.0,
    n_samples: int = DEFAULT_FIT_SAMPLES,
) -> float:
    """RMS difference between Phong's lobe (exponent ``n_phong``) and Blinn's (``n_blinn``).

    The discrete L2 norm over ``n_samples`` outgoing directions evenly spaced in angle over
    the upper half-plane, at one angle of incidence; this is what the fit minimises.
    """
    _, phong = phong_lobe(theta_in_deg, n_phong, n_samples)
    _, blinn = blinn_lobe(theta_in_deg, n_blinn, n_samples)
    return float(np.sqrt(np.mean((phong - blinn) ** 2)))


def _golden_section_minimize(function, low: float, high: float, relative_tolerance: float) -> float:
    """The minimiser of a unimodal ``function`` on [low, high] by golden-section search."""
    a, b = low, high
    c = b - GOLDEN_RATIO_CONJUGATE * (b - a)
    d = a + GOLDEN_RATIO_CONJUGATE * (b - a)
    f_c, f_d = function(c), function(d)
    while (b - a) > relative_tolerance * max(abs(a) + abs(b), 1.0):
        if f_c <= f_d:  # minimum in [a, d]
            b, d, f_d = d, c, f_c
            c = b - GOLDEN_RATIO_CONJUGATE * (b - a)
            f_c = function(c)
        else:  # minimum in [c, b]
            a, c, f_c = c, d, f_d
            d = a + GOLDEN_RATIO_CONJUGATE * (b - a)
            f_d = function(d)
    return (a + b) / 2.0


def blinn_exponent_for_phong(
    n_phong: float,
    method: str = "rule",
    theta_in_deg: float = 0.0,
    n_samples: int = DEFAULT_FIT_SAMPLES,
) -> float:
    """Blinn's shininess that gives (about) the highlight of Phong's shininess ``n_phong``.

    Parameters
    ----------
    n_phong : float
        Phong's K_shi (>= 0).
    method : {"rule", "fit"}
        ``"rule"``: ``4 n_phong``. ``"fit"``: the exponent minimising :func:`lobe_mismatch`
        at ``theta_in_deg`` (coarse log-spaced search over n_phong/8 .. 32 n_phong, then
        golden-section refinement). In the plane of incidence the fit is close to
        ``4 n + 1.3`` at every incidence.
    theta_in_deg : float
        Angle of incidence for the fit, degrees.
    n_samples : int
        Directions over which the fit compares the lobes.
    """
    if method not in MATCH_METHODS:
        raise InputError(None, "method", f"exponent match must be one of {MATCH_METHODS}, got {method!r}")
    _check_lobe_arguments(theta_in_deg, n_phong, n_samples)
    if method == "rule" or n_phong == 0.0:
        return BLINN_PER_PHONG_RULE * float(n_phong)

    def mismatch(n_blinn: float) -> float:
        return lobe_mismatch(n_phong, n_blinn, theta_in_deg, n_samples)

    # Coarse search brackets the minimum, golden section refines it
    candidates = n_phong * np.geomspace(*FIT_SEARCH_RANGE, FIT_GRID_POINTS)
    errors = [mismatch(m) for m in candidates]
    best = int(np.argmin(errors))
    low = candidates[max(best - 1, 0)]
    high = candidates[min(best + 1, FIT_GRID_POINTS - 1)]
    return _golden_section_minimize(mismatch, float(low), float(high), FIT_RELATIVE_TOLERANCE)
