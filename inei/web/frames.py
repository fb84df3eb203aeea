"""Images as a page paints them: 8-bit RGB, term views, heat maps with their colour bar, split views.

Colours are encoded as the render's PNG would be (:func:`inei.image.encode_8bit`: ``clamp``
for the local model, ``srgb`` for the others), so the page shows the very values a
downloaded PNG holds. Factors (C_spot, d) are shown as heat maps over [0, max(1, largest
value)] with matplotlib's viridis map.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..image import EIGHT_BIT_MAX, encode_8bit

HEAT_MAP = "viridis"
HEAT_LEVELS = 256
COLOUR_BAR_STOPS = 9


@lru_cache(maxsize=1)
def heat_colours() -> np.ndarray:
    """(HEAT_LEVELS, 3) uint8: the heat map's colours, from the lowest value to the highest."""
    from matplotlib import colormaps

    return (colormaps[HEAT_MAP](np.linspace(0.0, 1.0, HEAT_LEVELS))[:, :3] * 255.0 + 0.5).astype(np.uint8)


def colour_view(image: np.ndarray, encoding: str) -> np.ndarray:
    """A linear (H, W, 3) image as the (H, W, 3) uint8 its PNG holds.

    ``clamp`` (every local-model frame) is :func:`inei.image.encode_8bit`'s floor(clip(x, 0, 1) 255 + 0.5)
    in fewer passes and no temporary arrays but one: x 255 is exact in float64 for a float32 x,
    so clipping after scaling gives the same numbers, and ``fmax`` sends NaN to 0 as it does.
    """
    if encoding != "clamp":
        return encode_8bit(image, encoding)
    scaled = np.multiply(image, float(EIGHT_BIT_MAX), dtype=np.float64)
    np.fmax(scaled, 0.0, out=scaled)
    np.fmin(scaled, float(EIGHT_BIT_MAX), out=scaled)
    scaled += 0.5
    return scaled.astype(np.uint8)     # truncation of non-negative numbers: the floor


def heat_view(values: np.ndarray) -> tuple[np.ndarray, dict]:
    """A (H, W) factor as heat-map colours, and the colour bar: ``{"low", "high", "colours"}`` (CSS hex)."""
    values = np.nan_to_num(np.asarray(values, np.float64).reshape(values.shape[:2]), nan=0.0, posinf=0.0)
    high = max(1.0, float(values.max()) if values.size else 1.0)
    levels = np.clip(values / high * (HEAT_LEVELS - 1) + 0.5, 0, HEAT_LEVELS - 1).astype(np.intp)
    table = heat_colours()
    stops = table[np.linspace(0, HEAT_LEVELS - 1, COLOUR_BAR_STOPS).astype(np.intp)]
    bar = {"low": 0.0, "high": high, "colours": ["#%02x%02x%02x" % tuple(int(c) for c in stop) for stop in stops]}
    return table[levels], bar


def split(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """The left half of ``left`` beside the right half of ``right`` (both (H, W, C))."""
    middle = left.shape[1] // 2
    return np.concatenate([left[:, :middle], right[:, middle:]], axis=1)
