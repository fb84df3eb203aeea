"""What a page paints: the 8-bit values of the PNG, heat maps with their colour bar, split views."""
import numpy as np

from inei.image import encode_8bit
from inei.web.frames import colour_view, heat_view, split


def test_the_clamp_view_is_the_pngs_encoding_value_for_value():
    rng = np.random.default_rng(7)
    halfway = (np.arange(255) + 0.5) / 255       # where rounding changes: the worst case for a faster formula
    values = np.concatenate([rng.uniform(-0.5, 1.5, 30_000), halfway, np.nextafter(halfway, 0), np.arange(256) / 255,
                             [np.nan, np.inf, -np.inf]])
    image = values[: len(values) // 3 * 3].astype(np.float32).reshape(-1, 1, 3)
    assert np.array_equal(colour_view(image, "clamp"), encode_8bit(image, "clamp"))
    assert np.array_equal(colour_view(image, "srgb"), encode_8bit(image, "srgb"))


def test_a_heat_map_spans_zero_to_the_largest_value_or_one():
    values = np.array([[0.0, 0.5], [2.0, np.nan]])
    pixels, bar = heat_view(values)
    assert bar["high"] == 2.0 and len(bar["colours"]) == 9
    assert tuple(pixels[1, 0]) == tuple(int(bar["colours"][-1][i:i + 2], 16) for i in (1, 3, 5))
    assert tuple(pixels[0, 0]) == tuple(pixels[1, 1])          # NaN shows as the lowest value
    assert heat_view(np.full((2, 2), 0.25))[1]["high"] == 1.0


def test_a_split_view():
    left, right = np.zeros((2, 4, 3), np.uint8), np.full((2, 4, 3), 9, np.uint8)
    joined = split(left, right)
    assert joined[:, :2].max() == 0 and joined[:, 2:].min() == 9
