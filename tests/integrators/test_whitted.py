"""Whitted: the compiled local terms, hard shadows, mirror and glass."""
from __future__ import annotations

import numpy as np
import pytest

from inei.integrators.local import render_local
from inei.integrators.whitted import render_whitted
from tests.integrators.room import scene


def test_whitted_shading_equals_the_reference_where_nothing_shadows():
    """The compiled local terms against inei.shading.shade at random points on a plane."""
    from inei.materials import pack_materials
    from inei.integrators.kernels import BVHTracer, new_scratch
    from inei.integrators.tiles import SceneArrays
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
    rays = new_scratch()
    for model in ("phong", "blinn"):
        material = Material(ambient=(0.2, 0.1, 0.3), diffuse=(0.6, 0.5, 0.4), specular=(0.5, 0.6, 0.7),
                            shininess=12, emission=(0.05, 0.0, 0.02), specular_model=model)
        mats = pack_materials([material])
        for _ in range(20):
            point = np.array([rng.uniform(-2, 2), 0.0, rng.uniform(-2, 2)])
            normal = np.array([0.0, 1.0, 0.0])
            eye = np.array([rng.uniform(-3, 3), rng.uniform(0.5, 3), rng.uniform(1, 4)])
            to_eye = (eye - point) / np.linalg.norm(eye - point)
            scene = SceneArrays(tracer, empty.arrays.triangles, None, mats, pack_lights(lights), None, 1e-5)
            ours = local_shading(scene, 0, tuple(point), tuple(normal), tuple(normal), tuple(to_eye), (0.1, 0.1, 0.1),
                                 rays)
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
