"""Progressive rendering (shown with the path tracer): determinism, threads and passes, progress, Ctrl-C, budgets."""
from __future__ import annotations

import numpy as np
import pytest

from inei.integrators import progressive
from inei.integrators.path import render_path
from tests.integrators.room import LAMP, on_one_thread, scene


def test_same_seed_same_image_other_seed_other_image(tmp_path):
    s = scene(tmp_path, objects=LAMP)
    a = render_path(s, spp=4, seed=3)
    b = render_path(s, spp=4, seed=3)
    c = render_path(s, spp=4, seed=4)
    assert a.image.dtype == np.float32 and a.image.shape == (24, 32, 3)
    assert a.spp == 4 and not a.interrupted
    np.testing.assert_array_equal(a.image, b.image)
    assert not np.array_equal(a.image, c.image)


def test_image_does_not_depend_on_threads_or_passes(tmp_path, monkeypatch):
    s = scene(tmp_path, objects=LAMP)
    reference = render_path(s, spp=6, seed=1).image
    single = on_one_thread(render_path, s, spp=6, seed=1).image
    np.testing.assert_array_equal(reference, single)
    monkeypatch.setattr(progressive, "PASS_SECONDS", 0.0)       # one sample per pass
    monkeypatch.setattr(progressive, "CALL_SAMPLES", 100)       # and tiny kernel calls
    np.testing.assert_allclose(render_path(s, spp=6, seed=1).image, reference, rtol=1e-6, atol=1e-7)


def test_progress_reports_samples_per_pixel(tmp_path):
    calls = []
    render_path(scene(tmp_path), spp=5, progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (5, 5)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_ctrl_c_keeps_what_was_rendered(tmp_path):
    s = scene(tmp_path, objects=LAMP)

    def interrupt(done, total):
        raise KeyboardInterrupt

    result = render_path(s, spp=50, progress=interrupt)
    assert result.interrupted
    assert result.spp == 1                   # the first pass is one sample per pixel
    np.testing.assert_array_equal(result.image, render_path(s, spp=1).image)


def test_time_budget(tmp_path):
    result = render_path(scene(tmp_path), time_budget=0.3)
    assert result.spp >= 1 and not result.interrupted
    capped = render_path(scene(tmp_path), spp=3, time_budget=60)
    assert capped.spp == 3


def test_bad_budgets():
    with pytest.raises(ValueError):
        progressive.resolve_budget(1, 0, None)
    with pytest.raises(ValueError):
        progressive.resolve_budget(1, None, -1.0)


def test_sample_ranges_start_at_first_sample_and_add_up_to_the_whole(tmp_path):
    taken = []

    def kernel(tiles, start, count, accumulator, terms):
        taken.extend(range(start, start + count))
        accumulator += count

    renderer = progressive.Progressive(kernel, 4, 4)
    assert not renderer.run(5, first_sample=10)
    assert taken == list(range(10, 15)) and renderer.samples_per_pixel == 5
    s = scene(tmp_path, objects=LAMP)
    whole = render_path(s, spp=5, seed=2).image.astype(np.float64)
    parts = [render_path(s, spp=count, seed=2, first_sample=first).image * count for first, count in ((0, 2), (2, 3))]
    np.testing.assert_allclose(sum(parts) / 5, whole, rtol=1e-6, atol=1e-7)
    assert not np.allclose(parts[1] / 3, whole, rtol=1e-3)
