"""The path, Whitted and AO integrators: API, determinism, budgets, terms, depth and the local model."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numba
import numpy as np
import pytest

from inei import load_scene
from inei.errors import InputError
from inei.integrators import progressive
from inei.integrators.ao import render_ao
from inei.integrators.local import render_local
from inei.integrators.path import AOV_NAMES, render_path
from inei.integrators.whitted import render_whitted

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

ROOM = """
[camera]
position = [0, 1.2, 4]
look_at = [0, 0.5, 0]
fov = 40
resolution = [{width}, {height}]

[render]
integrator = "path"
max_depth = {depth}
background = {background}

[materials.floor]
ambient = 0.1
diffuse = 0.6

[materials.ball]
ambient = 0.1
diffuse = [0.7, 0.3, 0.2]
specular = 0.4
shininess = 20

[materials.lamp]
diffuse = 0
emission = 4

{lights}

[[objects]]
primitive = "plane"
size = [6, 6]
material = "floor"

[[objects]]
primitive = "sphere"
radius = 0.5
translate = [0, 0.5, 0]
material = "ball"
{objects}
"""

LAMP = """
[[objects]]
primitive = "plane"
size = [1, 1]
rotate = [130, 0, 0]
translate = [0.8, 1.8, -1.0]
material = "lamp"
"""

POINT = """
[[lights]]
type = "point"
position = [1, 2.5, 1.5]
attenuation = "physical"
diffuse = 6
specular = 6
ambient = 0.2
"""


def scene(tmp_path, *, lights=POINT, objects="", depth=8, width=32, height=24, background=0.0, name="scene"):
    path = tmp_path / f"{name}.toml"
    path.write_text(ROOM.format(lights=lights, objects=objects, depth=depth, width=width, height=height,
                                background=background))
    return load_scene(path)


# --- API, determinism, budgets ----------------------------------------------------------------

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
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        single = render_path(s, spp=6, seed=1).image
    finally:
        numba.set_num_threads(threads)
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


def test_all_three_integrators_return_the_same_kind_of_result(tmp_path):
    s = scene(tmp_path)
    for render in (render_path, render_whitted, render_ao):
        result = render(s, spp=2, aovs=True)
        assert result.image.shape == (24, 32, 3) and result.image.dtype == np.float32
        assert result.spp == 2 and np.all(np.isfinite(result.image))
        assert all(v.dtype == np.float32 and v.shape[:2] == (24, 32) for v in result.aovs.values())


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


# --- Whitted -----------------------------------------------------------------------------------

def test_whitted_shading_equals_the_reference_where_nothing_shadows():
    """The compiled local terms against inei.shading.shade at random points on a plane."""
    from inei.materials import pack_materials
    from inei.integrators.kernels import BVHTracer, new_scratch
    from inei.integrators.whitted import local_shading
    from inei.geometry.bvh import BVH
    from inei.lights import DirectionalLight, PointLight, SpotLight, pack_lights
    from inei.materials import Material
    from inei.shading import shade

    rng = np.random.default_rng(0)
    lights = [PointLight(position=(0.5, 2, 1), attenuation=(0.2, 0.1, 0.05), ambient=0.1, diffuse=(1, 0.8, 0.6),
                         specular=0.7),
              SpotLight(position=(-1, 3, 0.5), direction=(0.3, -1, 0), spot_exponent=4, spot_cutoff=40,
                        ambient=(0.05, 0.1, 0.0), diffuse=0.9, specular=0.5),
              DirectionalLight(direction=(0.2, -1, -0.3), diffuse=0.4, specular=0.3)]
    empty = BVH.build(np.zeros((0, 3)), np.zeros((0, 3), int))
    tracer = BVHTracer(*empty.arrays)
    stack, words, floats = new_scratch()
    for model in ("phong", "blinn"):
        material = Material(ambient=(0.2, 0.1, 0.3), diffuse=(0.6, 0.5, 0.4), specular=(0.5, 0.6, 0.7),
                            shininess=12, emission=(0.05, 0.0, 0.02), specular_model=model)
        mats = pack_materials([material])
        for _ in range(20):
            point = np.array([rng.uniform(-2, 2), 0.0, rng.uniform(-2, 2)])
            normal = np.array([0.0, 1.0, 0.0])
            eye = np.array([rng.uniform(-3, 3), rng.uniform(0.5, 3), rng.uniform(1, 4)])
            to_eye = (eye - point) / np.linalg.norm(eye - point)
            ours = local_shading(tracer, pack_lights(lights), mats, 0, tuple(point), tuple(normal), tuple(normal),
                                 tuple(to_eye), (0.1, 0.1, 0.1), 1e-5, stack, words, floats)
            expected = shade(point, normal, eye, material, lights, global_ambient=(0.1, 0.1, 0.1))
            np.testing.assert_allclose(ours, expected, rtol=1e-10, atol=1e-12)


def test_whitted_casts_hard_shadows(tmp_path):
    light = """
[[lights]]
type = "point"
position = [0, 3, 0]
attenuation = "constant"
ambient = 0.25
diffuse = 1
specular = 0
"""
    s = scene(tmp_path, lights=light, width=48, height=36)
    s = s.with_settings(integrator="whitted", global_ambient=0.0)
    image = render_whitted(s, spp=4).image
    local = render_local(s.with_settings(integrator="local", spp=4)).image
    # Straight under the ball the floor only gets the ambient term K_amb L_amb = 0.1 × 0.25
    shadow = s.camera.project(np.array([[0.0, 0.0, 0.52]]))[0]  # floor just in front of the ball, in its shadow
    x, y = int(shadow[0]), int(shadow[1])
    assert image[y, x, 0] == pytest.approx(0.025, abs=1e-6)
    assert local[y, x, 0] > 0.3
    # Where nothing is in the way, Whitted is the local model
    far = s.camera.project(np.array([[1.0, 0.0, 1.8]]))[0]
    assert image[int(far[1]), int(far[0])] == pytest.approx(local[int(far[1]), int(far[0])], rel=0.05)


def test_whitted_mirror_and_glass(tmp_path):
    mirror = """
[materials.mirror]
ambient = 0
diffuse = 0
mirror = 0.9

[materials.glass]
ambient = 0
diffuse = 0
transmission = 1
ior = 1.5

[[objects]]
primitive = "box"
size = [0.1, 1.5, 2]
translate = [1.5, 0.75, 0]
material = "mirror"

[[objects]]
primitive = "sphere"
radius = 0.3
translate = [-0.8, 0.3, 0.8]
material = "glass"
"""
    s = scene(tmp_path, objects=mirror, width=48, height=36).with_settings(integrator="whitted")
    result = render_whitted(s, spp=2, aovs=True)
    t = result.aovs
    np.testing.assert_allclose(t["local"] + t["reflection"] + t["refraction"], result.image, rtol=1e-5, atol=1e-6)
    assert t["reflection"].max() > 0.05 and t["refraction"].max() > 0.05
    flat = render_whitted(s.with_settings(max_depth=0), spp=2, aovs=True)
    assert flat.aovs["reflection"].max() == 0 and flat.aovs["refraction"].max() == 0


# --- ambient occlusion --------------------------------------------------------------------------

def test_ambient_occlusion(tmp_path):
    s = scene(tmp_path, width=48, height=36).with_settings(ao_distance=0.5, background=(0.3, 0.3, 0.3))
    image = render_ao(s, spp=64).image
    assert np.all(image <= 1.0) and np.all(image >= 0.0)
    open_floor = s.camera.project(np.array([[1.2, 0.0, 1.0]]))[0]  # 1.5 from the ball, inside the frame
    assert image[int(open_floor[1]), int(open_floor[0]), 0] == 1.0
    contact = s.camera.project(np.array([[0.0, 0.0, 0.45]]))[0]
    assert image[int(contact[1]), int(contact[0]), 0] < 0.7
    assert image[0, 0, 0] == pytest.approx(0.3)          # sky: the background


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


def test_subsurface_needs_a_closed_mesh(tmp_path):
    open_plane = """
[materials.wax]
ior = 1.4
subsurface = { albedo = 0.9, mean_free_path = 0.1 }

[[objects]]
primitive = "plane"
size = [1, 1]
translate = [0, 1, 0]
material = "wax"
"""
    with pytest.raises(InputError) as error:
        scene(tmp_path, objects=open_plane)                  # refused when the file is loaded
    assert "closed" in error.value.problem and error.value.field == "objects[2]"
    assert error.value.file.endswith("scene.toml")


def test_examples_render(tmp_path):
    for name in ("area_vs_point", "sky_light", "subsurface", "ambient_vs_sky", "ao", "cornell_box"):
        s = load_scene(EXAMPLES / f"{name}.toml")
        small = s.with_settings()
        from inei.api import apply_overrides

        small = apply_overrides(small, width=16, height=12)
        from inei.api import render

        result = render(small, spp=1)
        assert np.all(np.isfinite(result.image)), name
