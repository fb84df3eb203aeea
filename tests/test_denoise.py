"""Denoised previews: Open Image Denoise lowers a noisy Cornell box's error, and the raw image is kept."""
from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

import inei
from inei import denoise as denoise_module
from inei.cli import app
from inei.io.images import read_image
from tests.paths import ROOT

CORNELL = ROOT / "tests" / "oracles" / "mitsuba" / "scenes" / "cornell.toml"   # 64×64, McGuire's box
PREVIEW_SPP = 16
REFERENCE_SPP = 4096


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a, np.float64) - np.asarray(b, np.float64)) ** 2)))


@pytest.mark.slow
def test_denoising_a_16_spp_cornell_box_lowers_its_error_against_4096_spp():
    scene = inei.load_scene(CORNELL)
    reference = inei.render(scene, spp=REFERENCE_SPP, seed=1, aovs=True)
    preview = inei.render(scene, spp=PREVIEW_SPP, seed=2, aovs=True, denoise=True)
    raw, denoised = preview.aovs["raw"], preview.image
    assert rmse(denoised, reference.image) < rmse(raw, reference.image)
    # The light scattered by the box (all but the lamp seen directly) is where the noise was
    emission, reference_scattered = preview.aovs["emission"], reference.image - reference.aovs["emission"]
    raw_error, denoised_error = rmse(raw - emission, reference_scattered), rmse(denoised - emission, reference_scattered)
    assert denoised_error < 0.6 * raw_error, (raw_error, denoised_error)


def test_without_the_flag_the_image_is_the_raw_image_of_a_denoised_render():
    scene = inei.load_scene(CORNELL)
    plain = inei.render(scene, spp=4, seed=3, width=32, height=32)
    denoised = inei.render(scene, spp=4, seed=3, width=32, height=32, denoise=True)
    assert set(plain.aovs) == set()                      # no term buffers asked for, none returned
    np.testing.assert_array_equal(denoised.aovs["raw"], plain.image)
    assert set(denoised.aovs) == {"raw"}                 # the guides were rendered for OIDN only
    assert not np.array_equal(denoised.image, plain.image)
    assert denoised.image.dtype == np.float32 and denoised.image.shape == plain.image.shape


def test_denoised_render_keeps_the_term_buffers_asked_for():
    result = inei.render(CORNELL, spp=2, width=16, height=16, aovs=True, denoise=True)
    assert {"raw", "albedo", "normal", "direct"} <= set(result.aovs)


def test_saving_keeps_the_raw_image_beside_the_png_and_in_the_exr(tmp_path):
    result = inei.render(CORNELL, spp=2, width=16, height=16, denoise=True)
    result.save(tmp_path / "preview.png")
    assert (tmp_path / "preview.raw.png").exists()
    np.testing.assert_array_equal(np.round(read_image(tmp_path / "preview.raw.png") * 255),
                                  inei.render(CORNELL, spp=2, width=16, height=16).to_8bit())
    result.save(tmp_path / "preview.exr")
    import OpenEXR

    with OpenEXR.File(str(tmp_path / "preview.exr")) as exr:
        channels = exr.channels()
        assert "raw" in channels or "raw.R" in channels, list(channels)


def test_denoise_leaves_its_inputs_alone_and_uses_the_guides():
    rng = np.random.default_rng(0)
    image = (0.5 + 0.2 * rng.standard_normal((24, 24, 3))).astype(np.float32)
    albedo = np.full_like(image, 0.5)
    normal = np.zeros_like(image)
    normal[..., 2] = 1.0
    before = image.copy()
    out = denoise_module.denoise(image, albedo, normal)
    np.testing.assert_array_equal(image, before)
    assert out.std() < 0.5 * image.std()
    with pytest.raises(ValueError):
        denoise_module.denoise(image, albedo[:8])


def test_cli_denoise_writes_the_preview_and_the_raw_image(tmp_path):
    out = tmp_path / "box.png"
    result = CliRunner().invoke(app, ["render", str(CORNELL), "-o", str(out), "--size", "16x16", "--spp", "2",
                                      "--denoise"])
    assert result.exit_code == 0, result.output
    assert out.exists() and (tmp_path / "box.raw.png").exists()


def test_cli_denoise_without_the_binding_is_one_line_and_exit_2(tmp_path, monkeypatch):
    import inei.cli

    monkeypatch.setattr(inei.cli, "denoiser_available", lambda: False)
    result = CliRunner().invoke(app, ["render", str(CORNELL), "-o", str(tmp_path / "box.png"), "--denoise"])
    assert result.exit_code == 2
    assert "--denoise" in result.output and "pyoidn" in result.output
    assert not (tmp_path / "box.png").exists()


def test_render_refuses_to_denoise_without_the_binding_before_rendering(monkeypatch):
    monkeypatch.setattr(denoise_module, "available", lambda: False)
    with pytest.raises(denoise_module.DenoiserUnavailable, match="pyoidn"):   # before the scene is even read
        inei.render(ROOT / "no such scene.toml", spp=1, denoise=True)
