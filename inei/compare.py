"""Comparing two images: RMSE, PSNR and a side-by-side figure with a difference heat map.

Images are linear float arrays (H, W, 3) (or (H, W)). The three comparisons the lecture
calls for (Phong against Blinn, the lecture's convention against OpenGL's, the local model
against the path tracer) are two scene files rendered with different overrides, or two
image files, passed to :func:`compare_paths`.

Metrics, over all pixels and channels of images ``a`` and ``b``:

- ``RMSE = sqrt(mean((a - b)²))``
- ``PSNR = 20 log10(peak / RMSE)`` dB, infinite for identical images
- ``max_abs = max |a - b|``

NaN or infinite pixel values propagate into the metrics.
"""
from __future__ import annotations

import math
import os
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import InputError
from .image import encode_8bit

DIFFERENCE_MODES = ("rms", "luminance")
REC709_LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # Y of linear Rec. 709 / sRGB primaries
DEFAULT_COLORMAP = "inferno"
DISPLAY_ENCODINGS = ("srgb", "clamp")
SCENE_SUFFIXES = (".toml",)
COMPARE_FIGURE_DPI = 120
PANEL_WIDTH_IN = 4.0
TITLE_FONT_SIZE = 10          # points
SUPTITLE_FONT_SIZE = 11
POINTS_PER_INCH = 72.0
CHARACTER_WIDTH_EM = 0.62     # a wide average character of the sans-serif font, in ems


@dataclass(frozen=True)
class Comparison:
    """The result of comparing two images.

    Attributes
    ----------
    rmse : float
        Root mean square difference over all pixels and channels.
    psnr : float
        Peak signal-to-noise ratio in dB (``inf`` for identical images).
    max_abs : float
        Largest absolute difference of any channel of any pixel.
    out_path : Path or None
        The figure written, if any.
    """

    rmse: float
    psnr: float
    max_abs: float
    out_path: Path | None


def _shape_text(shape: Sequence[int]) -> str:
    return "x".join(str(s) for s in shape[:2]) + ("" if len(shape) < 3 else f"x{shape[2]}")


def check_same_shape(a: np.ndarray, b: np.ndarray, file_a=None, file_b=None) -> None:
    """Raise :class:`InputError` (naming ``file_b``) unless ``a`` and ``b`` have one shape."""
    if a.shape != b.shape:
        origin = f" of {file_a}" if file_a is not None else " of the first image"
        raise InputError(file_b, "image", f"shape {_shape_text(b.shape)} differs from {_shape_text(a.shape)}{origin}")


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    """Root mean square difference ``sqrt(mean((a - b)²))`` of two same-shape images."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    check_same_shape(a, b)
    return float(np.sqrt(np.mean((a - b) ** 2)))


def psnr(a: np.ndarray, b: np.ndarray, peak: float = 1.0) -> float:
    """Peak signal-to-noise ratio ``20 log10(peak / RMSE)`` in dB; ``inf`` when a equals b."""
    if not peak > 0.0:
        raise InputError(None, "peak", f"PSNR peak must be > 0, got {peak}")
    error = rmse(a, b)
    if error == 0.0:
        return math.inf
    return 20.0 * math.log10(peak / error)


def difference_map(a: np.ndarray, b: np.ndarray, mode: str = "rms") -> np.ndarray:
    """Per-pixel difference (H, W) of two images.

    ``"rms"``: ``sqrt(mean over channels of (a - b)²)``; ``"luminance"``: ``|Y(a) - Y(b)|``
    with Rec. 709 weights. One-channel (H, W) images give ``|a - b|`` either way.
    """
    if mode not in DIFFERENCE_MODES:
        raise InputError(None, "difference", f"difference must be one of {DIFFERENCE_MODES}, got {mode!r}")
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    check_same_shape(a, b)
    if a.ndim == 2:
        return np.abs(a - b)
    if mode == "rms":
        return np.sqrt(np.mean((a - b) ** 2, axis=-1))
    return np.abs((a - b)[..., :3] @ REC709_LUMINANCE)


def _check_image_array(image, name: str) -> np.ndarray:
    array = np.asarray(image, dtype=np.float64)
    if not (array.ndim == 2 or (array.ndim == 3 and array.shape[2] == 3)) or 0 in array.shape:
        raise InputError(name, "image", f"expected an (H, W, 3) or (H, W) image, got shape {array.shape}")
    return array


def compare_images(
    a: np.ndarray,
    b: np.ndarray,
    *,
    labels: tuple[str, str] = ("A", "B"),
    out_path: str | os.PathLike | None,
    difference: str = "rms",
    peak: float = 1.0,
    display: str = "srgb",
    colormap: str = DEFAULT_COLORMAP,
    vmax: float | None = None,
) -> Comparison:
    """Compare two linear images and write ``A | B | difference`` as one figure.

    Parameters
    ----------
    a, b : (H, W, 3) or (H, W) float
        Linear images of one shape.
    labels : (str, str)
        Names shown over the two images.
    out_path : str or PathLike or None
        PNG (or SVG) to write, atomically; None computes the metrics only.
    difference : {"rms", "luminance"}
        The heat map's per-pixel difference (:func:`difference_map`).
    peak : float
        PSNR peak value.
    display : {"srgb", "clamp"}
        How the two images are shown (the metrics always use the linear values).
    colormap : str
        Matplotlib colour map of the heat map.
    vmax : float or None
        Top of the colour bar; by default the largest difference (1 if there is none).

    Returns
    -------
    Comparison
    """
    a = _check_image_array(a, labels[0])
    b = _check_image_array(b, labels[1])
    check_same_shape(a, b, labels[0], labels[1])
    if display not in DISPLAY_ENCODINGS:
        raise InputError(None, "display", f"display must be one of {DISPLAY_ENCODINGS}, got {display!r}")
    error, ratio = rmse(a, b), psnr(a, b, peak)
    max_abs = float(np.max(np.abs(a - b)))
    heat = difference_map(a, b, difference)
    if out_path is None:
        return Comparison(error, ratio, max_abs, None)

    from .figures.output import save_figure

    figure = comparison_figure(a, b, heat, labels=labels, difference=difference, display=display,
                               colormap=colormap, vmax=vmax, metrics=(error, ratio, max_abs))
    written = save_figure(figure, out_path, COMPARE_FIGURE_DPI)
    return Comparison(error, ratio, max_abs, written)


def wrap_title(text: str, width_in: float, font_size: float = TITLE_FONT_SIZE) -> str:
    """``text`` broken into lines no wider than ``width_in`` inches (long names broken too)."""
    characters = max(8, int(width_in * POINTS_PER_INCH / (CHARACTER_WIDTH_EM * font_size)))
    return "\n".join(textwrap.wrap(text, characters, break_long_words=True, break_on_hyphens=False)) or text


def comparison_figure(a: np.ndarray, b: np.ndarray, heat: np.ndarray, *, labels: tuple[str, str],
                      difference: str, display: str, colormap: str, vmax: float | None,
                      metrics: tuple[float, float, float]):
    """The ``A | B | difference`` figure: each panel titled (wrapped to its width), the metrics above.

    The panels are named A and B in their titles (``A: label``), so the heat map's title
    ``|A − B|`` stays short whatever the labels are, and no title reaches a neighbour.
    """
    from .figures.output import new_figure

    height, width = a.shape[:2]
    panel_height = PANEL_WIDTH_IN * height / width
    figure = new_figure(3 * PANEL_WIDTH_IN + 0.8, panel_height + 1.2)
    axes = figure.subplots(1, 3)
    for ax, image, letter, label in zip(axes[:2], (a, b), "AB", labels):
        shown = encode_8bit(image, display)
        ax.imshow(shown, cmap="gray" if shown.ndim == 2 else None, vmin=0, vmax=255, interpolation="nearest")
        ax.set_title(wrap_title(f"{letter}: {label}", PANEL_WIDTH_IN), fontsize=TITLE_FONT_SIZE)
    top = vmax if vmax is not None else (float(heat.max()) if heat.max() > 0.0 else 1.0)
    shown_heat = axes[2].imshow(heat, cmap=colormap, vmin=0.0, vmax=top, interpolation="nearest")
    axes[2].set_title(f"|A − B| ({difference})", fontsize=TITLE_FONT_SIZE)
    figure.colorbar(shown_heat, ax=axes[2], shrink=0.9)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    error, ratio, max_abs = metrics
    psnr_text = "∞" if math.isinf(ratio) else f"{ratio:.2f}"
    figure.suptitle(f"RMSE {error:.4g}    PSNR {psnr_text} dB    max |A − B| {max_abs:.4g}",
                    fontsize=SUPTITLE_FONT_SIZE)
    return figure


def _override_text(overrides: Mapping[str, Any]) -> str:
    return ", ".join(f"{name}={value}" for name, value in sorted(overrides.items()))


def panel_labels(a: Path, b: Path, overrides_a: Mapping[str, Any], overrides_b: Mapping[str, Any]) -> tuple[str, str]:
    """Each side's file name (with as much of its folder as tells the two apart) and its overrides that differ.

    ``phong_vs_blinn.toml (specular=phong)`` against ``phong_vs_blinn.toml (specular=blinn)``;
    overrides both sides share are left out (they are the same on both panels).
    """
    names = [a.name, b.name]
    if a.name == b.name and a != b:
        parts_a, parts_b = a.parts, b.parts
        for depth in range(2, max(len(parts_a), len(parts_b)) + 1):
            names = [Path(*parts_a[-depth:]).as_posix(), Path(*parts_b[-depth:]).as_posix()]
            if names[0] != names[1]:
                break
    differing = {name for name in set(overrides_a) | set(overrides_b)
                 if overrides_a.get(name) != overrides_b.get(name)}
    labels = []
    for name, own in zip(names, (overrides_a, overrides_b)):
        shown = {key: value for key, value in own.items() if key in differing}
        labels.append(f"{name} ({_override_text(shown)})" if shown else name)
    return labels[0], labels[1]


def _rendered_image(result: Any, path: Path) -> np.ndarray:
    """The linear (H, W, 3) image of a render: a :class:`inei.result.RenderResult` or an array."""
    if isinstance(result, np.ndarray):
        return result
    for attribute in ("image", "rgb"):
        value = getattr(result, attribute, None)
        if value is not None:
            return np.asarray(value)
    raise InputError(path, "render", f"render() returned {type(result).__name__}, not an image")


def load_for_comparison(path: str | os.PathLike, overrides: Mapping[str, Any] | None = None, *,
                        srgb: bool = False) -> np.ndarray:
    """An image file read as linear float, or a scene file (``.toml``) rendered with ``overrides``."""
    path = Path(path)
    if path.suffix.lower() in SCENE_SUFFIXES:
        from . import api  # the renderer is imported only when a scene is compared

        return _rendered_image(api.render(api.load_scene(path), **dict(overrides or {})), path)
    if overrides:
        raise InputError(path, "overrides", "render overrides apply to scene files only")
    from .io.images import read_image

    return read_image(path, srgb=srgb)


def _given(overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """The overrides that are set (``None`` means "the scene's own value")."""
    return {name: value for name, value in dict(overrides or {}).items() if value is not None}


def compare_paths(
    a: str | os.PathLike,
    b: str | os.PathLike,
    out: str | os.PathLike | None,
    overrides: Mapping[str, Any] | None = None,
    *,
    overrides_a: Mapping[str, Any] | None = None,
    overrides_b: Mapping[str, Any] | None = None,
    labels: tuple[str, str] | None = None,
    srgb: bool = False,
    **options: Any,
) -> Comparison:
    """Compare two scene files or images, dispatching on the suffix.

    Parameters
    ----------
    a, b : str or PathLike
        Image files (``.png``, ``.exr``, ``.npy``, ...) or scene files (``.toml``), which
        are rendered with ``inei.api.render(inei.api.load_scene(path), **overrides)``.
    out : str or PathLike or None
        Figure to write (see :func:`compare_images`).
    overrides : mapping, optional
        Render settings for both scenes; ``None`` values are left out. Image files take
        no overrides.
    overrides_a, overrides_b : mapping, optional
        Settings for one side only, on top of ``overrides``. One scene twice: Phong
        against Blinn is ``overrides_a={"specular": "phong"}, overrides_b={"specular":
        "blinn"}``; lecture against OpenGL ``{"convention": "lecture"}`` / ``{"convention":
        "opengl"}``; local model against path tracer ``{"integrator": "local"}`` /
        ``{"integrator": "path", "spp": 256}``.
    labels : (str, str), optional
        Defaults to :func:`panel_labels`: the file names and the overrides that differ.
    srgb : bool
        sRGB-decode PNG/JPEG files when reading them (:func:`inei.io.images.read_image`).
    **options
        Passed to :func:`compare_images` (``difference``, ``peak``, ``display``, ...).
    """
    a, b = Path(a), Path(b)
    shared = _given(overrides)
    settings = []
    for path, own in ((a, _given(overrides_a)), (b, _given(overrides_b))):
        settings.append({**shared, **own} if path.suffix.lower() in SCENE_SUFFIXES else own)
    if labels is None:
        labels = panel_labels(a, b, *settings)
    sides = [load_for_comparison(path, given, srgb=srgb) for path, given in zip((a, b), settings)]
    image_a, image_b = (np.asarray(side, dtype=np.float64) for side in sides)
    check_same_shape(image_a, image_b, a, b)
    return compare_images(image_a, image_b, labels=labels, out_path=out, **options)
