"""RenderResult: the display transform of 8-bit files, their metadata, and the warning on a black or white file."""
import json
import warnings

import numpy as np
import pytest
from PIL import Image

from inei.io.images import read_image
from inei.result import SETTINGS_KEY, RenderResult, ResultWarning


def saved_warnings(result, path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result.save(path)
    return [str(w.message) for w in caught if issubclass(w.category, ResultWarning)]


@pytest.mark.parametrize("suffix", [".png", ".jpg", ".exr", ".npy"])
def test_an_all_black_file_is_written_with_a_warning(tmp_path, suffix):
    path = tmp_path / f"out{suffix}"
    found = saved_warnings(RenderResult(image=np.zeros((4, 4, 3), np.float32)), path)
    assert found == [f"{path}: image: all black (no light reaches the camera?)"] and path.is_file()


def test_an_all_clamped_png_warns_and_a_tone_curve_cures_it(tmp_path):
    bright = RenderResult(image=np.full((4, 4, 3), 5.0, np.float32))
    assert "all clamped" in saved_warnings(bright, tmp_path / "a.png")[0]
    assert saved_warnings(bright, tmp_path / "a.exr") == []        # the float file keeps 5.0
    bright.tonemap = "reinhard"
    assert saved_warnings(bright, tmp_path / "b.png") == []
    np.testing.assert_allclose(read_image(tmp_path / "b.png", srgb=True), 5 / 6, atol=0.01)


def test_an_ordinary_image_gives_no_warning(tmp_path):
    image = np.linspace(0, 1, 48, dtype=np.float32).reshape(4, 4, 3)
    assert saved_warnings(RenderResult(image=image), tmp_path / "a.png") == []


def test_the_png_records_the_settings(tmp_path):
    result = RenderResult(image=np.full((2, 2, 3), 0.5, np.float32), spp=8, encoding="clamp",
                          settings={"integrator": "path", "scene": "box.toml"}, exposure=-1.0, tonemap="aces")
    result.save(tmp_path / "a.png")
    with Image.open(tmp_path / "a.png") as png:
        recorded = json.loads(png.text[SETTINGS_KEY])
    assert recorded == {"integrator": "path", "scene": "box.toml", "spp": 8, "encoding": "clamp",
                        "exposure": -1.0, "tonemap": "aces"}
    np.testing.assert_array_equal(result.to_8bit(), np.asarray(Image.open(tmp_path / "a.png")))


# The examples that warn on purpose: no_light.toml shows the black image of a scene without light.
BLACK_ON_PURPOSE = {"no_light.toml"}


def _examples():
    from tests.paths import EXAMPLES

    return sorted(EXAMPLES.glob("*.toml"))


@pytest.mark.parametrize("example", _examples(), ids=lambda path: path.name)
def test_the_examples_save_without_a_result_warning(tmp_path, example):
    from inei import api

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the scene checks have their own tests
        result = api.render(example, width=24, height=16, spp=2)
    found = saved_warnings(result, tmp_path / "out.png")
    assert found == ([f"{tmp_path / 'out.png'}: image: all black (no light reaches the camera?)"]
                     if example.name in BLACK_ON_PURPOSE else [])
