"""Decoding texture pixels: sRGB to linear for colours, data as stored, channels, row order."""
import numpy as np
import pytest

from inei.image import srgb_decode, srgb_encode
from inei.textures import srgb_to_linear, texture_image


def test_srgb_decode_is_the_transfer_function():
    v = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(srgb_to_linear(v), srgb_decode(v), rtol=0, atol=0)
    np.testing.assert_allclose(srgb_to_linear(srgb_encode(v)), v, atol=1e-12)
    assert srgb_to_linear(0.04045) == pytest.approx(0.04045 / 12.92)
    assert srgb_to_linear(0.5) == pytest.approx(((0.5 + 0.055) / 1.055) ** 2.4)


def test_colour_textures_are_decoded_from_srgb_and_data_textures_are_not():
    pixels = np.array([[[0, 128, 255, 128]]], np.uint8)
    colour = texture_image(pixels, "srgb").levels[0][0, 0]
    data = texture_image(pixels, "linear").levels[0][0, 0]
    np.testing.assert_allclose(colour, [0.0, srgb_to_linear(128 / 255), 1.0, 128 / 255], rtol=1e-6)
    np.testing.assert_allclose(data, [0.0, 128 / 255, 1.0, 128 / 255], rtol=1e-6)  # alpha is linear in both


@pytest.mark.parametrize("shape, channels", [((2, 3), 1), ((2, 3, 2), 2), ((2, 3, 3), 3), ((2, 3, 4), 4)])
def test_grey_and_missing_alpha_become_rgba(shape, channels):
    pixels = np.random.default_rng(1).integers(0, 256, shape, dtype=np.uint8)
    image = texture_image(pixels, "linear")
    assert image.channels == channels and image.levels[0].shape == (2, 3, 4)
    stored = pixels.reshape(2, 3, -1)[::-1] / 255  # bottom row first
    level = image.levels[0]
    np.testing.assert_allclose(level[..., 0], stored[..., 0], rtol=1e-6)
    np.testing.assert_allclose(level[..., 1], stored[..., 1 if channels >= 3 else 0], rtol=1e-6)
    np.testing.assert_allclose(level[..., 3], stored[..., -1] if channels in (2, 4) else 1.0, rtol=1e-6)


def test_rows_are_stored_bottom_first_so_t_points_up():
    pixels = np.zeros((2, 1), np.uint8)
    pixels[0, 0] = 255  # the file's top row is white
    assert texture_image(pixels, "linear").levels[0][:, 0, 0].tolist() == [0.0, 1.0]


def test_sixteen_bit_values_use_their_full_range():
    image = texture_image(np.array([[65535, 0]], np.uint16), "linear")
    assert image.levels[0][0, :, 0].tolist() == [1.0, 0.0]


def test_odd_sizes_mipmap_down_to_one_texel():
    image = texture_image(np.full((5, 3), 200, np.uint8), "linear")
    assert [level.shape[:2] for level in image.levels] == [(5, 3), (3, 2), (2, 1), (1, 1)]
    np.testing.assert_allclose(image.levels[-1][0, 0, 0], 200 / 255, rtol=1e-6)


def test_bad_pixel_shapes_are_refused():
    with pytest.raises(ValueError, match="pixels"):
        texture_image(np.zeros((2, 2, 5), np.uint8), "linear")
    with pytest.raises(ValueError, match="colour_space"):
        texture_image(np.zeros((2, 2), np.uint8), "gamma")
