"""Denoised previews: Intel Open Image Denoise on a rendered image, guided by its term buffers.

A path-traced image at a few samples per pixel is noisy; a learned denoiser turns it into a
preview that reads as converged, as Blender's and Mitsuba's users see while they work.
:func:`denoise` runs OIDN's ``RT`` filter (through the ``pyoidn`` binding, an optional
dependency: ``pip install inei[denoise]``) on the linear HDR image, with the first-hit
``albedo`` and ``normal`` buffers the path tracer writes as guides (Mitsuba's and Blender's
choice of auxiliary images). Both guides are themselves Monte Carlo means, so they are
passed as noisy (``cleanAux`` off).

A denoised image is biased (its error is no longer zero-mean noise), so it is a preview:
equal-error comparisons and statistical tests use the raw image, which
:func:`inei.render` keeps beside it (``result.aovs["raw"]``).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

RAW = "raw"                      # the term-buffer name of the image before denoising
GUIDES = ("albedo", "normal")    # the term buffers OIDN uses, in its order
EMISSION = "emission"            # emitters seen directly: kept as rendered


class DenoiserUnavailable(RuntimeError):
    """Open Image Denoise's binding (``pyoidn``) is not installed."""


def available() -> bool:
    """Whether :func:`denoise` can run (the ``pyoidn`` package imports)."""
    try:
        import pyoidn  # noqa: F401
    except (ImportError, OSError):
        return False
    return True


def _rgb32(buffer: np.ndarray, shape: tuple) -> np.ndarray:
    """A finite, contiguous float32 (H, W, 3) copy of ``buffer`` (what OIDN reads)."""
    buffer = np.asarray(buffer, dtype=np.float32)
    if buffer.shape != shape:
        raise ValueError(f"a guide of shape {buffer.shape} does not match the image's {shape}")
    return np.ascontiguousarray(np.nan_to_num(buffer, nan=0.0, posinf=0.0, neginf=0.0))


def denoise(image: np.ndarray, albedo: Optional[np.ndarray] = None,
            normal: Optional[np.ndarray] = None) -> np.ndarray:
    """The image denoised by Open Image Denoise.

    Parameters
    ----------
    image : (H, W, 3) float
        Linear RGB radiance (HDR: any non-negative values).
    albedo : (H, W, 3) float, optional
        Reflectance at the first hit, in [0, 1].
    normal : (H, W, 3) float, optional
        Shading normal at the first hit, components in [−1, 1]; only used with ``albedo``
        (OIDN's rule).

    Returns
    -------
    (H, W, 3) float32
        The denoised image; the inputs are left as they were.

    Raises
    ------
    DenoiserUnavailable
        When ``pyoidn`` is not installed.
    """
    try:
        import pyoidn
    except (ImportError, OSError) as error:
        raise DenoiserUnavailable("denoising needs Open Image Denoise: pip install pyoidn "
                                  f"(or inei[denoise]); {error}") from None
    color = np.asarray(image)
    if color.ndim != 3 or color.shape[2] != 3:
        raise ValueError(f"the image must be (H, W, 3), got {color.shape}")
    shape = color.shape
    color = np.maximum(_rgb32(color, shape), 0.0)
    albedo = None if albedo is None else np.clip(_rgb32(albedo, shape), 0.0, 1.0)
    normal = None if normal is None or albedo is None else np.clip(_rgb32(normal, shape), -1.0, 1.0)
    return np.asarray(pyoidn.denoise(color, albedo=albedo, normal=normal, hdr=True), dtype=np.float32)


def denoise_terms(image: np.ndarray, aovs: dict) -> np.ndarray:
    """The image denoised with whichever of the :data:`GUIDES` the term buffers ``aovs`` hold.

    Emitters seen directly (the ``emission`` buffer, when there is one) are left as rendered
    and only the scattered light, image − emission, is denoised: OIDN blurs the edge of a
    light source 30 times brighter than its surroundings (on the Cornell box at 16 spp that
    tripled the error), while the edge's only noise is its pixel coverage.
    """
    emission = aovs.get(EMISSION)
    if emission is None:
        return denoise(image, *(aovs.get(name) for name in GUIDES))
    emission = np.asarray(emission, np.float32)
    scattered = np.asarray(image, np.float32) - emission
    return denoise(scattered, *(aovs.get(name) for name in GUIDES)) + emission
