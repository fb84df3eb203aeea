"""Adaptive sampling: a render's sample budget shared out by each pixel's noise.

With ``sampling = "adaptive"`` a progressive render of ``spp`` samples per pixel spends the
same total, spp · W · H samples, unevenly. A pilot pass gives every pixel the first
:func:`pilot_samples` samples and measures the spread of a sample there,

    σ² = Σ_c Var[L_c],    estimated as  (Σ |L|² − |Σ L|² / n) / (n − 1),

and the cost of a sample there, c = the ray queries it made (its path's segments and shadow
rays). The rest of the budget goes to the pixels in proportion to σ / √c
(:func:`sample_allocation`). That minimises time × error, the time to a given error: the
image's mean squared error is Σ σ_i² / n_i and its time Σ c_i n_i, and by Cauchy–Schwarz
their product is least for n_i ∝ σ_i / √c_i. Noisy pixels (soft shadows, caustics, glossy
reflections) get many samples, and pixels whose estimate has no noise (the sky seen
directly, an unshadowed diffuse surface under a uniform sky) keep the pilot's.

Two guards keep the estimate of σ from starving a pixel: σ is blended with the mean σ of
its 3 × 3 neighbourhood (a pilot that missed a rare path in one pixel seldom misses it in
all nine), and no pixel gets more than :data:`MAX_SHARE` times the mean count.

Every pixel's samples are the first n_i of its own sequence, so the image is still a
function of the scene, the seed and ``spp`` alone: the allocation is computed from the
pilot's sums, which do not depend on threads or tiles.
"""
from __future__ import annotations

import numpy as np

MIN_PILOT = 4        # samples of the pilot pass, at least (and at most the whole budget)
PILOT_SHARE = 4      # the pilot takes about 1/PILOT_SHARE of the budget, a power of two of samples
MAX_SHARE = 16       # no pixel takes more than this many times spp
NEIGHBOURHOOD = 0.5  # weight of the 3 × 3 neighbourhood's mean σ in a pixel's σ


def pilot_samples(spp: int) -> int:
    """Samples per pixel of the pilot pass: the largest power of two ≤ spp / 4, at least 4 (≤ spp)."""
    pilot = MIN_PILOT
    while pilot * 2 * PILOT_SHARE <= spp:
        pilot *= 2
    return min(pilot, spp)


def sample_spread(sums: np.ndarray, squares: np.ndarray, count: int) -> np.ndarray:
    """σ per pixel, (H, W): the standard deviation of one sample, from ``count`` samples' sums.

    ``sums`` is (H, W, 3), Σ L; ``squares`` (H, W), Σ |L|².
    """
    if count < 2:
        return np.zeros(squares.shape)
    variance = (squares - np.sum(sums * sums, axis=2) / count) / (count - 1)
    return np.sqrt(np.maximum(variance, 0.0))


def _neighbourhood_mean(values: np.ndarray) -> np.ndarray:
    """The mean over each pixel's 3 × 3 neighbourhood (edges repeated)."""
    padded = np.pad(values, 1, mode="edge")
    height, width = values.shape
    return sum(padded[dy:dy + height, dx:dx + width] for dy in range(3) for dx in range(3)) / 9.0


def sample_allocation(sigma: np.ndarray, cost: np.ndarray, pilot: int, spp: int) -> np.ndarray:
    """(H, W) int64: the samples each pixel takes after the pilot's ``pilot``.

    ``sigma`` is each pixel's σ and ``cost`` its ray queries per sample. The counts add up
    to (spp − pilot) · H · W exactly, in proportion to the smoothed σ / √cost, none above
    MAX_SHARE · spp − pilot; the remainder of rounding goes to the largest fractions (ties to
    the first pixel in row-major order).
    """
    pixels = sigma.size
    budget = (spp - pilot) * pixels
    if budget <= 0:
        return np.zeros(sigma.shape, np.int64)
    smoothed = (1.0 - NEIGHBOURHOOD) * sigma + NEIGHBOURHOOD * _neighbourhood_mean(sigma)
    weight = (smoothed / np.sqrt(np.maximum(cost, 1.0))).reshape(-1)
    cap = MAX_SHARE * spp - pilot
    if not np.isfinite(weight).all() or weight.sum() <= 0.0:
        weight = np.ones(pixels)
    # Water-filling: pixels whose share would pass the cap take the cap, the others share the rest
    share = np.zeros(pixels)
    capped = np.zeros(pixels, bool)
    for _ in range(64):
        left = budget - cap * capped.sum()
        free = np.where(capped, 0.0, weight)
        free = free if free.sum() > 0.0 else (~capped).astype(np.float64)   # no weight left: evenly
        share = np.where(capped, cap, left * free / free.sum())
        over = share > cap
        if not over.any():
            break
        capped |= over
    extra = np.floor(share).astype(np.int64)
    remainder = int(budget - extra.sum())
    if remainder > 0:
        fraction = np.where(extra < cap, share - extra, -1.0)
        order = np.argsort(-fraction, kind="stable")
        extra[order[:remainder]] += 1
    return extra.reshape(sigma.shape)
