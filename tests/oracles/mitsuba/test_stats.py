"""The statistics helpers on synthetic data whose truth is known."""
import numpy as np
import pytest

from tests.oracles.mitsuba.stats import SIGNIFICANCE, compare, merge, pass_statistics, region_statistics

PASSES = 16
SPP = 256  # samples behind each synthetic pass value


def radiance_field(height=64, width=64):
    """A smooth positive 'true image' (H, W, 3) with a dark corner and a bright spot."""
    y, x = np.mgrid[0:height, 0:width] / max(height, width)
    base = 0.2 + 0.8 * np.exp(-((x - 0.6) ** 2 + (y - 0.4) ** 2) / 0.05)
    return np.stack([base, 0.5 * base + 0.1 * x, 0.3 + 0.0 * base], axis=-1)


def render_passes(truth, rng, passes=PASSES, spp=SPP):
    """K passes, each the mean of ``spp`` exponential samples (heavy-ish tailed, like paths)."""
    return rng.gamma(shape=spp, scale=truth / spp, size=(passes,) + truth.shape)


def test_pass_statistics_are_mean_and_variance_of_the_mean():
    passes = np.arange(24, dtype=float).reshape(4, 2, 1, 3)
    stats = pass_statistics(passes)
    assert np.allclose(stats.mean, passes.mean(axis=0))
    assert np.allclose(stats.variance, passes.var(axis=0, ddof=1) / 4)


def test_region_variance_is_pixel_variance_over_n_squared():
    rng = np.random.default_rng(1)
    stats = pass_statistics(rng.random((3, 4, 4, 1)))
    means, variances = region_statistics(stats, block=2)
    assert means.shape == (2, 2, 1)
    assert np.isclose(means[1, 0, 0], stats.mean[2:4, 0:2, 0].mean())
    assert np.isclose(variances[1, 0, 0], stats.variance[2:4, 0:2, 0].sum() / 16)


def test_merge_equals_statistics_of_all_passes():
    rng = np.random.default_rng(2)
    passes = rng.random((7, 3, 5, 3))
    merged = merge(pass_statistics(passes[:3]), pass_statistics(passes[3:]))
    whole = pass_statistics(passes)
    assert np.allclose(merged.mean, whole.mean) and np.allclose(merged.variance, whole.variance)
    assert np.isclose(merged.image_mean_variance, whole.image_mean_variance)


def test_true_null_passes():
    rng = np.random.default_rng(3)
    truth = radiance_field()
    result = compare(pass_statistics(render_passes(truth, rng)), pass_statistics(render_passes(truth, rng)))
    assert result.passed, result.report()


def test_false_alarm_rate_and_z_calibration_under_the_null():
    """Over many null comparisons, rejections happen at about the nominal rate and Z ~ N(0, 1)."""
    rng = np.random.default_rng(4)
    truth = radiance_field(16, 16)
    trials, rejections, zs = 400, 0, []
    for _ in range(trials):
        result = compare(pass_statistics(render_passes(truth, rng, passes=8, spp=4)),
                         pass_statistics(render_passes(truth, rng, passes=8, spp=4)), block=4)
        rejections += not result.regions_passed
        zs.append(result.z.ravel())
    zs = np.concatenate(zs)
    assert rejections <= 4 * SIGNIFICANCE * trials  # nominal 1%: 4 expected, fail only far above
    assert abs(zs.mean()) < 0.02 and 0.95 < zs.std() < 1.05


def test_image_mean_variance_counts_correlated_channels():
    """R, G and B of a pixel come from one path: the image mean's variance must see that."""
    rng = np.random.default_rng(7)
    grey = rng.gamma(4.0, 0.25, size=(64, 16, 16, 1))
    stats = pass_statistics(np.repeat(grey, 3, axis=-1))
    assert stats.image_mean_variance == pytest.approx(grey.mean(axis=(1, 2, 3)).var(ddof=1) / 64, rel=1e-9)
    as_if_independent = stats.variance.sum() / stats.variance.size**2
    assert stats.image_mean_variance == pytest.approx(3 * as_if_independent, rel=0.4)


def test_global_bias_of_three_percent_fails():
    rng = np.random.default_rng(5)
    truth = radiance_field()
    result = compare(pass_statistics(render_passes(1.03 * truth, rng)), pass_statistics(render_passes(truth, rng)))
    assert not result.mean_passed
    assert not result.regions_passed
    assert result.relative_mean_difference == pytest.approx(0.03, abs=0.002)


def test_local_bias_of_three_percent_fails_the_region_test_only():
    """A 3% error in one 8×8 tile hardly moves the image mean, but the region test sees it."""
    rng = np.random.default_rng(6)
    truth = radiance_field()
    biased = truth.copy()
    biased[16:24, 40:48] *= 1.03
    result = compare(pass_statistics(render_passes(biased, rng)), pass_statistics(render_passes(truth, rng)))
    assert result.mean_passed
    assert not result.regions_passed
    rows_cols = {(int(r), int(c)) for r, c, _ in result.failing_regions()}
    assert rows_cols == {(2, 5)}
    assert "region(s) differ" in result.report(("inei", "mitsuba"))


def test_zero_variance_regions():
    """Black in both agrees; black against something does not; float32 rounding is no bias."""
    black = np.zeros((4, 8, 8, 3))
    assert compare(pass_statistics(black), pass_statistics(black)).regions_passed
    lit = black + 0.9
    assert not compare(pass_statistics(black), pass_statistics(lit)).regions_passed
    rounded = lit.astype(np.float32).astype(np.float64)
    assert compare(pass_statistics(rounded), pass_statistics(lit)).regions_passed
    assert not compare(pass_statistics(lit * 1.0001), pass_statistics(lit)).regions_passed
