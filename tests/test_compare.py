"""Comparison metrics on constructed images, the figure, and dispatch on file suffixes."""
import math
import sys
import types

import numpy as np
import pytest

from inei.compare import Comparison, compare_images, compare_paths, difference_map, psnr, rmse
from inei.errors import InputError
from inei.io.images import write_exr, write_png

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def image():
    return np.random.default_rng(0).random((12, 16, 3)) * 0.8


def test_constant_offset(image):
    shifted = image + 0.1
    assert rmse(image, shifted) == pytest.approx(0.1, abs=1e-12)
    assert psnr(image, shifted) == pytest.approx(20.0, abs=1e-9)
    assert psnr(image, shifted, peak=10.0) == pytest.approx(40.0, abs=1e-9)
    assert rmse(image, shifted) == rmse(shifted, image)


def test_identical(image):
    assert rmse(image, image.copy()) == 0.0
    assert psnr(image, image.copy()) == math.inf


def test_single_pixel_differences():
    a = np.zeros((10, 10, 3))
    b = a.copy()
    b[3, 4] = 1.0  # one pixel, all channels: 3 of 300 values differ by 1
    assert rmse(a, b) == pytest.approx(0.1)
    assert psnr(a, b) == pytest.approx(20.0)
    c = a.copy()
    c[7, 2, 0] = 0.5  # one channel of one pixel
    assert rmse(a, c) == pytest.approx(math.sqrt(0.25 / 300))
    heat = difference_map(a, c, "rms")
    assert heat.shape == (10, 10)
    assert heat[7, 2] == pytest.approx(math.sqrt(0.25 / 3))
    assert np.count_nonzero(heat) == 1
    assert difference_map(a, c, "luminance")[7, 2] == pytest.approx(0.2126 * 0.5)
    grey_b = np.zeros((4, 4))
    grey_b[0, 0] = 2.0
    np.testing.assert_array_equal(difference_map(np.zeros((4, 4)), grey_b), np.abs(grey_b))


def test_luminance_difference_ignores_equal_luminance_changes():
    a = np.full((2, 2, 3), 0.5)
    b = a.copy()
    b[..., 0] += 0.0722 / 0.2126 * 0.1
    b[..., 2] -= 0.1
    assert np.allclose(difference_map(a, b, "luminance"), 0.0)
    assert np.all(difference_map(a, b, "rms") > 0.0)


def test_compare_images_writes_figure(tmp_path, image):
    result = compare_images(image, image + 0.1, labels=("Phong", "Blinn"), out_path=tmp_path / "cmp.png")
    assert isinstance(result, Comparison)
    assert result.rmse == pytest.approx(0.1) and result.psnr == pytest.approx(20.0)
    assert result.max_abs == pytest.approx(0.1)
    assert result.out_path == tmp_path / "cmp.png"
    assert result.out_path.read_bytes().startswith(PNG_SIGNATURE)
    assert [p.name for p in tmp_path.iterdir()] == ["cmp.png"]


def test_compare_identical_images_without_figure(image):
    result = compare_images(image, image, out_path=None)
    assert result == Comparison(0.0, math.inf, 0.0, None)


def test_compare_identical_images_figure(tmp_path, image):
    assert compare_images(image, image, out_path=tmp_path / "same.png").psnr == math.inf


def test_shape_mismatch():
    with pytest.raises(InputError) as caught:
        rmse(np.zeros((4, 5, 3)), np.zeros((5, 4, 3)))
    assert caught.value.field == "image" and "4x5" in caught.value.problem and "5x4" in caught.value.problem
    with pytest.raises(InputError):
        compare_images(np.zeros((4, 5, 3)), np.zeros((4, 6, 3)), out_path=None)


def test_bad_options(image):
    with pytest.raises(InputError):
        difference_map(image, image, "max")
    with pytest.raises(InputError):
        psnr(image, image, peak=0.0)
    with pytest.raises(InputError):
        compare_images(image[..., :2], image[..., :2], out_path=None)


def test_compare_paths_images(tmp_path, image):
    write_exr(tmp_path / "a.exr", image)
    np.save(tmp_path / "b.npy", image + 0.1)
    result = compare_paths(tmp_path / "a.exr", tmp_path / "b.npy", tmp_path / "diff.png")
    assert result.rmse == pytest.approx(0.1, abs=1e-6)
    assert result.out_path.read_bytes().startswith(PNG_SIGNATURE)


def test_compare_paths_png_as_stored_or_srgb(tmp_path):
    half = np.full((4, 4, 3), 0.5)
    write_png(tmp_path / "clamp.png", half, encoding="clamp")
    write_png(tmp_path / "srgb.png", half, encoding="srgb")
    np.save(tmp_path / "half.npy", half)
    stored = compare_paths(tmp_path / "srgb.png", tmp_path / "clamp.png", None)
    assert stored.max_abs == pytest.approx((188 - 128) / 255, abs=1e-6)
    decoded = compare_paths(tmp_path / "srgb.png", tmp_path / "half.npy", None, srgb=True)
    assert decoded.max_abs < 0.005


def test_compare_paths_shape_mismatch_names_files(tmp_path):
    np.save(tmp_path / "a.npy", np.zeros((4, 4, 3)))
    np.save(tmp_path / "b.npy", np.zeros((4, 5, 3)))
    with pytest.raises(InputError) as caught:
        compare_paths(tmp_path / "a.npy", tmp_path / "b.npy", None)
    assert caught.value.file == str(tmp_path / "b.npy")
    assert "a.npy" in caught.value.problem


def test_compare_paths_overrides_need_a_scene(tmp_path):
    np.save(tmp_path / "a.npy", np.zeros((2, 2, 3)))
    with pytest.raises(InputError):
        compare_paths(tmp_path / "a.npy", tmp_path / "a.npy", None, overrides_a={"specular": "phong"})
    # unset (None) overrides are no overrides
    assert compare_paths(tmp_path / "a.npy", tmp_path / "a.npy", None, {"spp": None},
                         overrides_a={"specular": None}).rmse == 0.0


def test_compare_paths_renders_scenes_through_api(tmp_path, monkeypatch):
    # Stand-in for inei.api (written elsewhere): the scene renders to its override's brightness
    calls = []
    fake = types.ModuleType("inei.api")
    fake.load_scene = lambda path: {"path": path}
    fake.render = lambda scene, **overrides: calls.append(overrides) or np.full((3, 3, 3), overrides["level"])
    monkeypatch.setitem(sys.modules, "inei.api", fake)
    import inei

    monkeypatch.setattr(inei, "api", fake, raising=False)
    (tmp_path / "scene.toml").write_text("")
    result = compare_paths(tmp_path / "scene.toml", tmp_path / "scene.toml", None,
                           {"width": 3, "spp": None}, overrides_a={"level": 0.2}, overrides_b={"level": 0.5})
    assert calls == [{"width": 3, "level": 0.2}, {"width": 3, "level": 0.5}]
    assert result.rmse == pytest.approx(0.3)


# --- labels and titles ---------------------------------------------------------------------

from pathlib import Path  # noqa: E402

from inei.compare import comparison_figure, panel_labels  # noqa: E402


def test_labels_name_the_file_and_the_overrides_that_differ():
    scene = Path("/somewhere/examples/phong_vs_blinn.toml")
    assert panel_labels(scene, scene, {"spp": 4, "specular": "phong"}, {"spp": 4, "specular": "blinn"}) == \
        ("phong_vs_blinn.toml (specular=phong)", "phong_vs_blinn.toml (specular=blinn)")
    assert panel_labels(scene, scene, {"integrator": "path"}, {}) == \
        ("phong_vs_blinn.toml (integrator=path)", "phong_vs_blinn.toml")


def test_labels_of_same_named_files_keep_the_folder_that_differs():
    assert panel_labels(Path("/a/run1/out.png"), Path("/a/run2/out.png"), {}, {}) == ("run1/out.png", "run2/out.png")
    assert panel_labels(Path("a.png"), Path("b.png"), {}, {}) == ("a.png", "b.png")


def _boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.mark.parametrize("labels", [("a.png", "b.png"),
                                    ("a_rather_long_scene_file_name_for_the_lecture_figures.toml "
                                     "(specular=phong, convention=opengl, integrator=whitted)",
                                     "/an/absolute/path/that/goes/on/and/on/to/the/second_scene_file.toml "
                                     "(specular=blinn, convention=lecture, integrator=path)")])
def test_titles_never_overlap_and_stay_inside_the_figure(labels):
    a = np.zeros((30, 40, 3))
    b = np.full((30, 40, 3), 0.5)
    figure = comparison_figure(a, b, difference_map(a, b), labels=labels, difference="rms", display="srgb",
                               colormap="inferno", vmax=None, metrics=(0.5, 6.0, 0.5))
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)            # the PNG writer's canvas; the layout is final once drawn
    canvas.draw()
    renderer = canvas.get_renderer()
    titles = [ax.title for ax in figure.axes if ax.get_title()] + [figure._suptitle]
    assert len(titles) == 4
    boxes = [title.get_window_extent(renderer) for title in titles]
    page = figure.bbox
    for k, box in enumerate(boxes):
        assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1, titles[k]
        for other in boxes[k + 1:]:
            assert not _boxes_overlap(box, other), (titles[k].get_text(), other)
    for ax, title in zip(figure.axes[:3], boxes[:3]):    # and no title reaches into a neighbouring panel
        for neighbour in figure.axes[:3]:
            if neighbour is not ax:
                assert not _boxes_overlap(title, neighbour.get_window_extent(renderer))
