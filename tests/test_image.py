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
