"""Adaptive sampling: the allocation's arithmetic, the driver's per-pixel counts and the rendered image."""
from __future__ import annotations

import numpy as np
import pytest

from inei.api import apply_overrides
from inei.errors import InputError
from inei.integrators import adaptive, progressive
from inei.integrators.path import render_path
from tests.integrators.room import LAMP, on_one_thread, scene


@pytest.mark.parametrize("spp, pilot", [(1, 1), (3, 3), (4, 4), (15, 4), (16, 4), (32, 8), (64, 16), (100, 16),
                                        (128, 32)])
def test_the_pilot_is_about_a_quarter_of_the_budget_in_a_power_of_two(spp, pilot):
    assert adaptive.pilot_samples(spp) == pilot


def test_the_spread_is_the_sample_standard_deviation_summed_over_channels():
    rng = np.random.default_rng(0)
    samples = rng.gamma(2.0, size=(7, 3, 5, 3))          # 7 samples of a 3×5 image
    sums, squares = samples.sum(axis=0), np.sum(samples ** 2, axis=(0, 3))
    expected = np.sqrt(np.var(samples, axis=0, ddof=1).sum(axis=2))
    np.testing.assert_allclose(adaptive.sample_spread(sums, squares, 7), expected, rtol=1e-12)
    assert not adaptive.sample_spread(sums, squares, 1).any()


def test_the_allocation_spends_the_budget_in_proportion_to_sigma_over_root_cost(monkeypatch):
    monkeypatch.setattr(adaptive, "NEIGHBOURHOOD", 0.0)   # the bare rule, no smoothing
    sigma = np.array([[1.0, 2.0, 0.0, 4.0]])
    cost = np.array([[1.0, 1.0, 1.0, 4.0]])                # σ / √c = 1, 2, 0, 2
    extra = adaptive.sample_allocation(sigma, cost, pilot=4, spp=14)
    assert extra.dtype == np.int64 and extra.sum() == (14 - 4) * 4
    np.testing.assert_array_equal(extra, [[8, 16, 0, 16]])


def test_the_allocation_rounds_to_the_exact_budget_and_caps_each_pixel(monkeypatch):
    monkeypatch.setattr(adaptive, "NEIGHBOURHOOD", 0.0)
    rng = np.random.default_rng(1)
    sigma, cost = rng.random((9, 11)), 1.0 + rng.random((9, 11))
    extra = adaptive.sample_allocation(sigma, cost, pilot=4, spp=21)
    assert extra.sum() == 17 * 99 and extra.min() >= 0
    np.testing.assert_array_equal(extra, adaptive.sample_allocation(sigma, cost, pilot=4, spp=21))
    one_noisy_pixel = np.zeros((8, 8))
    one_noisy_pixel[1, 2] = 1.0
    capped = adaptive.sample_allocation(one_noisy_pixel, np.ones((8, 8)), pilot=4, spp=8)
    assert capped.sum() == 4 * 64
    assert capped[1, 2] == adaptive.MAX_SHARE * 8 - 4                   # the cap
    others = np.delete(capped.reshape(-1), 1 * 8 + 2)
    assert set(others) == {2, 3} and others.sum() == 4 * 64 - capped[1, 2]   # the rest, evenly


def test_without_any_noise_the_budget_is_shared_evenly():
    extra = adaptive.sample_allocation(np.zeros((2, 3)), np.ones((2, 3)), pilot=4, spp=10)
    np.testing.assert_array_equal(extra, np.full((2, 3), 6))


def test_a_noisy_pixel_lends_some_of_its_weight_to_its_neighbours():
    sigma = np.zeros((5, 5))
    sigma[2, 2] = 1.0
    extra = adaptive.sample_allocation(sigma, np.ones((5, 5)), pilot=4, spp=8)
    assert extra[2, 2] > extra[1, 1] > 0 and extra[0, 0] == 0


def test_the_driver_gives_each_pixel_its_allocated_samples_and_divides_by_them():
    calls = []

    def kernel(tiles, start, count, accumulator, terms, *statistics):
        calls.append((start, np.copy(count) if isinstance(count, np.ndarray) else count, bool(statistics)))
        for x0, y0, x1, y1 in tiles:
            for y in range(y0, y1):
                for x in range(x0, x1):
                    n = count if not isinstance(count, np.ndarray) else count[y * 40 + x]
                    value = 1.0 if x < 20 else float(y % 2) * 10.0      # noise only in the right half
                    for s in range(start, start + n):
                        sample = value if x < 20 else (value if s % 2 else 0.0)
                        accumulator[y, x] += sample
                        if statistics:
                            statistics[0][y, x, 0] += 3 * sample * sample     # |L|², L = (sample,) * 3
                            statistics[0][y, x, 1] += 1                       # one ray query

    renderer = progressive.Progressive(kernel, 40, 20)
    assert not renderer.run_adaptive(16)
    assert calls[0] == (0, 4, True) and all(start == 4 and not wanted for start, _, wanted in calls[1:])
    counts = renderer.pixel_samples
    assert counts.sum() == 16 * 40 * 20 and renderer.samples_per_pixel == 16
    assert (counts[:, :19] == 4).all()                 # no noise there, nor beside it: the pilot only
    assert counts[1, 30] > 16 and counts[1, 30] > counts[0, 30] > 4   # the noisy rows, and their neighbours
    image = renderer.image()
    np.testing.assert_allclose(image[:, :20], 1.0)
    np.testing.assert_allclose(image[1::2, 20:], 5.0, rtol=0.05)
    np.testing.assert_array_equal(image[0::2, 20:], 0.0)


def test_an_adaptive_render_depends_on_seed_and_spp_alone(tmp_path, monkeypatch):
    s = apply_overrides(scene(tmp_path, objects=LAMP), sampling="adaptive")
    reference = render_path(s, spp=24, seed=5)
    assert reference.spp == 24 and not reference.interrupted
    single = on_one_thread(render_path, s, spp=24, seed=5).image
    np.testing.assert_array_equal(reference.image, single)
    original = progressive.tiles_of
    monkeypatch.setattr(progressive, "tiles_of", lambda w, h: original(w, h, 5))   # other tiles
    monkeypatch.setattr(progressive, "CALL_SAMPLES", 300)                          # tiny kernel calls
    np.testing.assert_array_equal(render_path(s, spp=24, seed=5).image, reference.image)
    assert not np.array_equal(render_path(s, spp=24, seed=6).image, reference.image)


def test_an_adaptive_render_agrees_with_a_uniform_one(tmp_path):
    uniform = scene(tmp_path, objects=LAMP)
    adaptive_scene = apply_overrides(uniform, sampling="adaptive")
    a = render_path(uniform, spp=256, seed=1).image.astype(np.float64)
    b = render_path(adaptive_scene, spp=256, seed=2).image.astype(np.float64)
    assert abs(a.mean() - b.mean()) < 0.01 * a.mean()
    # Blurred over 4×4 blocks the two estimates of the same image agree closely
    blocks = lambda image: image.reshape(6, 4, 8, 4, 3).mean(axis=(1, 3))  # noqa: E731
    np.testing.assert_allclose(blocks(b), blocks(a), rtol=0.1, atol=0.01 * a.max())


def test_adaptive_sampling_refuses_time_budgets_and_sample_ranges(tmp_path):
    s = apply_overrides(scene(tmp_path), sampling="adaptive")
    with pytest.raises(InputError, match="sampling.*time budget"):
        render_path(s, spp=8, time_budget=1.0)
    with pytest.raises(InputError, match="sampling.*range"):
        render_path(s, spp=8, first_sample=8)


def test_ctrl_c_during_adaptive_sampling_keeps_the_pilot(tmp_path):
    s = apply_overrides(scene(tmp_path, objects=LAMP), sampling="adaptive")

    def interrupt(done, total):
        raise KeyboardInterrupt

    result = render_path(s, spp=32, progress=interrupt)
    assert result.interrupted and result.spp == adaptive.pilot_samples(32)
    uniform = apply_overrides(s, sampling="uniform")
    np.testing.assert_allclose(result.image, render_path(uniform, spp=8).image, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("depth, queries", [(1, {1}), (2, {1, 2, 3})])
def test_the_pilot_counts_each_pixels_ray_queries(tmp_path, depth, queries):
    """max_depth 1: the camera ray only; 2: a hit adds a shadow ray and the bounce (either may be
    skipped: a light sample of no density, an absorbed bounce), an escape nothing."""
    from inei.integrators.packed import pack_scene
    from inei.integrators.path import path_settings
    from inei.integrators.tiles import render_tiles, scene_arrays

    s = scene(tmp_path, depth=depth, width=8, height=6)
    arrays = scene_arrays(pack_scene(s))
    accumulator, statistics = np.zeros((6, 8, 3)), np.zeros((6, 8, 2))
    render_tiles(progressive.tiles_of(8, 6), (0, 1, 0), arrays.tracer, arrays.triangles, arrays.surfaces,
                 arrays.materials, arrays.textures, arrays.lights, (arrays.camera, 8, 6, arrays.epsilon),
                 path_settings(s.settings), (accumulator, np.zeros((1, 1, 1), np.float32), False, statistics))
    counts = set(np.unique(statistics[..., 1]))                               # one sample per pixel
    assert counts <= queries and min(queries) in counts and max(queries) in counts
    np.testing.assert_allclose(statistics[..., 0], np.sum(accumulator ** 2, axis=2))   # its |L|²
