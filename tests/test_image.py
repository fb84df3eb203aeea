"""The 8-bit encoding of linear images: the sRGB transfer function, clipping and rounding."""
import numpy as np
import pytest

from inei.image import encode_8bit, srgb_decode, srgb_encode


@pytest.mark.parametrize("encoding", ["clamp", "srgb"])
def test_values_outside_unit_interval_clip(encoding):
    values = np.array([[[-0.5, 0.0, 1.0], [1.0001, 7.0, np.inf], [np.nan, -np.inf, 0.0]]])
    np.testing.assert_array_equal(encode_8bit(values, encoding), [[[0, 0, 255], [255, 255, 255], [0, 0, 0]]])


def test_srgb_transfer_function():
    # IEC 61966-2-1: linear segment below 0.0031308, power segment above; continuous
    assert srgb_encode(0.002) == pytest.approx(12.92 * 0.002)
    assert srgb_encode(0.5) == pytest.approx(1.055 * 0.5 ** (1 / 2.4) - 0.055)
    assert srgb_encode(0.0031308) == pytest.approx(0.04045, abs=1e-5)
    x = np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(srgb_decode(srgb_encode(x)), x, atol=1e-12)


def test_clamp_rounds_half_up():
    np.testing.assert_array_equal(encode_8bit(np.array([0.5 / 255, 1.5 / 255, 2.5 / 255]), "clamp"), [1, 2, 3])


def test_unknown_encoding():
    with pytest.raises(ValueError):
        encode_8bit(np.zeros((2, 2)), "gamma")


# --- exposure and tone curves --------------------------------------------------------------

from inei.image import TONEMAPS, aces, reinhard, tonemap, uniform_extreme  # noqa: E402


def test_clamp_without_exposure_is_the_identity():
    values = np.array([[[0.25, 1.5, 7.0]]])
    np.testing.assert_array_equal(tonemap(values, "clamp", 0.0), values)


def test_exposure_is_in_stops():
    values = np.array([[[0.1, 0.2, 0.4]]])
    np.testing.assert_allclose(tonemap(values, "clamp", 1.0), 2 * values)
    np.testing.assert_allclose(tonemap(values, "clamp", -2.0), values / 4)


def test_reinhard_is_x_over_one_plus_x():
    x = np.array([0.0, 0.5, 1.0, 3.0, 1e6])
    np.testing.assert_allclose(reinhard(x), x / (1 + x))
    assert reinhard(np.array([1e12]))[0] < 1.0


def test_aces_fit_values_and_shape():
    # Narkowicz's curve: f(1) = (2.51 + 0.03) / (2.43 + 0.59 + 0.14); f(0) = 0; monotone; saturates at 1
    assert aces(np.array([1.0]))[0] == pytest.approx(2.54 / 3.16)
    assert aces(np.array([0.0]))[0] == 0.0
    x = np.linspace(0, 20, 2001)
    y = aces(x)
    assert np.all(np.diff(y) >= 0) and y[-1] == pytest.approx(1.0, abs=0.01) and y.max() <= 1.0


@pytest.mark.parametrize("operator", TONEMAPS)
def test_every_tone_curve_keeps_alpha_and_order(operator):
    rgba = np.array([[[0.1, 0.5, 4.0, 0.3]]])
    mapped = tonemap(rgba, operator, 0.5)
    assert mapped[0, 0, 3] == 0.3 and mapped[0, 0, 0] < mapped[0, 0, 1] < mapped[0, 0, 2]


def test_unknown_tone_curve():
    with pytest.raises(ValueError, match="tonemap"):
        tonemap(np.zeros((1, 1, 3)), "filmic")


def test_uniform_extremes():
    assert uniform_extreme(np.zeros((2, 2, 3)), 255) == "all black"
    assert uniform_extreme(np.full((2, 2, 3), 255), 255) == "all clamped"
    assert uniform_extreme(np.array([0, 255]), 255) is None
    assert uniform_extreme(np.full((2, 2), 1e9), np.inf) is None        # float files are never clamped
