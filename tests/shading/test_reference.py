"""Closed-form and property tests of the reference shading functions."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

import inei
from inei.shading import reference as ref

UP = np.array([0.0, 0.0, 1.0])


def unit(*v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def test_diffuse_at_sixty_degrees_is_half():
    L = unit(math.sin(math.radians(60)), 0, math.cos(math.radians(60)))
    K_diff, L_diff = np.array([0.8, 0.4, 0.2]), np.array([1.0, 0.5, 0.25])
    np.testing.assert_allclose(ref.diffuse(UP, L, K_diff, L_diff), 0.5 * K_diff * L_diff)


def test_diffuse_is_zero_behind_the_surface():
    np.testing.assert_array_equal(ref.diffuse(UP, unit(1, 0, -1), 1.0, np.ones(3)), np.zeros(3))


def test_reflection_formula():
    L = unit(1, 0, 1)
    np.testing.assert_allclose(ref.reflect(L, UP), unit(-1, 0, 1))


@pytest.mark.parametrize("shininess", [1, 7.5, 100])
def test_phong_specular_where_R_equals_V_is_full(shininess):
    L = unit(1, 2, 3)
    V = ref.reflect(L, UP)
    K_spec, L_spec = np.array([0.9, 0.5, 0.1]), np.array([1.0, 0.8, 0.6])
    np.testing.assert_allclose(ref.phong_specular(UP, L, V, K_spec, L_spec, shininess), K_spec * L_spec)


def test_phong_specular_is_cos_to_the_power():
    L = unit(1, 0, 1)
    angle = math.radians(20)
    R = ref.reflect(L, UP)  # (-1, 0, 1)/√2 at 45° from N; rotate 20° further about y
    V = np.array([R[0] * math.cos(angle) - R[2] * math.sin(angle), 0, R[0] * math.sin(angle) + R[2] * math.cos(angle)])
    np.testing.assert_allclose(ref.phong_specular(UP, L, V, 1.0, np.ones(3), 8), math.cos(angle) ** 8 * np.ones(3))


def test_blinn_specular_uses_the_half_vector():
    L, V = unit(1, 0, 1), unit(0, 0, 1)
    H = unit(1, 0, 1 + math.sqrt(2))
    np.testing.assert_allclose(ref.half_vector(L, V), H)
    np.testing.assert_allclose(ref.blinn_specular(UP, L, V, 1.0, np.ones(3), 10), (H @ UP) ** 10 * np.ones(3))


def test_phong_equals_blinn_where_L_V_and_N_coincide():
    for shininess in (0, 1, 33):
        np.testing.assert_allclose(ref.phong_specular(UP, UP, UP, 0.7, np.ones(3), shininess),
                                   ref.blinn_specular(UP, UP, UP, 0.7, np.ones(3), shininess))


def test_ambient_and_global_ambient_are_per_channel_products():
    K_amb, L = np.array([0.2, 0.4, 0.6]), np.array([0.5, 1.0, 0.0])
    np.testing.assert_allclose(ref.ambient(K_amb, L), [0.1, 0.4, 0.0])
    np.testing.assert_allclose(ref.global_ambient(L, K_amb), [0.1, 0.4, 0.0])


@pytest.mark.parametrize("preset, expected", [("constant", 1.0), ("inverse", 0.5), ("physical", 0.25)])
def test_attenuation_presets_at_distance_two(preset, expected):
    assert ref.distance_attenuation(2.0, inei.ATTENUATION_PRESETS[preset]) == pytest.approx(expected)


def test_attenuation_general_quadratic():
    assert ref.distance_attenuation(3.0, (1, 2, 0.5)) == pytest.approx(1 / (1 + 6 + 4.5))


def test_spot_factor_inside_at_and_beyond_the_cutoff():
    axis = np.array([0.0, 0.0, -1.0])
    cutoff = math.radians(30)
    cos_cutoff = math.cos(cutoff)

    def to_light(angle):  # L for a point seen at ``angle`` from the spot axis
        return -np.array([math.sin(angle), 0.0, -math.cos(angle)])

    assert ref.spot_factor(to_light(0.0), axis, 4, cos_cutoff) == pytest.approx(1.0)
    assert ref.spot_factor(to_light(math.radians(20)), axis, 4, cos_cutoff) == pytest.approx(math.cos(math.radians(20)) ** 4)
    at_edge = ref.spot_factor(to_light(cutoff), axis, 4, cos_cutoff + 1e-12)
    assert at_edge == 0.0 or at_edge == pytest.approx(cos_cutoff ** 4)
    assert ref.spot_factor(to_light(cutoff - 1e-9), axis, 4, cos_cutoff) == pytest.approx(cos_cutoff ** 4)
    assert ref.spot_factor(to_light(math.radians(31)), axis, 4, cos_cutoff) == 0.0
    assert ref.spot_factor(to_light(math.radians(120)), axis, 2, -1.0) == 0.0  # behind the spot, no cone


def test_whole_equation_lecture_convention():
    material = inei.Material(ambient=(0.2, 0.2, 0.2), diffuse=(0.5, 0.5, 0.5), specular=(0.3, 0.3, 0.3),
                             shininess=10, emission=(0.01, 0.02, 0.03))
    light = inei.PointLight(position=(0, 0, 2), attenuation="physical", ambient=(0.1, 0.1, 0.1))
    point, normal, eye = np.zeros(3), UP, np.array([0, 0, 5.0])
    # L = V = N: N·L = 1, N·H = 1, d = 1/4, C_spot = 1
    expected = 0.5 * 0.2 + np.array([0.01, 0.02, 0.03]) + (0.2 * 0.1 + 0.25 * (0.5 + 0.3))
    np.testing.assert_allclose(ref.shade(point, normal, eye, material, [light], global_ambient=(0.5, 0.5, 0.5)),
                               expected)


def test_opengl_convention_attenuates_ambient_and_clamps():
    material = inei.Material(ambient=(1, 1, 1), diffuse=(0, 0, 0))
    light = inei.PointLight(position=(0, 0, 2), attenuation="physical", ambient=(1, 1, 1))
    args = (np.zeros(3), UP, np.array([0, 0, 5.0]), material, [light])
    np.testing.assert_allclose(ref.shade(*args), 1.0)                              # C_spot I_amb
    np.testing.assert_allclose(ref.shade(*args, convention="opengl"), 0.25)        # d C_spot I_amb
    bright = inei.PointLight(position=(0, 0, 2), diffuse=(5, 5, 5))
    assert ref.shade(np.zeros(3), UP, (0, 0, 5), inei.Material(), [bright], convention="opengl").max() == 1.0


def test_opengl_f_rule_removes_specular_when_the_light_is_behind():
    material = inei.Material(diffuse=(0, 0, 0), ambient=(0, 0, 0), specular=(1, 1, 1), shininess=1)
    light = inei.DirectionalLight(direction=unit(-1, 0, 1))  # L = (1, 0, -1)/√2, behind the surface
    V = UP
    lecture = ref.shade(np.zeros(3), UP, V * 5, material, [light])
    opengl = ref.shade(np.zeros(3), UP, V * 5, material, [light], convention="opengl")
    assert lecture.max() > 0  # the lecture's literal max(N·H, 0)^K_shi
    assert opengl.max() == 0


def test_separate_specular_clamps_each_colour_first():
    material = inei.Material(ambient=(0, 0, 0), diffuse=(2, 2, 2), specular=(0.5, 0.5, 0.5), shininess=1)
    light = inei.DirectionalLight(direction=(0, 0, -1))
    args = (np.zeros(3), UP, (0, 0, 5), material, [light])
    t = ref.terms(*args, convention="opengl", separate_specular=True)
    np.testing.assert_allclose(t.total(), 1.0)
    np.testing.assert_allclose(ref.shade(*args, convention="opengl", clamp=False), 2.5)


def test_non_local_viewer_uses_the_viewer_direction():
    material = inei.Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=5)
    light = inei.DirectionalLight(direction=(0, 0, -1))
    far_point = np.array([3.0, 0.0, 0.0])
    local = ref.shade(far_point, UP, (0, 0, 1), material, [light])
    distant = ref.shade(far_point, UP, (0, 0, 1), material, [light], local_viewer=False, viewer_direction=UP)
    np.testing.assert_allclose(distant, 1.0)
    assert local.max() < 0.5


def test_two_sided_lights_back_faces_with_the_back_material():
    back = inei.Material(ambient=(0, 0, 0), diffuse=(0, 1, 0))
    material = inei.Material(ambient=(0, 0, 0), diffuse=(1, 0, 0), back=back)
    light = inei.DirectionalLight(direction=(0, 0, 1))  # shines onto the back (−z side)
    colour = ref.shade(np.zeros(3), UP, (0, 0, -5), material, [light], two_sided=True)
    np.testing.assert_allclose(colour, [0, 1, 0])
    one_sided = ref.shade(np.zeros(3), UP, (0, 0, -5), material, [light])
    np.testing.assert_allclose(one_sided, 0)


def test_terms_add_up_to_the_total():
    rng = np.random.default_rng(1)
    points, normals = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    lights = [inei.PointLight(position=(1, 2, 3), attenuation=(1, 0.1, 0.01), ambient=(0.1, 0.2, 0.3)),
              inei.SpotLight(position=(0, 3, 0), direction=(0, -1, 0), spot_exponent=3, spot_cutoff=50),
              inei.DirectionalLight(direction=(1, -1, 0))]
    material = inei.Material(specular=(0.5, 0.5, 0.5), shininess=12, emission=(0.1, 0, 0))
    t = ref.terms(points, normals, (0, 0, 6), material, lights, global_ambient=(0.1, 0.1, 0.1))
    total = t.emission + t.global_ambient + sum(
        lt.spot[:, None] * (lt.ambient + lt.attenuation[:, None] * (lt.diffuse + lt.specular)) for lt in t.lights)
    np.testing.assert_allclose(t.total(), total)


finite = st.floats(-10, 10, allow_nan=False)
vectors = arrays(np.float64, (3,), elements=finite)
colours = arrays(np.float64, (3,), elements=st.floats(0, 4, allow_nan=False))


@st.composite
def lights(draw):
    kind = draw(st.sampled_from(["directional", "point", "spot"]))
    common = dict(ambient=draw(colours), diffuse=draw(colours), specular=draw(colours))
    direction = draw(vectors.filter(lambda v: np.linalg.norm(v) > 1e-3))
    attenuation = draw(arrays(np.float64, (3,), elements=st.floats(0, 3)).filter(lambda a: a.sum() > 0))
    if kind == "directional":
        return inei.DirectionalLight(direction=direction, **common)
    position = draw(vectors)
    if kind == "point":
        return inei.PointLight(position=position, attenuation=attenuation, **common)
    cutoff = draw(st.one_of(st.floats(0, 90), st.just(180.0)))
    return inei.SpotLight(position=position, direction=direction, spot_exponent=draw(st.floats(0, 128)),
                          spot_cutoff=cutoff, attenuation=attenuation, **common)


@st.composite
def materials(draw):
    return inei.Material(ambient=draw(colours), diffuse=draw(colours), specular=draw(colours),
                         shininess=draw(st.floats(0, 256)), emission=draw(colours))


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(point=vectors, normal=vectors, eye=vectors, material=materials(), light_list=st.lists(lights(), max_size=4),
       specular=st.sampled_from(["blinn", "phong"]), convention=st.sampled_from(["lecture", "opengl"]),
       local_viewer=st.booleans(), two_sided=st.booleans())
def test_never_negative_or_nan(point, normal, eye, material, light_list, specular, convention, local_viewer, two_sided):
    """Degenerate geometry included: zero normals, the eye or a light at the point."""
    colour = ref.shade(point, normal, eye, material, light_list, specular=specular, convention=convention,
                       local_viewer=local_viewer, viewer_direction=(0, 0, 1), two_sided=two_sided,
                       global_ambient=(0.1, 0.1, 0.1))
    assert np.all(np.isfinite(colour)) and np.all(colour >= 0)


@settings(max_examples=60, deadline=None)
@given(material=materials(), light_list=st.lists(lights(), min_size=1, max_size=3))
def test_degenerate_point_at_light_and_eye(material, light_list):
    position = np.asarray(getattr(light_list[0], "position", (0.0, 0.0, 0.0)))
    colour = ref.shade(position, np.zeros(3), position, material, light_list)
    assert np.all(np.isfinite(colour)) and np.all(colour >= 0)


@settings(max_examples=100, deadline=None)
@given(normal=vectors.filter(lambda v: np.linalg.norm(v) > 1e-3), shininess=st.floats(0, 200))
def test_phong_equals_blinn_when_light_and_eye_lie_along_the_normal(normal, shininess):
    N = normal / np.linalg.norm(normal)
    material = inei.Material(specular=(0.7, 0.7, 0.7), shininess=shininess)
    light = inei.DirectionalLight(direction=-N)
    args = (np.zeros(3), N, 5 * N, material, [light])
    np.testing.assert_allclose(ref.shade(*args, specular="phong"), ref.shade(*args, specular="blinn"), rtol=1e-9, atol=1e-12)
