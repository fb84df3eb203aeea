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
