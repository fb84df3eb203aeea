"""Figures of the specular lobes: polar plots, Blinn's exponent against Phong's, highlight shapes.

The lobes, the lecture's vectors in the plane of incidence and the exponent fit are
:mod:`inei.shading.lobes` (its docstring gives the 2-D frame: N = (0, 1), directions by
their signed angle from N, positive toward R); this module only draws them, and computes
the per-pixel highlights of :func:`highlight_images` from the same formulas.

Figures are drawn with :class:`matplotlib.figure.Figure` directly (Agg canvas, no pyplot
state, no display) and written atomically; the suffix picks PNG or SVG.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..shading.lobes import (BLINN_PER_PHONG_RULE, DEFAULT_LOBE_SAMPLES, blinn_exponent_for_phong, blinn_lobe,
                             half_vector, half_vector_lobe, lobe_mismatch, phong_lobe, reflect)
from .output import FIGURE_DPI, check_figure_path, new_figure, save_figure

DEFAULT_SHININESS_SERIES = (1, 5, 20, 100)
DEFAULT_INCIDENCE_SERIES = (0, 30, 60)

RATIO_INCIDENCE_SERIES = (0, 30, 60, 80)
RATIO_SHININESS_SERIES = tuple(float(n) for n in np.geomspace(1.0, 200.0, 17))

MIN_FIGURE_WIDTH_IN = 10.5  # room for the title and the legend
PHONG_COLOUR = "tab:blue"
BLINN_COLOUR = "tab:orange"
LIGHT_COLOUR = "tab:red"
NORMAL_COLOUR = "black"
MIRROR_COLOUR = "tab:green"


# --- Blinn's exponent for a figure ---------------------------------------------------------

def matched_blinn_exponent(n_phong: float, match: str | None, theta_in_deg: float = 0.0) -> float:
    """Blinn's exponent for a figure: the same as Phong's when ``match`` is None."""
    return float(n_phong) if match is None else blinn_exponent_for_phong(n_phong, match, theta_in_deg)


# --- drawing ---------------------------------------------------------------------------------

def _arrow(ax, angle: float, label: str, colour: str, length: float = 1.12) -> None:
    ax.annotate(
        "", xy=(angle, length), xytext=(angle, 0.0),
        arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.2, shrinkA=0, shrinkB=0),
    )
    ax.text(angle, length + 0.12, label, color=colour, ha="center", va="center", fontsize=9, fontweight="bold")


def _vector_arrows(ax, theta_in: float) -> None:
    """Arrows for N, L and R; directions that coincide (normal incidence) share one label."""
    arrows: dict[float, list[tuple[str, str]]] = {}
    for angle, label, colour in ((0.0, "N", NORMAL_COLOUR),
                                 (-math.radians(theta_in), "L", LIGHT_COLOUR),
                                 (math.radians(theta_in), "R", MIRROR_COLOUR)):
        arrows.setdefault(round(angle, 9), []).append((label, colour))
    for angle, labelled in arrows.items():
        _arrow(ax, angle, " = ".join(label for label, _ in labelled), labelled[0][1])


def _half_polar_axes(ax) -> None:
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)  # positive angles (toward R) to the right
    ax.set_thetamin(-90)
    ax.set_thetamax(90)
    ax.set_rlim(0.0, 1.3)
    ax.set_rticks([0.5, 1.0])
    ax.set_thetagrids([-90, -60, -30, 0, 30, 60, 90])
    ax.tick_params(labelsize=7)


def plot_lobes(
    path: str | os.PathLike,
    shininess: Sequence[float] = DEFAULT_SHININESS_SERIES,
    incidence: Sequence[float] = DEFAULT_INCIDENCE_SERIES,
    *,
    blinn_match: str | None = None,
    show_half_vector: bool = True,
    n_samples: int = DEFAULT_LOBE_SAMPLES,
    dpi: int = FIGURE_DPI,
) -> Path:
    """The lecture's polar figure: Phong's and Blinn's lobes for shininess × incidence.

    One polar plot per (incidence, shininess) pair, rows by incidence: Phong's
    ``max(R·V, 0)^n`` (around R), Blinn's ``max(N·H, 0)^n`` over V, and (dotted) Blinn's
    term over the half vector H (around N), with arrows for N, L and R.

    Parameters
    ----------
    path : str or PathLike
        ``.png`` or ``.svg`` file, written atomically.
    shininess, incidence : sequence of float
        K_shi values (columns) and angles of incidence in degrees (rows).
    blinn_match : {None, "rule", "fit"}
        Blinn's exponent: the same n (lecture), ``4 n`` or fitted (:func:`blinn_exponent_for_phong`).
    show_half_vector : bool
        Also draw Blinn's term over H around N.
    """
    path = check_figure_path(path)
    shininess, incidence = list(shininess), list(incidence)
    if not shininess or not incidence:
        raise InputError(None, "shininess" if not shininess else "incidence", "need at least one value")
    figure = new_figure(max(2.6 * len(shininess), MIN_FIGURE_WIDTH_IN), 2.0 * len(incidence) + 0.9)
    axes = figure.subplots(len(incidence), len(shininess), subplot_kw={"projection": "polar"}, squeeze=False)
    for row, theta_in in enumerate(incidence):
        for column, n in enumerate(shininess):
            ax = axes[row][column]
            _half_polar_axes(ax)
            n_blinn = matched_blinn_exponent(n, blinn_match, theta_in)
            angles, phong = phong_lobe(theta_in, n, n_samples)
            _, blinn = blinn_lobe(theta_in, n_blinn, n_samples)
            ax.plot(angles, phong, color=PHONG_COLOUR, lw=1.6, label="Phong  max(R·V, 0)ⁿ over V")
            ax.plot(angles, blinn, color=BLINN_COLOUR, lw=1.6, ls="--", label="Blinn  max(N·H, 0)ⁿ over V")
            if show_half_vector:
                h_angles, h_radii = half_vector_lobe(n_blinn, n_samples)
                ax.plot(h_angles, h_radii, color=BLINN_COLOUR, lw=0.9, ls=":", label="Blinn  max(N·H, 0)ⁿ over H")
            _vector_arrows(ax, theta_in)
            blinn_label = f"{n:g}" if blinn_match is None else f"{n_blinn:.3g}"
            ax.set_title(f"θᵢ = {theta_in:g}°,  n = {n:g}" + ("" if blinn_match is None else f" (Blinn {blinn_label})"),
                         fontsize=9, pad=2)
    handles, labels = axes[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=len(handles), fontsize=8, frameon=False)
    match_text = {None: "same n", "rule": "Blinn exponent 4n", "fit": "Blinn exponent fitted"}[blinn_match]
    figure.suptitle(f"Shininess in polar coordinates: Phong R = 2(L·N)N − L vs Blinn H = (L+V)/|L+V| ({match_text})",
                    fontsize=10)
    return save_figure(figure, path, dpi)


def plot_exponent_match(
    path: str | os.PathLike,
    shininess: Sequence[float] = DEFAULT_SHININESS_SERIES,
    theta_in_deg: float = 30.0,
    *,
    ratio_incidence: Sequence[float] = RATIO_INCIDENCE_SERIES,
    ratio_shininess: Sequence[float] = RATIO_SHININESS_SERIES,
    dpi: int = FIGURE_DPI,
) -> Path:
    """Phong's lobe (n) against Blinn's with 4n and with the fitted exponent.

    Top row: one panel per shininess at ``theta_in_deg``, the three lobes against the angle
    from N, with their RMS mismatch. Bottom: fitted ``n_Blinn / n_Phong`` against
    ``n_Phong`` (``ratio_shininess``) for several incidences (``ratio_incidence``), with the
    rule's 4.
    """
    path = check_figure_path(path)
    shininess = list(shininess)
    if not shininess:
        raise InputError(None, "shininess", "need at least one value")
    figure = new_figure(max(3.0 * len(shininess), MIN_FIGURE_WIDTH_IN), 5.8)
    grid = figure.add_gridspec(2, len(shininess))
    for column, n in enumerate(shininess):
        ax = figure.add_subplot(grid[0, column])
        n_rule = blinn_exponent_for_phong(n, "rule")
        n_fit = blinn_exponent_for_phong(n, "fit", theta_in_deg)
        angles, phong = phong_lobe(theta_in_deg, n)
        degrees = np.degrees(angles)
        ax.plot(degrees, phong, color=PHONG_COLOUR, lw=2.0, label=f"Phong n = {n:g}")
        for n_blinn, style, name in ((n_rule, "--", "4n"), (n_fit, ":", "fit")):
            _, blinn = blinn_lobe(theta_in_deg, n_blinn)
            error = lobe_mismatch(n, n_blinn, theta_in_deg)
            ax.plot(degrees, blinn, color=BLINN_COLOUR, ls=style, lw=1.6,
                    label=f"Blinn {name} = {n_blinn:.4g} (RMS {error:.2g})")
        ax.axvline(theta_in_deg, color=MIRROR_COLOUR, lw=0.8)
        ax.set_xlim(-90, 90)
        ax.set_xticks([-90, -45, 0, 45, 90])
        ax.set_xlabel("angle of V from N (°)", fontsize=8)
        ax.set_title(f"n = {n:g}, θᵢ = {theta_in_deg:g}°", fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
        ax.tick_params(labelsize=7)
    ax = figure.add_subplot(grid[1, :])
    series = [float(n) for n in ratio_shininess if n > 0]
    for theta_in in ratio_incidence:
        ratios = [blinn_exponent_for_phong(n, "fit", theta_in) / n for n in series]
        ax.plot(series, ratios, marker="o", ms=3, label=f"fit, θᵢ = {theta_in:g}°")
    ax.axhline(BLINN_PER_PHONG_RULE, color="gray", ls="--", label="rule: 4")
    ax.set_xscale("log")
    ax.set_xlabel("Phong shininess n", fontsize=8)
    ax.set_ylabel("n_Blinn / n_Phong", fontsize=8)
    ax.legend(fontsize=7)
    ax.tick_params(labelsize=7)
    figure.suptitle("Matching Blinn's exponent to Phong's: max(N·H, 0)^m ≈ max(R·V, 0)^n", fontsize=10)
    return save_figure(figure, path, dpi)


# --- highlight shapes on a plane and a sphere ----------------------------------------------

SURFACES = ("plane", "sphere")
HIGHLIGHT_IMAGE_SIZE = (180, 240)  # (H, W) pixels
HIGHLIGHT_FIELD_OF_VIEW_DEG = 40.0
DIFFUSE_CONTEXT_WEIGHT = 0.25  # how much N·L shows under the highlight, for context
HALF_MAXIMUM = 0.5

# Plane y = 0 seen at a grazing angle, the light low behind it: the mirror image of the light
# is seen about 14° above the plane (like the sun on water)
PLANE_EYE = (0.0, 1.0, 0.0)
PLANE_LOOK_AT = (0.0, 0.0, -4.0)
PLANE_LIGHT = (0.0, 2.0, -12.0)
# Unit sphere at the origin, lit from the upper left and a little behind
SPHERE_EYE = (0.0, 0.0, 4.0)
SPHERE_LOOK_AT = (0.0, 0.0, 0.0)
SPHERE_LIGHT = (-5.0, 4.0, 0.0)
SPHERE_RADIUS = 1.0


@dataclass(frozen=True)
class HighlightImages:
    """Specular terms of one surface under one point light, per pixel.

    Attributes
    ----------
    phong, blinn : (H, W) float
        ``max(R·V, 0)^n`` and ``max(N·H, 0)^m``, zero off the surface and where N·L <= 0.
    diffuse : (H, W) float
        ``max(N·L, 0)``, for context.
    mask : (H, W) bool
        Pixels that see the surface.
    n_phong, n_blinn : float
        The exponents used.
    """

    phong: np.ndarray
    blinn: np.ndarray
    diffuse: np.ndarray
    mask: np.ndarray
    n_phong: float
    n_blinn: float


def _unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def _camera_rays(eye, look_at, size: tuple[int, int], fov_deg: float) -> np.ndarray:
    """Unit ray directions (H, W, 3) of a pinhole camera, y up, row 0 at the top."""
    height, width = size
    forward = _unit(np.subtract(look_at, eye).astype(float))
    right = _unit(np.cross(forward, [0.0, 1.0, 0.0]))
    up = np.cross(right, forward)
    half_height = math.tan(math.radians(fov_deg) / 2.0)
    half_width = half_height * width / height
    x = ((np.arange(width) + 0.5) / width * 2.0 - 1.0) * half_width
    y = (1.0 - (np.arange(height) + 0.5) / height * 2.0) * half_height
    directions = forward + x[None, :, None] * right + y[:, None, None] * up
    return _unit(directions)


def highlight_images(
    shininess: float = 20.0,
    *,
    blinn_match: str | None = "rule",
    surface: str = "plane",
    size: tuple[int, int] = HIGHLIGHT_IMAGE_SIZE,
) -> HighlightImages:
    """Phong's and Blinn's highlights on a plane or a sphere, computed per pixel with NumPy.

    Each pixel's ray is intersected analytically with the surface; then N, L (to the point
    light), V (to the eye), ``R = 2 (L·N) N - L`` and ``H = (L + V) / |L + V|`` give both
    specular terms directly from the lecture's formulas.

    Parameters
    ----------
    shininess : float
        Phong's K_shi.
    blinn_match : {"rule", "fit", None}
        Blinn's exponent: ``4 n`` (default, so both highlights have about the same size),
        fitted, or the same n.
    surface : {"plane", "sphere"}
        The plane y = 0 seen at a grazing angle, or a unit sphere lit from the side.
    size : (int, int)
        Image (H, W) in pixels.
    """
    if surface not in SURFACES:
        raise InputError(None, "surface", f"surface must be one of {SURFACES}, got {surface!r}")
    n_blinn = matched_blinn_exponent(shininess, blinn_match)
    if surface == "plane":
        eye, look_at, light = PLANE_EYE, PLANE_LOOK_AT, PLANE_LIGHT
    else:
        eye, look_at, light = SPHERE_EYE, SPHERE_LOOK_AT, SPHERE_LIGHT
    eye, light = np.asarray(eye, dtype=float), np.asarray(light, dtype=float)
    rays = _camera_rays(eye, look_at, size, HIGHLIGHT_FIELD_OF_VIEW_DEG)

    # Intersect: distance t along each ray, NaN on a miss
    if surface == "plane":
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(rays[..., 1] < 0.0, -eye[1] / rays[..., 1], np.nan)
    else:
        b = rays @ eye  # |eye + t d|² = r²  ->  t² + 2 b t + c = 0
        c = eye @ eye - SPHERE_RADIUS ** 2
        discriminant = b * b - c
        with np.errstate(invalid="ignore"):
            t = np.where(discriminant >= 0.0, -b - np.sqrt(discriminant), np.nan)
    mask = np.isfinite(t) & (np.nan_to_num(t, nan=-1.0) > 0.0)
    t = np.where(mask, t, 1.0)
    position = eye + t[..., None] * rays
    if surface == "plane":
        N = np.broadcast_to([0.0, 1.0, 0.0], position.shape)
    else:
        N = _unit(position)

    # The lecture's vectors and terms
    L = _unit(light - position)
    V = -rays
    N_dot_L = np.sum(N * L, axis=-1)
    R = reflect(L, N)
    H = half_vector(L, V, N)
    R_dot_V = np.sum(R * V, axis=-1)
    N_dot_H = np.sum(N * H, axis=-1)
    lit = mask & (N_dot_L > 0.0)
    phong = np.where(lit, np.maximum(R_dot_V, 0.0) ** shininess, 0.0)
    blinn = np.where(lit, np.maximum(N_dot_H, 0.0) ** n_blinn, 0.0)
    diffuse = np.where(mask, np.maximum(N_dot_L, 0.0), 0.0)
    return HighlightImages(phong, blinn, diffuse, mask, float(shininess), n_blinn)


def highlight_shapes(
    path: str | os.PathLike,
    shininess: float = 20.0,
    *,
    blinn_match: str | None = "rule",
    surfaces: Sequence[str] = SURFACES,
    size: tuple[int, int] = HIGHLIGHT_IMAGE_SIZE,
    dpi: int = FIGURE_DPI,
) -> Path:
    """Phong's and Blinn's highlights side by side, one row per surface.

    On a plane seen at a grazing angle Phong's highlight stays round, while Blinn's is
    stretched toward the viewer (as the sun's reflection on water). A contour marks half
    the peak; the surface is shown dimly by its diffuse term.
    """
    path = check_figure_path(path)
    surfaces = list(surfaces)
    if not surfaces:
        raise InputError(None, "surfaces", "need at least one surface")
    figure = new_figure(7.2, 2.9 * len(surfaces) + 0.4)
    axes = figure.subplots(len(surfaces), 2, squeeze=False)
    for row, surface in enumerate(surfaces):
        images = highlight_images(shininess, blinn_match=blinn_match, surface=surface, size=size)
        for column, (name, term, exponent, formula) in enumerate((
            ("Phong", images.phong, images.n_phong, "max(R·V, 0)"),
            ("Blinn", images.blinn, images.n_blinn, "max(N·H, 0)"),
        )):
            ax = axes[row][column]
            shown = np.clip(DIFFUSE_CONTEXT_WEIGHT * images.diffuse + term, 0.0, 1.0)
            ax.imshow(shown, cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest")
            if term.max() > HALF_MAXIMUM:
                ax.contour(term, levels=[HALF_MAXIMUM], colors=[PHONG_COLOUR if name == "Phong" else BLINN_COLOUR],
                           linewidths=0.8)
            ax.set_title(f"{name} on a {surface}: {formula}^{exponent:.3g}", fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
    figure.suptitle("Highlight shapes: Phong vs Blinn (contour at half the peak)", fontsize=10)
    return save_figure(figure, path, dpi)
