"""Texture files: decoding, the cache that shares them, the memory budget, and MTL texture statements."""
import numpy as np
import pytest
from PIL import Image

from inei.budget import memory_limit
from inei.errors import InputError
from inei.io.mtl import read_mtl
from inei.io.obj import read_obj
from inei.io.textures import TextureCache, read_texture
from inei.textures import srgb_to_linear

from tests.paths import ASSETS

ASSIMP_OBJ = ASSETS / "assimp" / "test" / "models" / "OBJ"


def write(path, pixels, mode=None):
    Image.fromarray(pixels, mode).save(path)
    return path


def test_rgba_png_keeps_alpha_linear_and_decodes_colour(tmp_path):
    pixels = np.array([[[255, 128, 0, 64], [0, 0, 0, 255]]], np.uint8)
    image = read_texture(write(tmp_path / "a.png", pixels), "srgb")
    assert image.channels == 4 and image.has_alpha
    np.testing.assert_allclose(image.levels[0][0, 0], [1.0, srgb_to_linear(128 / 255), 0.0, 64 / 255], rtol=1e-6)


def test_palette_and_sixteen_bit_images(tmp_path):
    palette = Image.fromarray(np.array([[0, 1], [1, 0]], np.uint8), "P")
    palette.putpalette([255, 0, 0, 0, 0, 255] + [0] * 762)
    palette.save(tmp_path / "p.png")
    image = read_texture(tmp_path / "p.png", "linear")
    np.testing.assert_allclose(image.levels[0][1, 0, :3], [1, 0, 0])  # the top-left texel, stored last
    deep = Image.fromarray(np.array([[65535, 0]], np.uint16))
    deep.save(tmp_path / "d.png")
    np.testing.assert_allclose(read_texture(tmp_path / "d.png", "linear").levels[0][0, :, 0], [1, 0])


def test_the_cache_decodes_each_image_once_per_colour_space(tmp_path):
    path = write(tmp_path / "a.png", np.zeros((2, 2, 3), np.uint8))
    cache = TextureCache()
    first = cache.texture(path, "srgb")
    assert cache.texture(tmp_path / "." / "a.png", "srgb") is first
    assert cache.texture(path, "linear") is not first
    assert len(cache) == 2


def test_a_texture_over_the_memory_limit_is_refused_before_decoding(tmp_path):
    path = write(tmp_path / "big.png", np.zeros((64, 64, 3), np.uint8))
    with memory_limit(10_000), pytest.raises(InputError, match="a 64 x 64 texture would take"):
        read_texture(path, "srgb")


def test_unreadable_and_missing_textures_are_input_errors(tmp_path):
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(InputError, match="cannot decode texture"):
        read_texture(tmp_path / "bad.png", "srgb")
    with pytest.raises(InputError, match="not found"):
        read_texture(tmp_path / "none.png", "srgb")


def test_mtl_texture_statements_become_material_textures(tmp_path):
    write(tmp_path / "colour.png", np.full((2, 2, 3), 200, np.uint8))
    write(tmp_path / "grey.png", np.full((2, 2), 100, np.uint8))
    (tmp_path / "m.mtl").write_text(
        "newmtl all\nmap_Ka colour.png\nmap_Kd -clamp on colour.png\nmap_Ks colour.png\nmap_Ke colour.png\n"
        "map_Ns -imfchan g colour.png\nmap_d grey.png\nnorm -bm 0.5 colour.png\nbump -bm 2 grey.png\n"
        "map_Kd_ignored_unknown x.png\n")
    cache = TextureCache(strict=True)
    textures = read_mtl(tmp_path / "m.mtl", cache)["all"].material.textures
    assert {slot for slot, _ in textures.items()} == {"ambient", "diffuse", "specular", "emission", "shininess",
                                                      "alpha", "normal", "bump"}
    assert textures.diffuse.wrap_s == textures.diffuse.wrap_t == "clamp_to_edge"
    assert textures.ambient.wrap_s == "repeat" and textures.diffuse.colour_space == "srgb"
    assert textures.shininess.channel == 1 and textures.shininess.colour_space == "linear"
    assert textures.normal.scale == 0.5 and textures.normal.colour_space == "linear"
    assert textures.bump.scale == 2.0
    assert textures.diffuse.image is textures.ambient.image      # one decode, shared
    assert textures.normal.image is not textures.diffuse.image   # the same file read as data
    assert len(cache) == 3  # colour.png as sRGB and as data, grey.png as data


def test_colorspace_option_overrides_the_slot(tmp_path):
    write(tmp_path / "c.png", np.full((1, 1, 3), 128, np.uint8))
    (tmp_path / "m.mtl").write_text("newmtl a\nmap_Kd -colorspace linear c.png\n")
    texture = read_mtl(tmp_path / "m.mtl", TextureCache())["a"].material.textures.diffuse
    assert texture.colour_space == "linear"
    np.testing.assert_allclose(texture.image.levels[0][0, 0, 0], 128 / 255, rtol=1e-6)


def test_without_a_cache_the_records_keep_their_statements_only(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl a\nmap_Kd missing.png\n")
    record = read_mtl(tmp_path / "m.mtl")["a"]
    assert not record.material.textures and record.textures["map_kd"].line == 2


@pytest.mark.filterwarnings("ignore:.*vertex normal")  # the asset's own zero normals
def test_a_textured_obj_from_the_assets_with_windows_paths():
    obj = read_obj(ASSIMP_OBJ / "spider.obj")  # map_Kd .\\wal67ar_small.jpg and the like
    textures = {material.name: material.textures.diffuse for material in obj.mesh.materials}
    assert all(texture is not None and texture.image.width > 0 for texture in textures.values())
    assert textures["Skin"].path.endswith("wal67ar_small.jpg")
    assert obj.mesh.uvs is not None
