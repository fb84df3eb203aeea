"""Statistics for comparing two Monte Carlo renderers, as Mitsuba's render tests do.

A renderer is run ``K`` times with independent seeds ("passes"). Each pass is an unbiased
estimate of the same image, so the passes give, per pixel, a sample mean and the variance of
that mean:

    mean_p = (1/K) Σ_k I_k,p          var_p = s²_p / K,   s²_p = Σ_k (I_k,p − mean_p)² / (K − 1)

A *region* is a ``block × block`` tile of pixels, per RGB channel. Pixels are estimated
independently of each other, so the variance of a region's mean is the sum of its pixel
variances over n² (n pixels in the region). Two renderers A and B agree on a region when

    Z = (mean_A − mean_B) / sqrt(var_A + var_B)

is not significant: with m regions tested, the two-sided p-value of each must exceed α/m
(Bonferroni). Pooling the pixel variances gives each region variance about n(K−1) degrees of
freedom, enough for the normal approximation even with few passes; region means are sums of
many samples, so the central limit theorem holds there even when single pixels have fireflies.
Alongside, the image means must agree within a relative tolerance (1% by default).

Nothing here knows about inei or Mitsuba: everything takes ``(K, H, W, C)`` arrays of passes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

SIGNIFICANCE = 0.01            # family-wise false-alarm rate of one comparison
MEAN_TOLERANCE = 0.01          # the image means must agree within 1% (relative)
DEFAULT_BLOCK = 8              # region side in pixels
FLOAT_PRECISION = 1e-5         # relative: differences this small are rounding (float32 images), not bias


@dataclass(frozen=True)
class PassStatistics:
    """Per-pixel sample mean of K independent passes and the variance of that mean.

    Attributes
    ----------
    mean : (H, W, C) float64
        The pixel means over passes.
    variance : (H, W, C) float64
        Estimated variance of ``mean`` (s² / K).
    passes : int
        K, the number of passes.
    image_mean_variance : float
        Estimated variance of the image mean, from the K image means of the passes (the
        channels of a pixel come from the same paths, so they are not independent).
    """

    mean: np.ndarray
    variance: np.ndarray
    passes: int
    image_mean_variance: float = 0.0

    @property
    def image_mean(self) -> float:
        return float(self.mean.mean())


def pass_statistics(passes) -> PassStatistics:
    """Mean and variance of the mean from ``(K, H, W, C)`` independent passes (K >= 2)."""
    passes = np.asarray(passes, dtype=np.float64)
    if passes.ndim == 3:
        passes = passes[..., None]
    if passes.ndim != 4 or passes.shape[0] < 2:
        raise ValueError(f"need (K >= 2, H, W, C) passes, got shape {passes.shape}")
    if not np.all(np.isfinite(passes)):
        raise ValueError("passes contain NaN or infinite values")
    count = passes.shape[0]
    image_means = passes.mean(axis=(1, 2, 3))
    return PassStatistics(mean=passes.mean(axis=0), variance=passes.var(axis=0, ddof=1) / count, passes=count,
                          image_mean_variance=float(image_means.var(ddof=1) / count))


def merge(a: PassStatistics, b: PassStatistics) -> PassStatistics:
    """The statistics of the union of two sets of passes with the same samples per pass."""
    count = a.passes + b.passes

    def pooled(mean_a, variance_a, mean_b, variance_b):
        mean = (a.passes * mean_a + b.passes * mean_b) / count
        # back to sums of squared deviations, then to the variance of the combined mean
        squares = (variance_a * a.passes * (a.passes - 1) + variance_b * b.passes * (b.passes - 1)
                   + a.passes * (mean_a - mean) ** 2 + b.passes * (mean_b - mean) ** 2)
        return mean, squares / (count - 1) / count

    mean, variance = pooled(a.mean, a.variance, b.mean, b.variance)
    _, image_mean_variance = pooled(a.image_mean, a.image_mean_variance, b.image_mean, b.image_mean_variance)
    return PassStatistics(mean=mean, variance=variance, passes=count, image_mean_variance=float(image_mean_variance))


def region_statistics(stats: PassStatistics, block: int = DEFAULT_BLOCK) -> tuple[np.ndarray, np.ndarray]:
    """Means ``(R_y, R_x, C)`` of ``block × block`` tiles and the variances of those means.

    Edge pixels that do not fill a whole tile are left out.
    """
    height, width, channels = stats.mean.shape
    rows, cols = height // block, width // block
    if rows == 0 or cols == 0:
        raise ValueError(f"block {block} is larger than the image {width}x{height}")

    def tiles(image):
        cropped = image[: rows * block, : cols * block]
        return cropped.reshape(rows, block, cols, block, channels)

    n = block * block
    means = tiles(stats.mean).sum(axis=(1, 3)) / n
    variances = tiles(stats.variance).sum(axis=(1, 3)) / n**2
    return means, variances


@dataclass(frozen=True)
class Comparison:
    """Outcome of :func:`compare`; ``passed`` is the verdict, ``report()`` explains it."""

    z: np.ndarray                  # (R_y, R_x, C) Z statistics of the regions
    p_values: np.ndarray           # (R_y, R_x, C) two-sided p-values
    threshold: float               # α / m
    mean_a: float
    mean_b: float
    mean_tolerance: float
    detectable: float              # median relative bias a region test would detect (at |Z| = z_crit)
    mean_z: float = 0.0            # Z of the image-mean difference (reported, not tested)

    @property
    def regions_passed(self) -> bool:
        return bool(np.all(self.p_values > self.threshold))

    @property
    def relative_mean_difference(self) -> float:
        return (self.mean_a - self.mean_b) / self.mean_b if self.mean_b != 0 else math.inf

    @property
    def mean_passed(self) -> bool:
        return abs(self.relative_mean_difference) <= self.mean_tolerance

    @property
    def passed(self) -> bool:
        return self.regions_passed and self.mean_passed

    def failing_regions(self) -> np.ndarray:
        """(n, 3) indices (row, column, channel) of the regions that failed, worst first."""
        failing = np.argwhere(self.p_values <= self.threshold)
        order = np.argsort(-np.abs(self.z[tuple(failing.T)]))
        return failing[order]

    def report(self, names=("A", "B")) -> str:
        a, b = names
        lines = [f"image mean {a} {self.mean_a:.6g} vs {b} {self.mean_b:.6g}: "
                 f"{100 * self.relative_mean_difference:+.3f}% (tolerance ±{100 * self.mean_tolerance:g}%; "
                 f"Z = {self.mean_z:+.2f})",
                 f"{self.z.size} region tests, Bonferroni p > {self.threshold:.3g}; "
                 f"max |Z| = {np.abs(self.z).max():.2f}; "
                 f"median detectable relative bias per region {100 * self.detectable:.2f}%"]
        failing = self.failing_regions()
        if len(failing):
            lines.append(f"{len(failing)} region(s) differ (row, col, channel: Z):")
            lines.extend(f"  {r}, {c}, {'RGB'[k] if self.z.shape[2] == 3 else k}: Z = {self.z[r, c, k]:+.2f}"
                         for r, c, k in failing[:10])
        return "\n".join(lines)


_erfc = np.vectorize(math.erfc, otypes=[float])


def two_sided_p(z: np.ndarray) -> np.ndarray:
    """Two-sided normal p-values of Z statistics, erfc(|Z| / √2)."""
    return _erfc(np.abs(np.asarray(z, dtype=float)) / math.sqrt(2.0))


def compare(a: PassStatistics, b: PassStatistics, *, block: int = DEFAULT_BLOCK,
            significance: float = SIGNIFICANCE, mean_tolerance: float = MEAN_TOLERANCE,
            precision: float = FLOAT_PRECISION) -> Comparison:
    """Two-sample Z-tests of every region of ``a`` against ``b``, and their image means.

    Regions without noise (a constant sky seen directly) would make any rounding difference
    infinitely significant, so ``(precision × region mean)²`` is added to each variance.
    """
    if a.mean.shape != b.mean.shape:
        raise ValueError(f"image shapes differ: {a.mean.shape} vs {b.mean.shape}")
    mean_a, var_a = region_statistics(a, block)
    mean_b, var_b = region_statistics(b, block)
    variance = var_a + var_b + (precision * np.maximum(np.abs(mean_a), np.abs(mean_b))) ** 2
    difference = mean_a - mean_b
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(variance > 0, difference / np.sqrt(variance), np.where(difference == 0, 0.0, np.inf))
    threshold = significance / z.size
    z_critical = NormalDist().inv_cdf(1.0 - threshold / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        detectable = z_critical * np.sqrt(variance) / np.abs(mean_b)
    detectable = float(np.median(detectable[np.isfinite(detectable)])) if np.isfinite(detectable).any() else math.inf
    mean_variance = a.image_mean_variance + b.image_mean_variance
    mean_z = (a.image_mean - b.image_mean) / math.sqrt(mean_variance) if mean_variance > 0 else 0.0
    return Comparison(z=z, p_values=two_sided_p(z), threshold=threshold, mean_a=a.image_mean,
                      mean_b=b.image_mean, mean_tolerance=mean_tolerance, detectable=detectable, mean_z=mean_z)
