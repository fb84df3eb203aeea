"""glTF's falloff models against KHR_lights_punctual's formulas, written out again here."""
import math

import numpy as np
import pytest

from inei.lights import PointLight, SpotLight
from inei.lights.falloff import smooth_cone_factor_array, windowed_attenuation_array
from inei.shading import kernels, reference
from inei.materials import Material


def khr_range_attenuation(r, range_):
    """The extension's README: max(min(1 − (r/range)⁴, 1), 0) / r²."""
    return max(min(1.0 - (r / range_) ** 4, 1.0), 0.0) / r ** 2


def khr_spot_attenuation(cos_to_axis, inner, outer):
    """The extension's README: lightAngleScale, lightAngleOffset, saturate, squared."""
    scale = 1.0 / max(0.001, math.cos(inner) - math.cos(outer))
    offset = -math.cos(outer) * scale
    t = min(max(cos_to_axis * scale + offset, 0.0), 1.0)
    return t * t


@pytest.mark.parametrize("r", [0.1, 1.0, 3.0, 7.5, 9.99, 10.0, 12.0])
def test_windowed_inverse_square(r):
    assert windowed_attenuation_array(r, 1 / 10.0) == pytest.approx(khr_range_attenuation(r, 10.0))


def test_no_range_is_the_inverse_square_law():
    r = np.array([0.5, 2.0, 40.0])
    assert np.allclose(windowed_attenuation_array(r, 0.0), 1.0 / r ** 2)


@pytest.mark.parametrize("angle", np.linspace(0.0, 1.2, 13))
def test_smooth_cone(angle):
    inner, outer = 0.2, 1.0
    got = smooth_cone_factor_array(math.cos(angle), math.cos(outer), math.cos(inner))
    assert got == pytest.approx(khr_spot_attenuation(math.cos(angle), inner, outer))


def test_smooth_cone_ends():
    inner, outer = 0.3, 0.6
    cos_inner, cos_outer = math.cos(inner), math.cos(outer)
    assert smooth_cone_factor_array(1.0, cos_outer, cos_inner) == 1.0
    assert smooth_cone_factor_array(math.cos(0.7), cos_outer, cos_inner) == 0.0


def test_the_float32_kernel_follows_the_reference_for_the_gltf_models():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(2000, 3)) * 4
    normals = rng.normal(size=(2000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    lights = [PointLight(position=(0, 0, 3), distance_falloff="windowed", range=5.0),
              SpotLight(position=(1, 0, 3), direction=(0, 0, -1), spot_cutoff=50, cone_falloff="smooth",
                        inner_cone=20, distance_falloff="windowed", range=9.0),
              SpotLight(position=(0, 1, 3), direction=(0, 0.3, -1), spot_cutoff=35, spot_exponent=4)]
    material = Material(specular=0.5, shininess=30)
    eye = np.array([0.0, 0.0, 6.0])
    expected = reference.shade(points, normals, eye, material, lights)
    got = kernels.shade_points(points, normals, np.zeros(len(points), np.int32), np.zeros(len(points), bool), eye,
                               kernels.light_table(lights), kernels.material_table([material]),
                               kernels.ShadingSettings())
    assert np.allclose(got, expected, rtol=1e-4, atol=1e-5)


def test_smooth_cone_needs_inner_below_outer():
    from inei.errors import InputError

    with pytest.raises(InputError, match="inner_cone"):
        SpotLight(spot_cutoff=30, cone_falloff="smooth", inner_cone=30)
