"""A KHR_lights_punctual spot light on a plane, rendered by the local model through an
orthographic camera, against the extension's falloff formula in closed form."""
import math

import numpy as np

from inei.api import render
from inei.camera import Camera
from inei.geometry import primitives
from inei.lights import SpotLight
from inei.materials import Material
from inei.scene.build import RenderSettings, Scene, SceneObject


def test_spot_light_on_a_plane_matches_the_extensions_formula():
    height, inner, outer, range_ = 2.0, math.radians(15), math.radians(35), 4.0
    light = SpotLight(position=(0.0, height, 0.0), direction=(0.0, -1.0, 0.0), spot_cutoff=math.degrees(outer),
                      cone_falloff="smooth", inner_cone=math.degrees(inner), distance_falloff="windowed",
                      range=range_, diffuse=(1.0, 1.0, 1.0), specular=(0.0, 0.0, 0.0))
    plane = primitives.plane(size=(8.0, 8.0))
    material = Material(ambient=0.0, diffuse=1.0, specular=0.0)
    plane.materials = [material]
    size, view_height = 64, 6.0
    camera = Camera(position=(0.0, 5.0, 0.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), width=size, height=size,
                    projection="orthographic", view_height=view_height)
    scene = Scene(camera=camera, settings=RenderSettings(), lights=[light], objects=[SceneObject(plane)])
    image = render(scene).image[..., 0]
    # The orthographic pixel centres on the plane y = 0: x to the right, z down the image.
    centres = ((np.arange(size) + 0.5) / size * 2 - 1) * view_height / 2
    x, z = np.meshgrid(centres, centres)
    r = np.sqrt(x ** 2 + z ** 2 + height ** 2)
    cos_to_axis = height / r                           # −L·L_dir
    N_dot_L = height / r
    d = np.clip(1 - (r / range_) ** 4, 0, 1) / r ** 2
    scale = 1 / max(0.001, math.cos(inner) - math.cos(outer))
    t = np.clip(cos_to_axis * scale - math.cos(outer) * scale, 0, 1)
    expected = N_dot_L * d * t * t
    assert np.allclose(image, expected, atol=2e-5)
    assert expected.max() > 0.1 and (expected == 0).any()   # both the lit cone and the dark outside are seen
