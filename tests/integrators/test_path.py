"""The path tracer: term buffers, maximum depth, the local model rendered, backgrounds, emitters and examples."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inei import load_scene
from inei.integrators.local import render_local
from inei.integrators.path import AOV_NAMES, render_path
from tests.integrators.room import LAMP, POINT, scene
from tests.paths import EXAMPLES


# --- term buffers -----------------------------------------------------------------------------

def test_path_terms_add_up(tmp_path):
    s = scene(tmp_path, objects=LAMP, lights=POINT + '\n[[lights]]\ntype = "sky"\nradiance = 0.2')
    result = render_path(s, spp=8, aovs=True)
    t = result.aovs
    assert set(t) == set(AOV_NAMES)
    np.testing.assert_allclose(t["emission"] + t["direct"] + t["indirect"], result.image, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(t["emission"] + t["diffuse"] + t["specular"], result.image, rtol=1e-4, atol=1e-5)
    assert t["specular"].max() > 0 and t["indirect"].max() > 0 and t["emission"].max() > 0
    assert np.all(t["albedo"] <= 1 + 1e-6)
    norms = np.linalg.norm(t["normal"], axis=-1)
    assert norms.max() <= 1 + 1e-5


# --- maximum depth (Mitsuba's meaning) ----------------------------------------------------------

def test_max_depth_counts_segments(tmp_path):
    lamp_only = scene(tmp_path, lights="", objects=LAMP, depth=1)
    image = render_path(lamp_only, spp=4).image
    assert image.max() == pytest.approx(4.0)            # the lamp, seen directly
    assert np.count_nonzero(image.max(axis=-1)) < image.shape[0] * image.shape[1] / 4
    assert render_path(lamp_only.with_settings(max_depth=0), spp=2).image.max() == 0.0
    direct = render_path(lamp_only.with_settings(max_depth=2), spp=4, aovs=True)
    assert direct.aovs["indirect"].max() < 1e-6
    assert direct.aovs["direct"].max() > 0
    bounce = render_path(lamp_only.with_settings(max_depth=3), spp=4, aovs=True)
    assert bounce.aovs["indirect"].max() > 0


# --- the unit bridge, rendered ----------------------------------------------------------------

def test_point_light_renders_like_the_local_diffuse_term(tmp_path):
    """max_depth 2 (direct light only), physical attenuation, Lambert: the images agree."""
    light = """
[[lights]]
type = "point"
position = [0.5, 2.0, 1.0]
attenuation = "physical"
diffuse = 3
specular = 0
"""
    s = scene(tmp_path, lights=light, depth=2, width=40, height=30)
    s = dataclasses.replace(s.with_settings(spp=16), objects=s.objects[:1])  # the floor: nothing casts a shadow
    diffuse_only = {name: m.with_(ambient=(0, 0, 0), specular=(0, 0, 0)) for name, m in s.materials.items()}
    for obj in s.objects:
        obj.mesh.materials = [diffuse_only[m.name] for m in obj.mesh.materials]
    path_image = render_path(s, spp=64, seed=2).image
    local_image = render_local(s.with_settings(integrator="local")).image
    assert path_image.mean() == pytest.approx(local_image.mean(), rel=0.01)
    lit = local_image.max(axis=-1) > 0.05
    assert np.median(np.abs(path_image[lit] - local_image[lit]) / local_image[lit]) < 0.02


# --- scenes -------------------------------------------------------------------------------------

def test_background_is_seen_but_does_not_light(tmp_path):
    s = scene(tmp_path, lights="", background=0.7)
    image = render_path(s, spp=4).image
    assert image[0, 0, 0] == pytest.approx(0.7)
    floor = s.camera.project(np.array([[0.0, 0.0, 1.5]]))[0]
    assert image[int(floor[1]), int(floor[0])].max() == 0.0


def test_emissive_faces_emit_on_their_front(tmp_path):
    lamp_up = LAMP.replace("rotate = [130, 0, 0]", "rotate = [0, 0, 0]").replace("translate = [0.8, 1.8, -1.0]",
                                                                                  "translate = [0.5, 0.5, 1.5]")
    s = scene(tmp_path, lights="", objects=lamp_up, depth=1)
    assert render_path(s, spp=2).image.max() == pytest.approx(4.0)        # seen from above: its front
    below = scene(tmp_path, lights="", objects=LAMP, depth=1, name="below")
    below = below.with_settings()
    image = render_path(below, spp=2).image
    assert image.max() == pytest.approx(4.0)                               # rotated to face down, seen from below


def test_examples_render(tmp_path):
    for name in ("area_vs_point", "sky_light", "subsurface", "ambient_vs_sky", "ao", "cornell_box"):
        s = load_scene(EXAMPLES / f"{name}.toml")
        small = s.with_settings()
        from inei.api import apply_overrides

        small = apply_overrides(small, width=16, height=12)
        from inei.api import render

        result = render(small, spp=1)
        assert np.all(np.isfinite(result.image)), name
