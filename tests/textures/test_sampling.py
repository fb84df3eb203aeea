"""Texture lookups against the NumPy reference: wrap modes, nearest, bilinear, trilinear, LOD."""
import numpy as np
import pytest

from inei.materials import TextureRef
from inei.textures import pack_textures, texture_image
from inei.textures.sampling import sample_many

from . import reference

rng = np.random.default_rng(7)


def checkerboard(size=16, squares=4):
    """(size, size) uint8 checkerboard of ``squares`` × ``squares`` squares, 0 and 255."""
    index = np.arange(size) * squares // size
    return np.where((index[:, None] + index[None, :]) % 2 == 0, 255, 0).astype(np.uint8)


def table_of(pixels, colour_space="linear", **sampler):
    image = texture_image(pixels, colour_space, "test")
    return pack_textures([TextureRef("test", colour_space=colour_space, image=image, **sampler)]), image


def lookup(table, s, t, lod):
    s, t = np.asarray(s, np.float64), np.asarray(t, np.float64)
    out = np.empty((len(s), 4))
    sample_many(table, 0, s, t, np.broadcast_to(np.asarray(lod, np.float64), s.shape).copy(), out)
    return out


@pytest.mark.parametrize("wrap_s", ["repeat", "clamp_to_edge", "mirrored_repeat"])
@pytest.mark.parametrize("wrap_t", ["repeat", "clamp_to_edge", "mirrored_repeat"])
def test_bilinear_magnification_matches_the_reference_under_every_wrap_mode(wrap_s, wrap_t):
    pixels = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)  # odd sizes, not square
    table, image = table_of(pixels, wrap_s=wrap_s, wrap_t=wrap_t)
    s, t = rng.uniform(-2.5, 2.5, 400), rng.uniform(-2.5, 2.5, 400)
    expected = reference.bilinear(image.levels[0].astype(np.float64), s, t, wrap_s, wrap_t)
    np.testing.assert_allclose(lookup(table, s, t, -1.0), expected, atol=1e-6)


@pytest.mark.parametrize("wrap", ["repeat", "clamp_to_edge", "mirrored_repeat"])
def test_nearest_matches_the_reference(wrap):
    pixels = rng.integers(0, 256, (6, 9), dtype=np.uint8)
    table, image = table_of(pixels, wrap_s=wrap, wrap_t=wrap, mag_filter="nearest")
    s, t = rng.uniform(-3, 3, 300), rng.uniform(-3, 3, 300)
    expected = reference.nearest(image.levels[0], s, t, wrap, wrap)
    np.testing.assert_array_equal(lookup(table, s, t, -1.0), expected)


def test_wrap_modes_by_hand():
    table = pack_textures([TextureRef("row", mag_filter="nearest", wrap_s=mode, image=texture_image(
        np.arange(4, dtype=np.uint8)[None, :] * 85, "linear")) for mode in ("repeat", "clamp_to_edge",
                                                                            "mirrored_repeat")])
    s = (np.arange(-6, 10) + 0.5) / 4  # centres of texels i = −6 … 9 of the row 0 1 2 3
    expected = {0: [2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1],
                1: [0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3, 3],
                2: [2, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1]}  # −1 mirrors to 0, 4 to 3
    for texture, indices in expected.items():
        out = np.empty((len(s), 4))
        sample_many(table, texture, s, np.full(len(s), 0.5), np.full(len(s), -1.0), out)
        np.testing.assert_allclose(out[:, 0], np.array(indices) * 85 / 255, err_msg=f"texture {texture}")


def test_bilinear_reproduces_texel_centres_and_midpoints_of_a_checkerboard():
    table, image = table_of(checkerboard(8, 8))  # one texel per square
    centres = (np.arange(8) + 0.5) / 8
    s, t = np.repeat(centres, 8), np.tile(centres, 8)
    np.testing.assert_allclose(lookup(table, s, t, -1.0)[:, 0], image.levels[0][(t * 8).astype(int),
                                                                                   (s * 8).astype(int), 0])
    # Half-way between two texels of a checkerboard: exactly grey.
    np.testing.assert_allclose(lookup(table, np.full(7, 0.25), np.arange(1, 8) / 8 + 0.0625, -1.0)[:, 0], 0.5,
                               atol=1e-6)


def test_mipmaps_of_a_checkerboard_average_to_grey():
    _, image = table_of(checkerboard(16, 4))
    assert [level.shape[:2] for level in image.levels] == [(16, 16), (8, 8), (4, 4), (2, 2), (1, 1)]
    np.testing.assert_allclose(image.levels[3][..., 0], 0.5)  # 2×2 texels, each over 2×2 squares
    np.testing.assert_allclose(image.levels[4][..., :3], 0.5)
    for mine, theirs in zip(image.levels, reference.box_pyramid(image.levels[0])):
        np.testing.assert_allclose(mine, theirs, atol=1e-6)


def test_trilinear_minification_matches_the_reference_pyramid():
    table, image = table_of(checkerboard(32, 8))
    levels = reference.box_pyramid(image.levels[0])
    s, t, lod = rng.uniform(0, 1, 300), rng.uniform(0, 1, 300), rng.uniform(0.01, 6.5, 300)
    np.testing.assert_allclose(lookup(table, s, t, lod), reference.trilinear(levels, s, t, lod), atol=1e-6)
    # Minified far enough, the checkerboard is its mean: grey.
    np.testing.assert_allclose(lookup(table, s, t, 5.0)[:, :3], 0.5, atol=1e-6)


def test_mipmap_nearest_picks_the_nearest_level_and_linear_filters_ignore_mipmaps():
    table, image = table_of(checkerboard(32, 8), min_filter="linear_mipmap_nearest")
    levels = reference.box_pyramid(image.levels[0])
    s, t = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    for lod, level in ((0.4, 0), (0.6, 1), (1.4, 1), (1.6, 2), (20.0, 5)):
        np.testing.assert_allclose(lookup(table, s, t, lod), reference.bilinear(levels[level], s, t), atol=1e-6)
    plain, _ = table_of(checkerboard(32, 8), min_filter="linear")
    np.testing.assert_allclose(lookup(plain, s, t, 3.0), reference.bilinear(levels[0], s, t), atol=1e-6)


def test_level_of_detail_is_log2_of_the_footprint_in_texels():
    from numba import njit

    from inei.textures.sampling import level_of_detail

    table, _ = table_of(rng.integers(0, 256, (64, 128), dtype=np.uint8))
    lod = njit(lambda table, a, b, c, d: level_of_detail(table, 0, a, b, c, d))
    assert lod(table, 1 / 128, 0.0, 0.0, 1 / 64) == pytest.approx(0.0)          # one texel per pixel
    assert lod(table, 4 / 128, 0.0, 0.0, 1 / 64) == pytest.approx(2.0)          # the longer side counts
    assert lod(table, 3 / 128, 4 / 64, 0.0, 0.0) == pytest.approx(np.log2(5.0))  # |(3, 4)| texels
    assert lod(table, 0.0, 0.0, 0.0, 0.0) == -np.inf


def test_images_are_shared_in_the_table():
    image = texture_image(checkerboard(8, 2), "linear")
    other = texture_image(checkerboard(4, 2), "linear")
    table = pack_textures([TextureRef("a", image=image), TextureRef("a", wrap_s="clamp_to_edge", image=image),
                           TextureRef("b", image=other)])
    assert table.texture_count == 3
    assert table.first_level.tolist() == [0, 0, len(image.levels)]
    assert len(table.texels) == sum(level.shape[0] * level.shape[1] for level in image.levels + other.levels)
