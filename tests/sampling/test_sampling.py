"""Closed-form checks of the warps' building blocks in :mod:`inei.sampling`."""
from __future__ import annotations

import math

import numpy as np
import pytest

from inei.sampling import (SOBOL_DIMENSION_1, SOBOL_DIMENSION_1_BYTES, bilinear_pdf, laine_karras, reverse_bits32,
                           sample_linear, sincos_quarter_turn, sobol_owen_1d, sobol_owen_2d, square_to_bilinear,
                           square_to_uniform_disk_concentric)


def test_sincos_quarter_turn_matches_libm():
    for x in np.linspace(-math.pi / 4, math.pi / 4, 2001):
        cos, sin = sincos_quarter_turn(float(x))
        assert abs(cos - math.cos(x)) < 1e-12
        assert abs(sin - math.sin(x)) < 1e-12


def test_concentric_map_is_shirley_chiu():
    """The map without libm equals Shirley and Chiu's formula r (cos φ, sin φ) on a grid."""
    for u1 in np.linspace(0.0, 1.0, 41):
        for u2 in np.linspace(0.0, 1.0, 41):
            a, b = 2 * u1 - 1, 2 * u2 - 1
            if a == 0 and b == 0:
                expected = (0.0, 0.0)
            elif a * a > b * b:
                expected = (a * math.cos(math.pi / 4 * b / a), a * math.sin(math.pi / 4 * b / a))
            else:
                phi = math.pi / 2 - math.pi / 4 * a / b
                expected = (b * math.cos(phi), b * math.sin(phi))
            got = square_to_uniform_disk_concentric(float(u1), float(u2))
            assert np.allclose(got, expected, atol=1e-12), (u1, u2)


# --- Owen-scrambled Sobol' points --------------------------------------------------------------

def _direction_number_xor(index: int) -> int:
    """Sobol' dimension 1 of ``index`` the readable way: XOR of the direction numbers of its set bits."""
    acc = 0
    for bit in range(32):
        if index >> bit & 1:
            acc ^= int(SOBOL_DIMENSION_1[bit])
    return acc


def test_dimension_1_byte_tables_match_direction_numbers():
    rng = np.random.default_rng(3)
    for index in [0, 1, 2, 3, 255, 256, 0xFFFFFFFF] + [int(v) for v in rng.integers(0, 2**32, 200)]:
        by_bytes = 0
        for byte in range(4):
            by_bytes ^= int(SOBOL_DIMENSION_1_BYTES[byte, index >> (8 * byte) & 0xFF])
        assert by_bytes == _direction_number_xor(index)


def test_reverse_bits32():
    rng = np.random.default_rng(4)
    for x in [0, 1, 0x80000000, 0x12345678] + [int(v) for v in rng.integers(0, 2**32, 100)]:
        assert reverse_bits32(np.uint64(x)) == int(f"{x:032b}"[::-1], 2)


def test_laine_karras_bits_depend_only_on_lower_bits():
    """Flipping input bit j never changes an output bit below j (what makes it an Owen scramble)."""
    rng = np.random.default_rng(5)
    for x, seed in rng.integers(0, 2**32, (50, 2)):
        base = int(laine_karras(np.uint64(x), np.uint64(seed)))
        for j in range(32):
            flipped = int(laine_karras(np.uint64(int(x) ^ (1 << j)), np.uint64(seed)))
            assert (base ^ flipped) & ((1 << j) - 1) == 0


@pytest.mark.parametrize("seed", [0, 1, 0xDEADBEEF])
@pytest.mark.parametrize("m", [4, 7, 10])
def test_first_points_form_a_net(seed, m):
    """The first 2^m points put exactly one point in every elementary interval of area 2^−m."""
    points = np.array([sobol_owen_2d(i, seed) for i in range(2**m)])
    assert np.all((points >= 0) & (points < 1))
    for a in range(m + 1):
        cells = (np.floor(points[:, 0] * 2**a).astype(np.int64) * 2**(m - a)
                 + np.floor(points[:, 1] * 2**(m - a)).astype(np.int64))
        assert len(np.unique(cells)) == 2**m, f"{2**a} x {2**(m - a)} intervals"


def test_one_dimensional_points_are_stratified_and_seeds_differ():
    m = 8
    first = np.array([sobol_owen_1d(i, 11) for i in range(2**m)])
    other = np.array([sobol_owen_1d(i, 12) for i in range(2**m)])
    assert len(np.unique(np.floor(first * 2**m))) == 2**m
    assert not np.allclose(np.sort(first), np.sort(other))


@pytest.mark.parametrize("weights", [(1.0, 2.0, 3.0, 4.0), (0.0, 0.0, 0.0, 9.0), (5.0, 0.0, 0.0, 5.0), (0.0,) * 4])
def test_bilinear_warp_has_its_density(weights):
    """Counts of 200k warped points on an 8 × 8 grid against the density integrated per cell (chi-square)."""
    from scipy.stats import chisquare

    cells, count = 8, 200_000
    u = np.random.default_rng(5).random((count, 2))
    points = np.array([square_to_bilinear(a, b, *weights) for a, b in u])
    assert np.all((points >= 0) & (points < 1))
    observed = np.histogram2d(points[:, 0], points[:, 1], bins=cells, range=[[0, 1], [0, 1]])[0].ravel()
    centres = (np.arange(cells) + 0.5) / cells          # a bilinear density's cell mean is its value at the centre
    expected = np.array([bilinear_pdf(x, y, *weights) for x in centres for y in centres]) * count / cells**2
    assert expected.sum() == pytest.approx(count)
    keep = expected > 0
    assert observed[~keep].sum() == 0
    assert chisquare(observed[keep], expected[keep]).pvalue > 0.01


def test_linear_warp_inverts_its_cdf():
    """F(x) = (a x + (b − a) x² / 2) / ((a + b) / 2), the CDF of a density ∝ (1 − x) a + x b, undoes the warp."""
    for a, b in ((0.5, 3.0), (2.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        for u in (0.0, 0.1, 0.5, 0.9, 0.999):
            x = sample_linear(u, a, b)
            assert (a * x + (b - a) * x * x / 2) / ((a + b) / 2) == pytest.approx(u, abs=1e-12)


@pytest.mark.parametrize("count, buckets", [(1, 1), (2, 1), (5, 3), (100, 6), (100, 100), (1000, 62), (1000, 1000)])
def test_guided_search_finds_what_binary_search_finds(count, buckets):
    from inei.sampling import cdf_guide, guided_search_cdf, search_cdf

    rng = np.random.default_rng(count + buckets)
    weights = rng.random(count) ** 8               # steep, as an environment map's sun makes them
    weights[rng.random(count) < 0.3] = 0.0         # and empty steps
    weights[0] += weights.sum() == 0
    cdf = np.cumsum(weights) / weights.sum()
    cdf[-1] = 1.0
    guide = cdf_guide(cdf, buckets)
    assert guide.dtype == np.int32 and guide.shape == (buckets,)
    us = np.concatenate([rng.random(3000), cdf[:-1], np.nextafter(cdf[:-1], 0.0), [0.0, 1.0 - 2.0 ** -53]])
    for u in us[us < 1.0]:
        assert guided_search_cdf.py_func(cdf, guide, count, u) == search_cdf.py_func(cdf, 0, count, u)


@pytest.mark.parametrize("seed", [0, 1, 0x9E3779B97F4A7C15, 2**64 - 1])
def test_the_fast_draws_are_owen_scrambles_of_the_sobol_points(seed):
    """Each coordinate equals the readable construction: Owen-scramble the index, take Sobol'
    dimensions 0 and 1 of it, Owen-scramble each (inei.sampling.nested_uniform_scramble)."""
    from inei.sampling import (SOBOL_DIMENSION_1_REVERSED_BYTES, _scramble_seeds, nested_uniform_scramble,
                               qmc_1d, qmc_2d, seed_state)

    shuffle_seed, x_seed, y_seed = (int(v) for v in _scramble_seeds.py_func(np.uint64(seed)))
    owen = lambda value, key: int(nested_uniform_scramble.py_func(np.uint64(value), np.uint64(key)))  # noqa: E731
    for index in (0, 1, 2, 3, 5, 255, 256, 65537, 2**31 + 7):
        shuffled = owen(index, shuffle_seed)
        x = owen(int(reverse_bits32.py_func(np.uint64(shuffled))), x_seed)
        y = owen(_direction_number_xor(shuffled), y_seed)
        assert sobol_owen_2d(index, np.uint64(seed)) == (min(x / 2**32, 1 - 2**-53), min(y / 2**32, 1 - 2**-53))
        assert sobol_owen_1d(index, np.uint64(seed)) == min(x / 2**32, 1 - 2**-53)
    for row, reversed_row in zip(SOBOL_DIMENSION_1_BYTES, SOBOL_DIMENSION_1_REVERSED_BYTES):
        assert [int(reverse_bits32.py_func(v)) for v in row] == [int(v) for v in reversed_row]
    state = np.zeros(3, np.uint64)
    seed_state(state, 7, 3, 6)
    dimension = np.uint64(5)
    key = np.uint64(int(state[1]) ^ (5 * 0x9E3779B97F4A7C15 % 2**64))
    assert qmc_2d(state, dimension) == sobol_owen_2d(6, key)
    assert qmc_1d(state, dimension) == sobol_owen_1d(6, key)
