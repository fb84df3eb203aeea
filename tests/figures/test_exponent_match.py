"""Blinn's exponent matched to Phong's: the 4n rule, the L2 fit, and its figure."""
import xml.etree.ElementTree as ET

import pytest

from inei.errors import InputError
from inei.figures.lobes import blinn_exponent_for_phong, lobe_mismatch, plot_exponent_match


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


@pytest.mark.slow
def test_plot_exponent_match(tmp_path):
    out = plot_exponent_match(tmp_path / "match.svg", shininess=(5, 50), ratio_incidence=(0, 60),
                              ratio_shininess=(2, 20, 200))
    assert ET.parse(out).getroot().tag.endswith("svg")
    png = plot_exponent_match(tmp_path / "match.png", shininess=(10,), ratio_incidence=(30,), ratio_shininess=(10,))
    assert png.read_bytes().startswith(b"\x89PNG")
