"""api.apply_overrides and render(): overrides pass the scene file's own validation; budgets before allocation."""
from __future__ import annotations

import numpy as np
import pytest

import inei
from inei.api import apply_overrides
from inei.errors import InputError
from inei.lights import PointLight

SCENE = """
[camera]
resolution = [8, 8]

[[lights]]
type = "point"
position = [1, 1, 3]

[[objects]]
primitive = "sphere"
"""


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    return inei.load_scene(path)


@pytest.mark.parametrize("overrides, field", [
    (dict(max_depth="8"), "max_depth"), (dict(max_depth=2.5), "max_depth"), (dict(max_depth=-1), "max_depth"),
    (dict(max_depth=2**63), "max_depth"), (dict(spp=True), "spp"), (dict(spp=0), "spp"), (dict(spp=2**63), "spp"),
    (dict(seed="x"), "seed"), (dict(seed=2**64), "seed"), (dict(seed=2**63), "seed"), (dict(seed=-1), "seed"),
    (dict(global_ambient=float("nan")), "global_ambient"), (dict(background=-1.0), "background"),
    (dict(specular="cook-torrance"), "specular"), (dict(two_sided=1), "two_sided"),
    (dict(width=0), "width"), (dict(height=2.0), "height"), (dict(width=10**6), "width"),
    (dict(zoom=2), "zoom"),
])
def test_bad_overrides_name_the_field(scene, overrides, field):
    with pytest.raises(InputError) as error:
        apply_overrides(scene, **overrides)
    assert error.value.field == field


def test_good_overrides_apply(scene):
    changed = apply_overrides(scene, spp=np.int64(4), max_depth=3, seed=2**63 - 1, global_ambient=[0.1, 0.2, 0.3],
                              width=4, height=2)
    settings = changed.settings
    assert (settings.spp, settings.max_depth, settings.seed) == (4, 3, 2**63 - 1)
    assert type(settings.spp) is int and settings.global_ambient == (0.1, 0.2, 0.3)
    assert (changed.camera.width, changed.camera.height) == (4, 2)


@pytest.mark.parametrize("time_budget", [float("nan"), float("inf"), 0.0, -1.0, "1"])
def test_bad_time_budget_is_refused(scene, time_budget):
    with pytest.raises(InputError) as error:
        inei.render(scene, integrator="ao", spp=1, time_budget=time_budget)
    assert error.value.field == "time_budget"


def test_a_huge_resolution_is_refused_before_allocating(scene):
    with _limit(2**30):
        with pytest.raises(InputError) as error:
            inei.render(scene, width=60000, height=60000)
    assert "60000 x 60000" in error.value.problem and "memory limit" in error.value.problem


def test_local_supersampling_is_refused_before_allocating(scene):
    with _limit(2**30):
        with pytest.raises(InputError) as error:
            inei.render(scene, spp=2**20)
    assert error.value.field == "render.spp" and "samples per pixel" in error.value.problem


def _limit(nbytes):
    from inei.budget import memory_limit

    return memory_limit(nbytes)


def test_nan_global_ambient_never_reaches_the_image(scene):
    with pytest.raises(InputError):
        inei.render(scene, global_ambient=float("nan"))


def test_the_brightest_accepted_light_gives_a_finite_image(scene):
    """The largest colours the bounds accept (light 1e12 after intensity, K_diff 1e6, d = 1e12 at r = 0)."""
    from dataclasses import replace

    from inei.limits import MAX_COLOUR, MAX_LIGHT_COLOUR
    from inei.materials import Material

    light = PointLight(position=(0, 0, 1.0), attenuation=(0, 0, 1), ambient=MAX_LIGHT_COLOUR,
                       diffuse=MAX_LIGHT_COLOUR, specular=MAX_LIGHT_COLOUR)
    material = Material(ambient=MAX_COLOUR, diffuse=MAX_COLOUR, specular=MAX_COLOUR, emission=MAX_COLOUR)
    objects = [replace(o, mesh=replace(o.mesh, materials=[material])) for o in scene.objects]
    bright = replace(scene, lights=[light] * 8, objects=objects)
    bright = bright.with_settings(global_ambient=(MAX_COLOUR,) * 3)
    for integrator in ("local", "whitted"):
        image = inei.render(bright, integrator=integrator, spp=1).image
        assert np.all(np.isfinite(image)), integrator
