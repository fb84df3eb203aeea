"""The lobes in the plane of incidence match the lecture's closed forms; Blinn's exponent matched to Phong's."""
import math

import numpy as np
import pytest

from inei.errors import InputError
from inei.shading.lobes import (
    NORMAL_2D,
    blinn_exponent_for_phong,
    blinn_lobe,
    direction_2d,
    half_vector,
    half_vector_lobe,
    incidence_vectors,
    lobe_mismatch,
    phong_lobe,
    reflect,
)

INCIDENCES = (0.0, 30.0, 60.0, 89.0)
SHININESS = (1.0, 5.0, 20.0, 100.0)


def sample_index(angles, degrees):
    index = int(np.argmin(np.abs(angles - math.radians(degrees))))
    assert math.isclose(angles[index], math.radians(degrees), abs_tol=1e-12)
    return index


def test_reflection_is_the_lecture_mirror():
    L, R = incidence_vectors(30.0)
    np.testing.assert_allclose(L, [-0.5, math.sqrt(3) / 2])
    np.testing.assert_allclose(R, [0.5, math.sqrt(3) / 2])
    np.testing.assert_allclose(reflect(L, NORMAL_2D), 2 * (L @ NORMAL_2D) * NORMAL_2D - L)


@pytest.mark.parametrize("theta_in", INCIDENCES)
@pytest.mark.parametrize("n", SHININESS)
def test_phong_lobe_is_cos_n_of_angle_from_R(theta_in, n):
    angles, radii = phong_lobe(theta_in, n, 361)
    assert angles.shape == radii.shape == (361,)
    assert angles[0] == -math.pi / 2 and angles[-1] == math.pi / 2
    angle_from_R = angles - math.radians(theta_in)
    np.testing.assert_allclose(radii, np.maximum(np.cos(angle_from_R), 0.0) ** n, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n", SHININESS)
def test_phong_peak_at_R_and_value_at_known_angles(n):
    angles, radii = phong_lobe(30.0, n, 361)  # half a degree apart
    assert radii[sample_index(angles, 30.0)] == pytest.approx(1.0, abs=1e-14)
    assert radii.max() == pytest.approx(1.0, abs=1e-14)
    for away in (10.0, 25.0, 45.0):  # angle a from R: cos(a)^n
        assert radii[sample_index(angles, 30.0 + away)] == pytest.approx(math.cos(math.radians(away)) ** n, rel=1e-12)
        assert radii[sample_index(angles, 30.0 - away)] == pytest.approx(math.cos(math.radians(away)) ** n, rel=1e-12)
    # more than 90° from R (V at -70°, R at 30°): clamped to 0
    assert radii[sample_index(angles, -70.0)] == 0.0


@pytest.mark.parametrize("theta_in", INCIDENCES)
@pytest.mark.parametrize("n", SHININESS)
def test_blinn_lobe_is_cos_n_of_half_angle(theta_in, n):
    # In the plane H is halfway between L (at -theta_in) and V (at phi): N·H = cos((phi - theta_in) / 2)
    angles, radii = blinn_lobe(theta_in, n, 361)
    expected = np.cos((angles - math.radians(theta_in)) / 2.0) ** n
    np.testing.assert_allclose(radii, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n", SHININESS)
def test_blinn_at_V_equal_L_and_at_R(n):
    angles, radii = blinn_lobe(40.0, n, 361)
    # V = L: H = L, so N·H = cos(theta_in)
    assert radii[sample_index(angles, -40.0)] == pytest.approx(math.cos(math.radians(40.0)) ** n, rel=1e-12)
    # V = R: H = N, the peak
    assert radii[sample_index(angles, 40.0)] == pytest.approx(1.0, abs=1e-14)


def test_blinn_from_vectors_matches_formula():
    L = direction_2d(-math.radians(25.0))
    V = direction_2d(np.radians([-80.0, 0.0, 35.0]))
    H = half_vector(L, V, NORMAL_2D)
    expected = (L + V) / np.linalg.norm(L + V, axis=-1, keepdims=True)
    np.testing.assert_allclose(H, expected)
    np.testing.assert_allclose(np.linalg.norm(H, axis=-1), 1.0)


def test_grazing_half_vector_is_finite():
    angles, radii = blinn_lobe(90.0, 10.0, 181)
    assert np.all(np.isfinite(radii))
    assert radii[-1] == pytest.approx(1.0)  # V = R, grazing


def test_half_vector_lobe_is_cos_n_around_N():
    angles, radii = half_vector_lobe(8.0, 181)
    np.testing.assert_allclose(radii, np.cos(angles).clip(0.0) ** 8.0, atol=1e-15)


def test_zero_shininess_is_constant():
    for lobe in (phong_lobe(30.0, 0.0, 11), blinn_lobe(30.0, 0.0, 11)):
        np.testing.assert_array_equal(lobe.radii, 1.0)


@pytest.mark.parametrize("arguments,field", [
    ((-1.0, 5.0, 10), "theta_in_deg"),
    ((91.0, 5.0, 10), "theta_in_deg"),
    ((30.0, -1.0, 10), "shininess"),
    ((30.0, math.inf, 10), "shininess"),
    ((30.0, 5.0, 1), "n_samples"),
])
def test_bad_lobe_arguments(arguments, field):
    for lobe in (phong_lobe, blinn_lobe):
        with pytest.raises(InputError) as caught:
            lobe(*arguments)
        assert caught.value.field == field


# --- Blinn's exponent matched to Phong's: the 4n rule and the L2 fit ------------------------

@pytest.mark.parametrize("n", [0.0, 1.0, 12.5, 100.0])
def test_rule_is_four_times(n):
    assert blinn_exponent_for_phong(n, "rule") == 4.0 * n


@pytest.mark.parametrize("n", [20.0, 50.0])
@pytest.mark.parametrize("theta_in", [0.0, 30.0, 45.0])
def test_fit_is_near_four_n(n, theta_in):
    fitted = blinn_exponent_for_phong(n, "fit", theta_in_deg=theta_in)
    assert fitted == pytest.approx(4.0 * n, rel=0.05)


@pytest.mark.parametrize("n,theta_in", [(5.0, 30.0), (20.0, 30.0), (100.0, 60.0)])
def test_fit_minimises_the_mismatch(n, theta_in):
    fitted = blinn_exponent_for_phong(n, "fit", theta_in_deg=theta_in)
    best = lobe_mismatch(n, fitted, theta_in)
    for factor in (0.99, 1.01, 0.9, 1.1):
        assert lobe_mismatch(n, fitted * factor, theta_in) > best
    assert best < lobe_mismatch(n, 4.0 * n, theta_in)  # the fit beats the rule


def test_mismatch_is_zero_for_identical_lobes():
    # at normal incidence and shininess 0 both lobes are the constant 1
    assert lobe_mismatch(0.0, 0.0, 0.0) == 0.0
    assert blinn_exponent_for_phong(0.0, "fit") == 0.0


def test_bad_method():
    with pytest.raises(InputError) as caught:
        blinn_exponent_for_phong(10.0, "exact")
    assert caught.value.field == "method"
