"""inei explain for every integrator: the local equation, Whitted's shadow tests, the path tracer's term buffers."""
import numpy as np
import pytest

from inei import api
from inei.explain import PixelExplanation, SampledExplanation, WhittedExplanation, explain, standard_error
from inei.integrators.local import render_local
from inei.integrators.path import render_path
from inei.integrators.whitted import render_whitted

from tests.integrators.room import scene as room


def test_standard_error_is_sigma_over_root_n():
    samples = np.array([[0.0, 1.0, 2.0], [2.0, 1.0, 2.0], [4.0, 1.0, 2.0], [6.0, 1.0, 2.0]])
    np.testing.assert_allclose(standard_error(samples), [np.std(samples[:, 0], ddof=1) / 2, 0, 0])
    assert np.all(standard_error(samples[:1]) == 0)


def test_the_local_model_keeps_its_equation(tmp_path):
    scene = room(tmp_path).with_settings(integrator="local")
    explanation = explain(scene, 16, 16)
    assert isinstance(explanation, PixelExplanation)
    assert "I_tot = L_glob ⊗ K_amb" in explanation.text()


def shadowed_and_lit_floor_pixels(scene):
    """A floor pixel in the ball's shadow and one in the open, found from the two renders."""
    with_shadows = render_whitted(scene, spp=4, aovs=True).aovs["local"]
    without = render_local(scene.with_settings(integrator="local", spp=4)).image
    depth_row = slice(scene.camera.height * 2 // 3, scene.camera.height)     # the floor, in front of the ball
    darkening = (without - with_shadows).sum(axis=2)[depth_row]
    y_shadow, x_shadow = np.unravel_index(np.argmax(darkening), darkening.shape)
    assert darkening[y_shadow, x_shadow] > 0.05, "no shadow found in the test room"
    y_lit, x_lit = np.unravel_index(np.argmin(np.abs(darkening)), darkening.shape)
    offset = depth_row.start
    return (int(x_shadow), int(y_shadow + offset)), (int(x_lit), int(y_lit + offset))


def test_whitted_shows_its_shadow_tests(tmp_path):
    scene = api.apply_overrides(room(tmp_path), integrator="whitted", spp=4, max_depth=2)
    (xs, ys), (xl, yl) = shadowed_and_lit_floor_pixels(scene)
    shadowed, lit = explain(scene, xs, ys), explain(scene, xl, yl)
    assert isinstance(shadowed, WhittedExplanation)
    assert any(not test.visible for tests in shadowed.shadows for test in tests)
    assert all(test.visible for tests in lit.shadows for test in tests)
    text = shadowed.text()
    assert "shadow ray blocked, S = 0" in text and "reflection = " in text and "refraction = " in text
    # the reference's I_local with its shadow tests is what the tracer's local buffer holds
    reference = sum(ev.weight * total for ev, total in zip(lit.local.evaluations, lit.shadowed_totals))
    np.testing.assert_allclose(reference, lit.sampled.term("local").mean, rtol=0.05, atol=1e-3)


def test_whitted_samples_are_the_rendered_pixel(tmp_path):
    scene = api.apply_overrides(room(tmp_path), integrator="whitted", spp=3, max_depth=2, seed=5)
    image = render_whitted(scene, spp=3, seed=5).image
    explanation = explain(scene, 20, 15)
    np.testing.assert_allclose(explanation.sampled.term("pixel").mean, image[15, 20], rtol=1e-5, atol=1e-7)


def test_the_path_tracer_shows_its_term_buffers_with_standard_errors(tmp_path):
    scene = api.apply_overrides(room(tmp_path), integrator="path", spp=16, seed=2)
    x, y = 16, 20                                            # the floor, lit and noisy
    explanation = explain(scene, x, y)
    assert isinstance(explanation, SampledExplanation)
    sampled = explanation.sampled
    rendered = render_path(scene, spp=16, seed=2).image[y, x]
    pixel = sampled.term("pixel")
    np.testing.assert_allclose(pixel.mean, rendered, rtol=1e-5, atol=1e-7)   # the same samples as the image
    assert sampled.count == 16 and np.all(pixel.standard_error > 0)
    for names in (("emission", "direct", "indirect"), ("emission", "diffuse", "specular")):
        np.testing.assert_allclose(sum(sampled.term(name).mean for name in names), pixel.mean, rtol=1e-4, atol=1e-6)
    text = explanation.text()
    assert text.startswith(f"pixel ({x}, {y}): path integrator")
    for name in ("emission", "direct", "indirect", "diffuse", "specular"):
        assert f"  {name} = (" in text
    assert "16 samples" in text and "±" in text and "I_tot" not in text


def test_the_cli_explains_with_the_scene_s_integrator(tmp_path):
    from typer.testing import CliRunner

    from inei.cli import app

    room(tmp_path)   # writes scene.toml, a path-traced room
    result = CliRunner().invoke(app, ["explain", str(tmp_path / "scene.toml"), "--pixel", "16,20", "--spp", "4"])
    assert result.exit_code == 0, result.output
    assert "path integrator" in result.output and "I_tot" not in result.output
    result = CliRunner().invoke(app, ["explain", str(tmp_path / "scene.toml"), "--pixel", "16,20",
                                      "--integrator", "LOCAL"])
    assert result.exit_code == 0 and "I_tot = " in result.output
