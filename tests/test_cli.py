"""The inei command line as a user runs it."""
import numpy as np
import pytest
from typer.testing import CliRunner

from inei.cli import app
from inei.io.images import read_image

from tests.paths import EXAMPLES

COMMANDS = ["render", "explain", "lobe", "compare", "gallery", "batch"]


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_top_level_help_lists_every_command():
    result = run("--help")
    assert result.exit_code == 0
    for command in COMMANDS:
        assert command in result.output


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_complete_help(command):
    result = run(command, "--help")
    assert result.exit_code == 0, result.output
    assert "Usage:" in result.output
    import click
    group = typer_command = None
    from typer.main import get_command
    click_command = get_command(app).commands[command]
    for parameter in click_command.params:
        if isinstance(parameter, click.Option) and parameter.name != "help":
            assert parameter.help, f"{command} --{parameter.name} has no help text"


def test_render_png_exr_and_aov_directory(tmp_path):
    scene = EXAMPLES / "coloured_lights.toml"
    png, exr, aovs = tmp_path / "a.png", tmp_path / "a.exr", tmp_path / "aovs"
    assert run("render", scene, "-o", png, "--size", "40x30", "--spp", "1").exit_code == 0
    assert read_image(png).shape == (30, 40, 3)
    result = run("render", scene, "-o", exr, "--size", "40x30", "--spp", "1", "--aov-dir", aovs,
                 "--specular", "phong", "--convention", "opengl", "--shading", "gouraud")
    assert result.exit_code == 0, result.output
    image = read_image(exr)
    assert image.shape == (30, 40, 3) and image.max() <= 1.0
    names = {p.stem for p in aovs.glob("*.exr")}
    assert {"emission", "global_ambient", "light0.diffuse", "light2.specular", "light1.spot",
            "light0.attenuation", "normal", "depth", "position"} <= names
    assert list(tmp_path.glob(".*tmp*")) == []  # atomic writes leave no temporaries


def test_render_encoding_choice(tmp_path):
    scene = EXAMPLES / "diffuse_only.toml"
    clamp, srgb = tmp_path / "c.png", tmp_path / "s.png"
    run("render", scene, "-o", clamp, "--size", "24x24", "--encoding", "clamp")
    run("render", scene, "-o", srgb, "--size", "24x24", "--encoding", "srgb")
    a, b = read_image(clamp), read_image(srgb)
    lit = a > 0.02
    assert np.all(b[lit] >= a[lit])  # the sRGB curve lifts mid-tones


def test_explain_prints_the_equation():
    result = run("explain", EXAMPLES / "phong_vs_blinn.toml", "--pixel", "200,140", "--size", "320x160")
    assert result.exit_code == 0, result.output
    assert "I_tot" in result.output and "rendered =" in result.output


def test_explain_pixel_outside_the_image():
    result = run("explain", EXAMPLES / "phong_vs_blinn.toml", "--pixel", "5000,1")
    assert result.exit_code == 2
