"""Linear float images and their 8-bit encoding: the sRGB transfer function, clipping, rounding.

Images in memory are float arrays of shape (H, W, 3) (or (H, W) for one channel, (H, W, 4)
with alpha), linear values, row 0 at the top: what every integrator returns and what
:mod:`inei.io.images` reads and writes. An 8-bit file stores :func:`encode_8bit` of them,
``"clamp"`` (OpenGL's framebuffer values) or ``"srgb"`` (for display). No I/O here; the
result of :func:`inei.render`, which saves itself, is :class:`inei.result.RenderResult`.
"""
from __future__ import annotations

import numpy as np

# IEC 61966-2-1 (sRGB) transfer function
SRGB_LINEAR_THRESHOLD = 0.0031308
SRGB_ENCODED_THRESHOLD = 0.04045
SRGB_LINEAR_SLOPE = 12.92
SRGB_GAMMA = 2.4
SRGB_OFFSET = 0.055

PNG_ENCODINGS = ("clamp", "srgb")
EIGHT_BIT_MAX = 255


# --- sRGB transfer function -------------------------------------------------------------

def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear [0, 1] values to sRGB-encoded [0, 1] values (IEC 61966-2-1).

    ``12.92 x`` below 0.0031308, ``1.055 x^(1/2.4) - 0.055`` above. Input is clipped to [0, 1].
    """
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(
        x <= SRGB_LINEAR_THRESHOLD,
        SRGB_LINEAR_SLOPE * x,
        (1.0 + SRGB_OFFSET) * np.power(x, 1.0 / SRGB_GAMMA) - SRGB_OFFSET,
    )


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """sRGB-encoded [0, 1] values to linear [0, 1] values; the inverse of :func:`srgb_encode`."""
    v = np.clip(np.asarray(encoded, dtype=np.float64), 0.0, 1.0)
    return np.where(
        v <= SRGB_ENCODED_THRESHOLD,
        v / SRGB_LINEAR_SLOPE,
        np.power((v + SRGB_OFFSET) / (1.0 + SRGB_OFFSET), SRGB_GAMMA),
    )


# --- 8-bit encoding ------------------------------------------------------------------

def encode_8bit(image: np.ndarray, encoding: str = "srgb") -> np.ndarray:
    """Linear float values to uint8 as :func:`inei.io.images.write_png` stores them.

    ``"clamp"``: clip to [0, 1], then round(x 255). ``"srgb"``: clip, sRGB-encode, then round.
    Rounding is half up (0.5 -> 128). NaN becomes 0. An alpha channel (the 4th) is never
    sRGB-encoded.
    """
    if encoding not in PNG_ENCODINGS:
        raise ValueError(f"encoding must be one of {PNG_ENCODINGS}, got {encoding!r}")
    values = np.nan_to_num(np.asarray(image, dtype=np.float64), nan=0.0)
    values = np.clip(values, 0.0, 1.0)
    if encoding == "srgb":
        if values.ndim == 3 and values.shape[2] == 4:
            values = np.concatenate([srgb_encode(values[..., :3]), values[..., 3:]], axis=2)
        else:
            values = srgb_encode(values)
    return np.floor(values * EIGHT_BIT_MAX + 0.5).astype(np.uint8)


# --- exposure and tone mapping ------------------------------------------------------------
#
# For HDR results written to 8-bit files: the linear image is scaled by 2^stops, then a tone
# curve maps [0, ∞) into [0, 1] before the 8-bit encoding above. ``clamp`` keeps values as they
# are (the encoding clips them at 1), so the default changes nothing. Float files (EXR, NPY)
# always keep the linear values.

TONEMAPS = ("clamp", "reinhard", "aces")
DEFAULT_TONEMAP = "clamp"

# ACES filmic curve fitted by Narkowicz (2015), "ACES Filmic Tone Mapping Curve":
# f(x) = x (a x + b) / (x (c x + d) + e)
ACES_A, ACES_B, ACES_C, ACES_D, ACES_E = 2.51, 0.03, 2.43, 0.59, 0.14


def apply_exposure(linear: np.ndarray, stops: float = 0.0) -> np.ndarray:
    """``linear × 2^stops``: +1 stop doubles every value, −1 halves it."""
    return np.asarray(linear, dtype=np.float64) * (2.0 ** stops)


def reinhard(linear: np.ndarray) -> np.ndarray:
    """Reinhard et al. (2002), eq. 3, per channel: ``x / (1 + x)``."""
    x = np.maximum(np.asarray(linear, dtype=np.float64), 0.0)
    return x / (1.0 + x)


def aces(linear: np.ndarray) -> np.ndarray:
    """Narkowicz's fit of the ACES filmic curve, per channel, clipped to [0, 1]."""
    x = np.maximum(np.asarray(linear, dtype=np.float64), 0.0)
    return np.clip(x * (ACES_A * x + ACES_B) / (x * (ACES_C * x + ACES_D) + ACES_E), 0.0, 1.0)


TONE_CURVES = {"clamp": lambda x: np.asarray(x, dtype=np.float64), "reinhard": reinhard, "aces": aces}


def tonemap(linear: np.ndarray, operator: str = DEFAULT_TONEMAP, stops: float = 0.0) -> np.ndarray:
    """The display values of a linear image: exposure by ``stops``, then the tone curve ``operator``.

    Parameters
    ----------
    linear : (H, W, 3) float
        Linear RGB (an alpha channel, the 4th, is kept as it is).
    operator : {"clamp", "reinhard", "aces"}
        The tone curve; ``clamp`` leaves values unchanged (the 8-bit encoding clips them).
    stops : float
        Exposure in photographic stops.

    Returns
    -------
    (H, W, 3) float64
        Still linear (not sRGB-encoded): :func:`encode_8bit` encodes it.
    """
    if operator not in TONE_CURVES:
        raise ValueError(f"tonemap must be one of {TONEMAPS}, got {operator!r}")
    values = np.asarray(linear, dtype=np.float64)
    if operator == DEFAULT_TONEMAP and stops == 0.0:
        return values
    if values.ndim == 3 and values.shape[2] == 4:
        return np.concatenate([tonemap(values[..., :3], operator, stops), values[..., 3:]], axis=2)
    return TONE_CURVES[operator](apply_exposure(values, stops))


def uniform_extreme(pixels: np.ndarray, top: float) -> str | None:
    """``"all black"`` when every value is 0, ``"all clamped"`` when every value is ``top`` (or above), else None."""
    values = np.nan_to_num(np.asarray(pixels, dtype=np.float64), nan=0.0)
    if values.size == 0:
        return None
    if np.all(values <= 0.0):
        return "all black"
    if np.all(values >= top):
        return "all clamped"
    return None
