"""The polar lobes match the lecture's closed forms; the figures are written and valid."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from inei.errors import InputError
from inei.figures.lobes import (
    NORMAL_2D,
    blinn_lobe,
    direction_2d,
    half_vector,
    half_vector_lobe,
    highlight_images,
    highlight_shapes,
    incidence_vectors,
    phong_lobe,
    plot_lobes,
    reflect,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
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


def test_plot_lobes_png(tmp_path):
    out = plot_lobes(tmp_path / "lobes.png", shininess=(5, 50), incidence=(0, 45), n_samples=91)
    data = out.read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lobes.png"]  # no temporary left


def test_plot_lobes_svg_is_valid(tmp_path):
    out = plot_lobes(tmp_path / "lobes.svg", shininess=(20,), incidence=(30,), blinn_match="rule", n_samples=91)
    root = ET.parse(out).getroot()
    assert root.tag.endswith("svg")
    assert len(list(root.iter())) > 50


def test_plot_lobes_unknown_format(tmp_path):
    with pytest.raises(InputError):
        plot_lobes(tmp_path / "lobes.jpg")
    assert list(tmp_path.iterdir()) == []


def _half_maximum_extent(term):
    rows, columns = np.nonzero(term >= 0.5 * term.max())
    return rows.max() - rows.min() + 1, columns.max() - columns.min() + 1


def test_highlight_images_plane():
    images = highlight_images(20.0, surface="plane", size=(90, 120))
    assert images.phong.shape == images.blinn.shape == (90, 120)
    assert images.n_blinn == 80.0  # rule by default
    # the mirror direction is seen somewhere: both peaks are near 1
    assert 0.95 < images.phong.max() <= 1.0
    assert 0.95 < images.blinn.max() <= 1.0
    # Blinn's highlight is stretched toward the viewer (taller than wide), Phong's is not
    blinn_height, blinn_width = _half_maximum_extent(images.blinn)
    phong_height, phong_width = _half_maximum_extent(images.phong)
    assert blinn_height / blinn_width > 2.0
    assert phong_height / phong_width < 1.5
    assert blinn_height / blinn_width > 2 * (phong_height / phong_width)


def test_highlight_images_sphere():
    images = highlight_images(10.0, surface="sphere", blinn_match=None, size=(60, 80))
    assert images.mask.any() and not images.mask.all()
    assert images.n_blinn == 10.0
    for term in (images.phong, images.blinn, images.diffuse):
        assert np.all(term[~images.mask] == 0.0)
        assert np.all((term >= 0.0) & (term <= 1.0))


def test_highlight_images_bad_surface():
    with pytest.raises(InputError):
        highlight_images(surface="torus")


def test_highlight_shapes_writes_png(tmp_path):
    out = highlight_shapes(tmp_path / "highlights.png", 20.0, size=(45, 60))
    assert out.read_bytes().startswith(PNG_SIGNATURE)
