"""The inei command line as a user runs it."""
import os

import numpy as np
import pytest
from typer.testing import CliRunner

from inei import cli
from inei.cli import app
from inei.io.images import read_image

from tests.paths import EXAMPLES

COMMANDS = ["render", "explain", "lobe", "compare", "gallery", "examples"]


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


# --- the guarded entry -------------------------------------------------------------------

from inei import api, budget  # noqa: E402
from inei.result import RenderResult  # noqa: E402

from tests.test_bad_input import GOOD  # noqa: E402


def small_scene(tmp_path, text=GOOD, name="scene.toml"):
    scene = tmp_path / name
    scene.write_text(text)
    return scene


def one_line(result):
    text = result.output.strip()
    assert "\n" not in text and "Traceback" not in text, text
    return text


def never_render(*args, **kwargs):
    raise AssertionError("rendering started although the output cannot be written")


def test_an_internal_error_is_one_line_naming_the_scene_and_exit_1(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        return 1 / 0

    monkeypatch.setattr(api, "render", broken)
    scene = small_scene(tmp_path)
    result = run("render", scene, "-o", tmp_path / "out.png")
    assert result.exit_code == 1
    line = one_line(result)
    assert line.startswith(f"inei: internal error while rendering {scene}: ZeroDivisionError: division by zero")
    assert "a bug" in line and "--debug" in line
    debug = run("--debug", "render", scene, "-o", tmp_path / "out.png")
    assert debug.exit_code == 1 and "Traceback" in debug.output and "ZeroDivisionError" in debug.output
    assert not (tmp_path / "out.png").exists()


def test_ctrl_c_inside_a_command_is_one_line_and_exit_130(tmp_path, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(api, "load_scene", interrupted)
    result = run("render", small_scene(tmp_path), "-o", tmp_path / "out.png")
    assert result.exit_code == 130
    assert one_line(result) == "inei: interrupted"


def test_an_interrupted_render_writes_its_image_and_exits_130(tmp_path, monkeypatch):
    def stopped_early(scene, **kwargs):
        return RenderResult(image=np.full((16, 16, 3), 0.5, np.float32), spp=3, interrupted=True)

    monkeypatch.setattr(api, "render", stopped_early)
    output = tmp_path / "out.png"
    result = run("render", small_scene(tmp_path), "-o", output)
    assert result.exit_code == 130
    assert one_line(result).startswith(f"wrote {output}") and result.output.strip().endswith("(interrupted)")
    assert read_image(output).shape == (16, 16, 3)


def test_warnings_are_one_line_each(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nfrobnicate 1\nf 1 2 3\n")
    scene = small_scene(tmp_path, GOOD.replace('primitive = "sphere"', 'mesh = "tri.obj"') + "\n[render]\nseed = 3\n")
    result = run("render", scene, "-o", tmp_path / "out.png")
    assert result.exit_code == 0, result.output
    lines = [line for line in result.output.strip().splitlines() if not line.startswith("compiled kernels in ")]
    warnings = [line for line in lines if line.startswith("inei: warning: ")]
    assert any("tri.obj" in line and "frobnicate" in line for line in warnings), lines
    assert any(f"{scene}: render.seed: not used by the local integrator" in line for line in warnings), lines
    assert len(lines) == len(warnings) + 1 and lines[-1].startswith("wrote ")
    assert "UserWarning" not in result.output


def test_library_warnings_are_one_line_through_the_api(tmp_path):
    import warnings

    scene = small_scene(tmp_path, GOOD + "\n[render]\nmax_depth = 3\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api.render(scene)
    shown = [warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught]
    assert shown and all(text.count("\n") == 1 and text.startswith("inei: warning: ") for text in shown), shown
    other = warnings.formatwarning(UserWarning("elsewhere"), UserWarning, "/somewhere/else.py", 3)
    assert other.startswith("/somewhere/else.py:3: UserWarning: elsewhere")  # others keep Python's format


def test_max_memory_sets_the_limit_for_the_render(tmp_path, monkeypatch):
    limits = []

    def record(scene, **kwargs):
        limits.append(budget.limit_bytes())
        return RenderResult(image=np.zeros((16, 16, 3), np.float32))

    monkeypatch.setattr(api, "render", record)
    assert run("render", small_scene(tmp_path), "-o", tmp_path / "o.png", "--max-memory", "3GiB").exit_code == 0
    assert limits == [3 * 2**30]
    assert budget.limit_bytes() != 3 * 2**30  # only inside the command
    result = run("render", small_scene(tmp_path), "-o", tmp_path / "o.png", "--max-memory", "lots")
    assert result.exit_code == 2 and one_line(result).startswith("inei: --max-memory: ")


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "0"])
def test_time_budget_must_be_finite_and_positive(tmp_path, value):
    result = run("render", small_scene(tmp_path), "-o", tmp_path / "o.png", "--time", value)
    assert result.exit_code == 2 and one_line(result).startswith("inei: --time: ")


# --- outputs are checked before rendering --------------------------------------------------

def unwritable_outputs(tmp_path):
    (tmp_path / "folder.png").mkdir()
    (tmp_path / "file").write_text("x")
    os.symlink("nowhere/x.png", tmp_path / "dangling.png")
    os.symlink("loop.png", tmp_path / "loop.png")
    return {
        "a folder": (["-o", tmp_path / "folder.png"], "is a folder"),
        "under a file": (["-o", tmp_path / "file" / "x.png"], "which is a file"),
        "dangling link": (["-o", tmp_path / "dangling.png"], "symbolic link to nothing"),
        "looping link": (["-o", tmp_path / "loop.png"], "symbolic link to nothing"),
        "long name": (["-o", tmp_path / ("a" * 260 + ".png")], "longer than 255 bytes"),
        "aov folder a file": (["-o", tmp_path / "o.exr", "--aov-dir", tmp_path / "file"], "--aov-dir: is a file"),
        "aov folder under a file": (["-o", tmp_path / "o.exr", "--aov-dir", tmp_path / "file" / "aovs"],
                                    "--aov-dir: is under a file"),
    }


@pytest.mark.parametrize("case", ["a folder", "under a file", "dangling link", "looping link", "long name",
                                  "aov folder a file", "aov folder under a file"])
def test_unwritable_outputs_are_refused_before_rendering(tmp_path, monkeypatch, case):
    monkeypatch.setattr(api, "render", never_render)
    args, fragment = unwritable_outputs(tmp_path)[case]
    before = sorted(p.name for p in tmp_path.iterdir())
    result = run("render", small_scene(tmp_path), *args)
    assert result.exit_code == 2, result.output
    assert fragment in one_line(result)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before + ["scene.toml"])  # no temporaries


def test_an_output_equal_to_the_scene_file_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(api, "render", never_render)
    scene = small_scene(tmp_path, name="x.png")
    result = run("render", scene, "-o", scene)
    assert result.exit_code == 2 and "is the input file" in one_line(result)
    assert scene.read_text() == GOOD


def test_missing_output_folders_are_created(tmp_path):
    output = tmp_path / "new" / "deeper" / "out.png"
    result = run("render", small_scene(tmp_path), "-o", output, "--aov-dir", tmp_path / "new" / "aovs")
    assert result.exit_code == 0, result.output
    assert read_image(output).shape == (16, 16, 3) and any((tmp_path / "new" / "aovs").glob("*.exr"))
    lines = [line for line in result.output.strip().splitlines() if not line.startswith("compiled kernels in ")]
    assert lines[0].startswith(f"wrote {output} ")


def test_a_render_that_compiles_says_so_and_how_long_it_took(monkeypatch):
    from numba import njit

    lines = []
    monkeypatch.setattr(cli, "say", lines.append)

    @njit(cache=False)
    def fresh_kernel(x):
        return x + 0.5

    with cli.DelayedProgress("rendering test.toml", delay=60.0) as progress:
        fresh_kernel(1.0)
    assert progress.compile_seconds > 0
    assert len(lines) == 1 and lines[0].startswith("compiled kernels in ") and "first run only" in lines[0]


def test_a_render_that_compiles_nothing_says_nothing(monkeypatch):
    lines = []
    monkeypatch.setattr(cli, "say", lines.append)
    with cli.DelayedProgress("rendering test.toml", delay=60.0) as progress:
        pass
    assert progress.compile_seconds == 0 and lines == []


def test_examples_lists_every_example_with_its_title():
    result = CliRunner().invoke(app, ["examples"])
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == len(list(EXAMPLES.glob("*.toml")))
    assert any(line.startswith("cornell_box.toml") and "The Cornell box" in line for line in lines)


def test_examples_copy_writes_the_folder_and_refuses_to_overwrite(tmp_path):
    result = CliRunner().invoke(app, ["examples", "copy", str(tmp_path / "mine")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "mine" / "assets" / "CornellBox-Original.obj").is_file()
    again = CliRunner().invoke(app, ["examples", "copy", str(tmp_path / "mine")])
    assert again.exit_code == 2 and "--force" in again.output
    assert CliRunner().invoke(app, ["examples", "copy", "--force", str(tmp_path / "mine")]).exit_code == 0
