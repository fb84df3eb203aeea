"""The inei command line as a user runs it."""
import os

import numpy as np
import pytest
from typer.testing import CliRunner

from inei import cli
from inei.cli import app
from inei.io.images import read_image

from tests.paths import EXAMPLES

COMMANDS = ["render", "explain", "convert", "lobe", "compare", "gallery", "batch", "examples", "schema"]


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
    from enum import Enum

    from typer.core import TyperOption
    from typer.main import get_command

    click_command = get_command(app).commands[command]
    # A command group (``examples``) is checked through its subcommands.
    commands = list(getattr(click_command, "commands", {}).values()) or [click_command]
    options = [p for c in commands for p in c.params if isinstance(p, TyperOption) and p.name != "help"]
    assert options, f"{command}: no options found (has the parser's class changed?)"
    for parameter in options:
        assert parameter.help, f"{command} {parameter.opts[0]} has no help text"
        annotation = parameter.type_descriptor.annotation if hasattr(parameter, "type_descriptor") else None
        if isinstance(annotation, type) and issubclass(annotation, Enum):
            listed = "<" + "|".join(member.value for member in annotation) + ">"
            assert listed in result.output, f"{command} {parameter.opts[0]}: {listed} is not listed in --help"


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



def test_a_render_interrupted_before_its_first_sample_writes_nothing(tmp_path, monkeypatch):
    """A Ctrl-C swallowed while the kernels compiled stops the render at 0 samples: no black image."""
    def stopped_at_once(scene, **kwargs):
        return RenderResult(image=np.zeros((16, 16, 3), np.float32), spp=0, interrupted=True)

    monkeypatch.setattr(api, "render", stopped_at_once)
    output = tmp_path / "out.png"
    result = run("render", small_scene(tmp_path), "-o", output)
    assert result.exit_code == 130 and one_line(result) == "inei: interrupted"
    assert not output.exists()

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


def test_adaptive_sampling_renders_a_sample_budget_and_refuses_a_time_budget(tmp_path):
    ok = run("render", small_scene(tmp_path), "-o", tmp_path / "a.png", "--integrator", "path", "--spp", "8",
             "--sampling", "Adaptive", "--size", "16x12")
    assert ok.exit_code == 0 and (tmp_path / "a.png").exists(), ok.output
    refused = run("render", small_scene(tmp_path), "-o", tmp_path / "b.png", "--integrator", "path",
                  "--sampling", "adaptive", "--time", "1")
    assert refused.exit_code == 2 and one_line(refused).startswith("inei: sampling: adaptive sampling shares out")
    assert not (tmp_path / "b.png").exists()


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


# --- choices, version, defaults, formats ---------------------------------------------------------

import json  # noqa: E402

from PIL import Image  # noqa: E402

from inei import cli  # noqa: E402


@pytest.mark.parametrize("setting, enum", [("specular", cli.Specular), ("convention", cli.Convention),
                                           ("shading", cli.Shading), ("integrator", cli.Integrator),
                                           ("encoding", cli.Encoding), ("blinn_match", cli.BlinnMatch),
                                           ("sampling", cli.Sampling)])
def test_the_cli_choices_are_the_schema_choices(setting, enum):
    """The CLI's enums list exactly the values the scene schema (and so the API) accepts."""
    from typing import Literal, get_args, get_origin

    from inei.scene.schema import RenderSpec

    def literal_values(annotation):
        if get_origin(annotation) is Literal:
            return get_args(annotation)
        return tuple(v for arg in get_args(annotation) for v in literal_values(arg))

    assert tuple(member.value for member in enum) == literal_values(RenderSpec.model_fields[setting].annotation)


def test_help_lists_every_choice_of_every_command():
    text = run("render", "--help").output
    for choices in ("<blinn|phong>", "<lecture|opengl>", "<phong|gouraud|flat>", "<local|whitted|path|ao>",
                    "<auto|clamp|srgb>", "<none|rule|fit>", "<clamp|reinhard|aces>"):
        assert choices in text, choices


def test_choices_match_case_insensitively(tmp_path):
    scene = small_scene(tmp_path)
    lower, upper = tmp_path / "lower.png", tmp_path / "upper.png"
    assert run("render", scene, "-o", lower, "--specular", "phong", "--shading", "flat").exit_code == 0
    result = run("render", scene, "-o", upper, "--specular", "Phong", "--shading", "FLAT")
    assert result.exit_code == 0, result.output
    assert np.array_equal(read_image(lower), read_image(upper))


def test_a_wrong_choice_names_the_flag_as_typed(tmp_path):
    result = run("render", small_scene(tmp_path), "-o", tmp_path / "x.png", "--specular", "cook-torrance")
    assert result.exit_code == 2
    assert "'--specular'" in result.output and "blinn" in result.output and "phong" in result.output


def test_version_and_short_help():
    version = run("--version")
    assert version.exit_code == 0 and version.output.strip() == f"inei {__import__('inei').__version__}"
    for arguments in (("-h",), ("render", "-h")):
        result = run(*arguments)
        assert result.exit_code == 0 and "Usage:" in result.output


def test_output_defaults_to_the_scene_name_with_png(tmp_path, monkeypatch):
    scene = small_scene(tmp_path, name="my scene.toml")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    result = run("render", scene)
    assert result.exit_code == 0, result.output
    assert read_image(work / "my scene.png").shape == (16, 16, 3)


def png_settings(path):
    with Image.open(path) as png:
        return json.loads(png.text["inei:settings"])


def test_jpeg_output_with_its_settings(tmp_path):
    scene, jpeg, png = small_scene(tmp_path), tmp_path / "out.jpg", tmp_path / "out.png"
    assert run("render", scene, "-o", png).exit_code == 0
    result = run("render", scene, "-o", jpeg)
    assert result.exit_code == 0, result.output
    with Image.open(jpeg) as image:
        assert image.format == "JPEG" and image.size == (16, 16)
        comment = image.info["comment"].decode()
    assert comment.startswith("inei:settings ") and json.loads(comment.split(" ", 1)[1])["integrator"] == "local"
    assert np.max(np.abs(read_image(jpeg) - read_image(png))) < 0.1   # lossy, but the same picture


def test_exposure_and_tonemap_change_the_png_and_are_recorded(tmp_path):
    scene = small_scene(tmp_path, GOOD.replace('type = "point"', 'type = "point"\ndiffuse = 3.0'))
    plain, brighter, mapped = (tmp_path / f"{name}.png" for name in ("plain", "brighter", "mapped"))
    assert run("render", scene, "-o", plain).exit_code == 0
    assert run("render", scene, "-o", brighter, "--exposure", "1").exit_code == 0
    assert run("render", scene, "-o", mapped, "--tonemap", "ACES", "--exposure", "-0.5").exit_code == 0
    a, b, c = read_image(plain), read_image(brighter), read_image(mapped)
    lit = (a > 0.05) & (a < 0.4)
    assert lit.any() and np.all(b[lit] > a[lit])
    assert (a >= 1.0).any() and not (c >= 1.0).any()          # the ACES curve keeps highlights below white
    settings = png_settings(mapped)
    assert settings["tonemap"] == "aces" and settings["exposure"] == -0.5
    assert settings["scene"] == scene.name and settings["width"] == 16 and settings["specular"] is None
    assert png_settings(plain)["tonemap"] == "clamp"


def test_exposure_must_be_finite(tmp_path):
    result = run("render", small_scene(tmp_path), "-o", tmp_path / "x.png", "--exposure", "inf")
    assert result.exit_code == 2 and "--exposure" in one_line(result)


# --- warnings: --quiet and --strict ----------------------------------------------------------

RECT_UNDER_LOCAL = GOOD + """
[[lights]]
type = "rect"
position = [0, 3, 0]
size = [1, 1]
"""


def test_quiet_hides_warnings_and_keeps_the_image(tmp_path):
    scene = small_scene(tmp_path, RECT_UNDER_LOCAL)
    loud, quiet = tmp_path / "loud.png", tmp_path / "quiet.png"
    result = run("render", scene, "-o", loud)
    assert result.exit_code == 0 and "inei: warning: " in result.output and "RectLight" in result.output
    result = run("render", scene, "-o", quiet, "--quiet")
    assert result.exit_code == 0 and "inei: warning" not in result.output
    assert np.array_equal(read_image(loud), read_image(quiet))


def test_strict_makes_warnings_errors(tmp_path):
    scene = small_scene(tmp_path, RECT_UNDER_LOCAL)
    result = run("render", scene, "-o", tmp_path / "x.png", "--strict")
    assert result.exit_code == 2
    assert one_line(result).startswith(f"inei: {scene}: lights: a RectLight is not used by the local integrator")
    assert "--strict" in result.output and not (tmp_path / "x.png").exists()


def test_strict_passes_a_clean_scene(tmp_path):
    result = run("render", small_scene(tmp_path), "-o", tmp_path / "x.png", "--strict")
    assert result.exit_code == 0, result.output


def test_an_empty_scene_file_is_an_error(tmp_path):
    scene = small_scene(tmp_path, "# nothing yet\n")
    result = run("render", scene, "-o", tmp_path / "x.png")
    assert result.exit_code == 2 and one_line(result).startswith(f"inei: {scene}: scene: the file is empty")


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