"""Numba building blocks of Monte Carlo rendering: random numbers and warps.

Vectors are the 3-tuples of :mod:`inei.vecmath`. Every warp maps uniform numbers in [0, 1)² to a direction or point and has a
``*_pdf`` twin giving its density (solid angle or area), which the chi-square tests
(tests/lights/test_chi2.py, tests/materials/test_chi2.py) check against each other.

Random numbers: PCG32 (O'Neill 2014, "PCG: a family of simple fast space-efficient
statistically good algorithms for random number generation"), one stream per
(seed, pixel, sample index) so that an image does not depend on the thread count or on
how samples are split into passes.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .inlined import inlined
from .vecmath import FASTMATH, INV_FOUR_PI, INV_PI, INV_TWO_PI, TWO_PI

# PCG32 constants (O'Neill's reference implementation)
PCG_MULTIPLIER = np.uint64(6364136223846793005)
PCG_INCREMENT = np.uint64(1442695040888963407)
# SplitMix64 (Steele et al. 2014) to turn (seed, pixel, sample) into a PCG state
SPLITMIX_GAMMA = np.uint64(0x9E3779B97F4A7C15)
SPLITMIX_MUL_1 = np.uint64(0xBF58476D1CE4E5B9)
SPLITMIX_MUL_2 = np.uint64(0x94D049BB133111EB)
UINT32_TO_UNIT = 1.0 / 4294967296.0          # 2^-32
SAMPLER_STATE = 3                              # uint64 words: PCG state, pixel key, reversed sample index
DIMENSION_STRIDE = np.uint64(0x9E3779B97F4A7C15)
ONE_MINUS_EPSILON = 1.0 - 2.0 ** -53           # largest float64 below 1


# --- random numbers -----------------------------------------------------------------------

@inlined()
def splitmix64(x):
    return mix64(x + SPLITMIX_GAMMA)


@inlined()
def mix64(x):
    """Stafford's variant 13 of the splitmix64 finaliser: every output bit depends on every input bit."""
    x = (x ^ (x >> np.uint64(30))) * SPLITMIX_MUL_1
    x = (x ^ (x >> np.uint64(27))) * SPLITMIX_MUL_2
    return x ^ (x >> np.uint64(31))


@njit(cache=True)
def seed_state(state, seed, pixel, sample):
    """Start ``state`` on the stream of (seed, pixel index, sample index).

    ``state`` is uint64[SAMPLER_STATE]: the PCG32 state, the pixel's key for the
    quasi-random dimensions (:func:`qmc_2d`) and the sample index's 32-bit reversal (what
    Owen scrambling starts from, reversed once here rather than at every draw).
    """
    key = splitmix64(splitmix64(np.uint64(seed)) ^ np.uint64(pixel))
    state[0] = splitmix64(key ^ np.uint64(sample))
    state[1] = key
    state[2] = reverse_bits32(np.uint64(sample) & MASK32)


@inlined()
def next_float(state):
    """One uniform float64 in [0, 1) from the PCG32 stream in ``state`` (uint64[1])."""
    old = state[0]
    state[0] = old * PCG_MULTIPLIER + PCG_INCREMENT
    xorshifted = np.uint32(((old >> np.uint64(18)) ^ old) >> np.uint64(27))
    rot = np.uint32(old >> np.uint64(59))
    bits = np.uint32((xorshifted >> rot) | (xorshifted << ((np.uint32(32) - rot) & np.uint32(31))))
    return min(float(bits) * UINT32_TO_UNIT, ONE_MINUS_EPSILON)


# --- warps: directions ----------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def sincos_quarter_turn(x):
    """(cos x, sin x) for |x| ≤ π/4 by Taylor polynomials (error below 1e-11, no libm call)."""
    x2 = x * x
    sin = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (
        1.0 / 362880.0 + x2 * (-1.0 / 39916800.0 + x2 * (1.0 / 6227020800.0)))))))
    cos = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0 + x2 * (
        -1.0 / 3628800.0 + x2 * (1.0 / 479001600.0 + x2 * (-1.0 / 87178291200.0)))))))
    return cos, sin


@inlined(fastmath=FASTMATH)
def square_to_uniform_disk_concentric(u1, u2):
    """Shirley–Chiu concentric map of the square onto the unit disk."""
    a = 2.0 * u1 - 1.0
    b = 2.0 * u2 - 1.0
    if a == 0.0 and b == 0.0:
        return 0.0, 0.0
    # φ = π/4 · b/a, or π/2 − π/4 · a/b, whose cosine and sine are those of θ = π/4 · a/b swapped
    if a * a > b * b:
        cos_phi, sin_phi = sincos_quarter_turn((math.pi / 4.0) * (b / a))
        return a * cos_phi, a * sin_phi
    cos_theta, sin_theta = sincos_quarter_turn((math.pi / 4.0) * (a / b))
    return b * sin_theta, b * cos_theta


@inlined(fastmath=FASTMATH)
def square_to_cosine_hemisphere(u1, u2):
    """Local direction with density cos θ / π about +z (Malley's method)."""
    x, y = square_to_uniform_disk_concentric(u1, u2)
    z = math.sqrt(max(0.0, 1.0 - x * x - y * y))
    return (x, y, z)


@inlined(fastmath=FASTMATH)
def cosine_hemisphere_pdf(cos_theta):
    return cos_theta * INV_PI if cos_theta > 0.0 else 0.0


@inlined(fastmath=FASTMATH)
def square_to_uniform_cone(u1, u2, cos_max):
    """Local direction uniform in the cone of half-angle arccos(cos_max) about +z."""
    cos_theta = 1.0 - u1 * (1.0 - cos_max)
    sin_theta = math.sqrt(max(0.0, 1.0 - cos_theta * cos_theta))
    phi = TWO_PI * u2
    return (sin_theta * math.cos(phi), sin_theta * math.sin(phi), cos_theta)


@inlined(fastmath=FASTMATH)
def uniform_cone_pdf(cos_max):
    """1 / solid angle of the cone: 1 / (2π (1 − cos θ_max))."""
    return 1.0 / (TWO_PI * (1.0 - cos_max))


@inlined(fastmath=FASTMATH)
def square_to_power_cosine(u1, u2, exponent):
    """Local direction with density (n + 1)/(2π) cos^n θ about +z (Phong lobes)."""
    cos_theta = u1 ** (1.0 / (exponent + 1.0))
    sin_theta = math.sqrt(max(0.0, 1.0 - cos_theta * cos_theta))
    phi = TWO_PI * u2
    return (sin_theta * math.cos(phi), sin_theta * math.sin(phi), cos_theta)


@inlined(fastmath=FASTMATH)
def power_cosine_pdf(cos_theta, exponent):
    if cos_theta <= 0.0:
        return 0.0
    return (exponent + 1.0) * INV_TWO_PI * cos_theta ** exponent


@inlined(fastmath=FASTMATH)
def henyey_greenstein_pdf(cos_theta, g):
    """p(θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2}), θ between old and new propagation directions."""
    denominator = 1.0 + g * g - 2.0 * g * cos_theta
    return INV_FOUR_PI * (1.0 - g * g) / (denominator * math.sqrt(denominator))


@inlined(fastmath=FASTMATH)
def sample_henyey_greenstein(u1, u2, g):
    """Local direction about +z (the old propagation direction) with density :func:`henyey_greenstein_pdf`."""
    if abs(g) < 1e-3:
        cos_theta = 1.0 - 2.0 * u1
    else:
        ratio = (1.0 - g * g) / (1.0 - g + 2.0 * g * u1)
        cos_theta = (1.0 + g * g - ratio * ratio) / (2.0 * g)
    cos_theta = min(1.0, max(-1.0, cos_theta))
    sin_theta = math.sqrt(max(0.0, 1.0 - cos_theta * cos_theta))
    phi = TWO_PI * u2
    return (sin_theta * math.cos(phi), sin_theta * math.sin(phi), cos_theta)


# --- warps: points --------------------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def square_to_triangle(u1, u2):
    """Barycentrics (b1, b2) uniform over a triangle (the square-root parameterisation)."""
    s = math.sqrt(u1)
    return s * (1.0 - u2), s * u2


@inlined(fastmath=FASTMATH)
def sample_linear(u, a, b):
    """x in [0, 1) with density ∝ (1 − x) a + x b, a, b ≥ 0 (pbrt-v4's SampleLinear; uniform if a = b = 0)."""
    if a + b <= 0.0:
        return u
    if u == 0.0 and a == 0.0:
        return 0.0
    x = u * (a + b) / (a + math.sqrt((1.0 - u) * a * a + u * b * b))
    return min(x, ONE_MINUS_EPSILON)


@inlined(fastmath=FASTMATH)
def square_to_bilinear(u1, u2, w00, w10, w01, w11):
    """(x, y) in [0, 1)² with density ∝ the bilinear interpolation of corner weights w_xy (pbrt-v4's SampleBilinear)."""
    y = sample_linear(u2, w00 + w10, w01 + w11)
    x = sample_linear(u1, (1.0 - y) * w00 + y * w01, (1.0 - y) * w10 + y * w11)
    return x, y


@inlined(fastmath=FASTMATH)
def bilinear_pdf(x, y, w00, w10, w01, w11):
    """Density of :func:`square_to_bilinear` at (x, y): the bilinear weight over its mean (1 if all are 0)."""
    total = w00 + w10 + w01 + w11
    if total <= 0.0:
        return 1.0
    return 4.0 * ((1.0 - x) * (1.0 - y) * w00 + x * (1.0 - y) * w10 + (1.0 - x) * y * w01 + x * y * w11) / total


@inlined(fastmath=FASTMATH)
def power_heuristic(pdf_a, pdf_b):
    """Veach's power heuristic (β = 2): the MIS weight of strategy a."""
    a2 = pdf_a * pdf_a
    b2 = pdf_b * pdf_b
    if a2 + b2 == 0.0:
        return 0.0
    return a2 / (a2 + b2)


# --- quasi-Monte Carlo: Owen-scrambled Sobol' points ------------------------------------------
# Burley 2020, "Practical Hash-based Owen Scrambling" (JCGT 9(4)): the first two Sobol'
# dimensions, a nested uniform (Owen) scramble of each coordinate, and the same scramble of
# the sample index to decorrelate one pair of dimensions from another ("padding"). Any
# prefix of 2^k samples of a pixel is stratified in every pair, so progressive rendering
# keeps the benefit. Arithmetic is on 32-bit words held in uint64.
MASK32 = np.uint64(0xFFFFFFFF)
LAINE_KARRAS = (np.uint64(0x6C50B47C), np.uint64(0xB82F1E52), np.uint64(0xC7AFE638), np.uint64(0x8D22F6E6))


def _sobol_dimension_1() -> np.ndarray:
    """Direction numbers of Sobol' dimension 1 (polynomial x + 1): v_k = v_{k−1} ⊕ (v_{k−1} >> 1)."""
    v = [0x80000000]
    for _ in range(31):
        v.append(v[-1] ^ (v[-1] >> 1))
    return np.array(v, dtype=np.uint64)


SOBOL_DIMENSION_1 = _sobol_dimension_1()


def _sobol_byte_tables() -> np.ndarray:
    """(4, 256) uint64: the XOR of dimension 1's direction numbers selected by each byte of an index."""
    tables = np.zeros((4, 256), dtype=np.uint64)
    for byte in range(4):
        for value in range(256):
            acc = 0
            for bit in range(8):
                if value >> bit & 1:
                    acc ^= int(SOBOL_DIMENSION_1[8 * byte + bit])
            tables[byte, value] = acc
    return tables


SOBOL_DIMENSION_1_BYTES = _sobol_byte_tables()
# The same tables bit-reversed (a XOR of reversals is the reversal of the XOR)
SOBOL_DIMENSION_1_REVERSED_BYTES = np.array([[int(f"{int(v):032b}"[::-1], 2) for v in row]
                                             for row in SOBOL_DIMENSION_1_BYTES], dtype=np.uint64)
BYTE = np.uint64(0xFF)


@inlined()
def reverse_bits32(x):
    x = ((x >> np.uint64(1)) & np.uint64(0x55555555)) | ((x & np.uint64(0x55555555)) << np.uint64(1))
    x = ((x >> np.uint64(2)) & np.uint64(0x33333333)) | ((x & np.uint64(0x33333333)) << np.uint64(2))
    x = ((x >> np.uint64(4)) & np.uint64(0x0F0F0F0F)) | ((x & np.uint64(0x0F0F0F0F)) << np.uint64(4))
    x = ((x >> np.uint64(8)) & np.uint64(0x00FF00FF)) | ((x & np.uint64(0x00FF00FF)) << np.uint64(8))
    return ((x >> np.uint64(16)) | (x << np.uint64(16))) & MASK32


@inlined()
def laine_karras(x, seed):
    """Burley's hash permutation: each output bit depends only on the input bits below it."""
    x = (x + seed) & MASK32
    x ^= (x * LAINE_KARRAS[0]) & MASK32
    x ^= (x * LAINE_KARRAS[1]) & MASK32
    x ^= (x * LAINE_KARRAS[2]) & MASK32
    x ^= (x * LAINE_KARRAS[3]) & MASK32
    return x


@inlined()
def nested_uniform_scramble(x, seed):
    """Owen scrambling of a 32-bit fraction (bit reversal turns prefix dependence into suffix dependence).

    The readable form: the draws below apply it with the reversals that cancel left out."""
    return reverse_bits32(laine_karras(reverse_bits32(x), seed))


@inlined()
def _scramble_seeds(seed):
    """Three 32-bit seeds (index shuffle, dimension 0, dimension 1) from one 64-bit ``seed``, by one
    64-bit mix (:func:`mix64`) and one more multiply."""
    x = mix64(np.uint64(seed))
    return x & MASK32, x >> np.uint64(32), ((x * SPLITMIX_GAMMA) >> np.uint64(32)) & MASK32


@inlined()
def _shuffled_index(reversed_index, seed):
    """The sample index, Owen-scrambled per ``seed`` (decorrelates one pair of dimensions from another),
    from the index's bit reversal (which the sampler's state keeps)."""
    return reverse_bits32(laine_karras(reversed_index, seed))


@inlined()
def _scrambled_dimension_0(shuffled, seed):
    """Sobol' dimension 0 (the bit reversal of the index), Owen-scrambled: simplifies to this."""
    return reverse_bits32(laine_karras(shuffled, seed))


@inlined()
def _unit_fraction(bits):
    return min(float(bits) * UINT32_TO_UNIT, ONE_MINUS_EPSILON)


@inlined()
def _sobol_owen_2d(reversed_index, seed):
    shuffle_seed, x_seed, y_seed = _scramble_seeds(seed)
    shuffled = _shuffled_index(reversed_index, shuffle_seed)
    x = _scrambled_dimension_0(shuffled, x_seed)
    # Sobol' dimension 1, bit-reversed: the reversed direction numbers of the index's set bits, XORed
    # a byte at a time; then Owen-scrambled (reverse, permute, reverse, of which the first is done)
    tables = SOBOL_DIMENSION_1_REVERSED_BYTES
    y_reversed = (tables[0, shuffled & BYTE] ^ tables[1, (shuffled >> np.uint64(8)) & BYTE]
                  ^ tables[2, (shuffled >> np.uint64(16)) & BYTE] ^ tables[3, (shuffled >> np.uint64(24)) & BYTE])
    y = reverse_bits32(laine_karras(y_reversed, y_seed))
    return _unit_fraction(x), _unit_fraction(y)


@inlined()
def _sobol_owen_1d(reversed_index, seed):
    shuffle_seed, x_seed, _ = _scramble_seeds(seed)
    return _unit_fraction(_scrambled_dimension_0(_shuffled_index(reversed_index, shuffle_seed), x_seed))


@inlined()
def sobol_owen_2d(index, seed):
    """Point ``index`` of a per-``seed`` Owen-scrambled, index-shuffled 2D Sobol' sequence in [0, 1)²."""
    return _sobol_owen_2d(reverse_bits32(np.uint64(index) & MASK32), seed)


@inlined()
def sobol_owen_1d(index, seed):
    """Point ``index`` of a per-``seed`` Owen-scrambled, index-shuffled van der Corput sequence in [0, 1)."""
    return _sobol_owen_1d(reverse_bits32(np.uint64(index) & MASK32), seed)


@inlined()
def qmc_2d(state, dimension):
    """Quasi-random pair number ``dimension`` of the current sample (see :func:`seed_state`)."""
    return _sobol_owen_2d(state[2], state[1] ^ (np.uint64(dimension) * DIMENSION_STRIDE))


@inlined()
def qmc_1d(state, dimension):
    """Quasi-random number ``dimension`` of the current sample."""
    return _sobol_owen_1d(state[2], state[1] ^ (np.uint64(dimension) * DIMENSION_STRIDE))


# --- discrete distributions -----------------------------------------------------------------

@inlined(fastmath=FASTMATH)
def search_cdf(cdf, start, count, u):
    """Smallest i in [start, start + count) with u < cdf[i] (binary search of a run of a CDF)."""
    lo, hi = start, start + count - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if u < cdf[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


def cdf_guide(cdf: np.ndarray, buckets: int) -> np.ndarray:
    """The guide table of a CDF run (Chen's cutpoints) with ``buckets`` entries, for :func:`guided_search_cdf`.

    ``guide[b]`` is the smallest i with cdf[i] > b / buckets: where the search for a u in
    [b / buckets, (b + 1) / buckets) starts. Int32.
    """
    cdf = np.asarray(cdf, np.float64)
    cuts = np.arange(buckets) / buckets
    return np.minimum(np.searchsorted(cdf, cuts, side="right"), len(cdf) - 1).astype(np.int32)


@inlined(fastmath=FASTMATH)
def guided_search_cdf(cdf, guide, count, u):
    """:func:`search_cdf` of a whole run of ``count`` entries, started from its guide table
    (:func:`cdf_guide`) and continued by a linear scan: the same index, with fewer reads of
    memory far apart (a table too big for the cache costs a miss per read)."""
    buckets = guide.shape[0]
    i = np.int64(guide[min(int(u * buckets), buckets - 1)])
    while i < count - 1 and cdf[i] <= u:
        i += 1
    return i


@inlined(fastmath=FASTMATH)
def rescale_in_step(u, cdf, i, start):
    """Reuse the uniform number that picked ``i``: its position inside the CDF's step i, in [0, 1]."""
    lo = cdf[i - 1] if i > start else 0.0
    return min(max((u - lo) / max(cdf[i] - lo, 1e-300), 0.0), 1.0)
