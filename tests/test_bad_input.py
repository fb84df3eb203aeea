"""Bad input: one line naming the file, the field and the problem; exit 2; no traceback; no output."""
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from inei.cli import app

from tests.paths import ASSETS

GOOD = """
[camera]
resolution = [16, 16]

[materials.m]
diffuse = 0.5

[[lights]]
type = "point"
position = [1, 1, 3]

[[objects]]
primitive = "sphere"
material = "m"
"""

CASES = {
    "toml syntax": ("[camera\nresolution = [16, 16]", "toml"),
    "unknown key": (GOOD.replace("[camera]", "[camera]\nzoom = 2"), "camera.zoom: unknown key"),
    "unknown table": (GOOD + "\n[extras]\nx = 1\n", "extras: unknown key"),
    "wrong type": (GOOD.replace("resolution = [16, 16]", 'resolution = "big"'), "camera.resolution"),
    "negative shininess": (GOOD.replace("diffuse = 0.5", "diffuse = 0.5\nshininess = -3"), "materials.m.shininess"),
    "negative resolution": (GOOD.replace("[16, 16]", "[-16, 16]"), "camera.resolution"),
    "negative attenuation": (GOOD.replace("position = [1, 1, 3]", "position = [1, 1, 3]\nattenuation = [1, -1, 0]"),
                             "lights[0].attenuation"),
    "zero attenuation": (GOOD.replace("position = [1, 1, 3]", "position = [1, 1, 3]\nattenuation = [0, 0, 0]"),
                         "lights[0].attenuation"),
    "unknown preset": (GOOD.replace("position = [1, 1, 3]", 'position = [1, 1, 3]\nattenuation = "cubic"'),
                       "lights[0].attenuation"),
    "zero direction": (GOOD.replace('type = "point"\nposition = [1, 1, 3]', 'type = "directional"\ndirection = [0, 0, 0]'),
                       "lights[0].direction: must not have zero length"),
    "nan in a vector": (GOOD.replace("position = [1, 1, 3]", "position = [1, nan, 3]"), "lights[0].position: "),
    "inf in a vector": (GOOD.replace("[camera]", "[camera]\nposition = [0, 0, inf]"), "camera.position"),
    "spot cutoff": (GOOD.replace('type = "point"', 'type = "spot"\nspot_cutoff = 120'), "lights[0].spot_cutoff"),
    "unknown material": (GOOD.replace('material = "m"', 'material = "nope"'), "objects[0].material: unknown material"),
    "missing mesh": (GOOD.replace('primitive = "sphere"', 'mesh = "does-not-exist.obj"'), "objects[0].mesh: file not found: does-not-exist.obj"),
    "no mesh source": (GOOD.replace('primitive = "sphere"\n', ''), "objects[0]"),
    "unknown light type": (GOOD.replace('type = "point"', 'type = "laser"'), "lights[0]"),
    # issue 13: the stated ranges (inei.limits), one case per root cause
    "plane size 0": (GOOD.replace('"sphere"', '"plane"\nsize = 0'), "objects[0].size: must be > 0"),
    "box size -1": (GOOD.replace('"sphere"', '"box"\nsize = [1, -1, 1]'), "objects[0].size: must be > 0"),
    "plane size inf": (GOOD.replace('"sphere"', '"plane"\nsize = inf'), "objects[0].size: value must be finite"),
    "plane size nan": (GOOD.replace('"sphere"', '"plane"\nsize = nan'), "objects[0].size: value must be finite"),
    "box size of 2": (GOOD.replace('"sphere"', '"box"\nsize = [1, 1]'), "objects[0].size: a box size needs 3"),
    "plane subdivisions 1e5": (GOOD.replace('"sphere"', '"plane"\nsubdivisions = 100000'), "objects[0].subdivisions"),
    "plane subdivisions over budget": (GOOD.replace('"sphere"', '"plane"\nsubdivisions = 40000'),
                                       "objects[0].subdivisions: a plane of"),
    "teapot subdivisions 1e4": (GOOD.replace('"sphere"', '"teapot"\nsubdivisions = 10000'), "memory limit"),
    "sphere rings 1e7": (GOOD.replace('"sphere"', '"sphere"\nrings = 10000000'), "objects[0].rings"),
    "infinite intensity": (GOOD.replace("position = [1, 1, 3]", "position = [1, 1, 3]\nintensity = inf"),
                           "lights[0].intensity"),
    "light colour 1e308": (GOOD.replace("position = [1, 1, 3]", "position = [1, 1, 3]\ncolor = 1e308"),
                           "lights[0].color: must be <= 1e+06"),
    "huge diffuse": (GOOD.replace("diffuse = 0.5", "diffuse = 1e300"), "materials.m.diffuse"),
    "infinite spot exponent": (GOOD.replace('type = "point"', 'type = "spot"\nspot_exponent = inf'),
                               "lights[0].spot_exponent"),
    "envmap rotation inf": (GOOD.replace('type = "point"\nposition = [1, 1, 3]', 'type = "envmap"\npath = "x.hdr"\n'
                                         'rotation = inf'), "lights[0].rotation"),
    "sun 1e-300": (GOOD.replace('type = "point"\nposition = [1, 1, 3]', 'type = "sun"\nangular_diameter = 1e-300'),
                   "lights[0].angular_diameter"),
    "ior 1e-300": (GOOD.replace("diffuse = 0.5", "transmission = 1\nior = 1e-300"), "materials.m.ior"),
    "ior 1e300": (GOOD.replace("diffuse = 0.5", "transmission = 1\nior = 1e300"), "materials.m.ior"),
    "seed 2**63": (GOOD + "\n[render]\nseed = 9223372036854775808\n", "render.seed"),
    "max_depth 2**62": (GOOD + "\n[render]\nmax_depth = 4611686018427387904\n", "render.max_depth"),
    "spp 2**62": (GOOD + "\n[render]\nspp = 4611686018427387904\n", "render.spp"),
    "spp a float": (GOOD + "\n[render]\nspp = 2.0\n", "render.spp"),
    "resolution 1e6": (GOOD.replace("[16, 16]", "[1000000, 16]"), "camera.resolution"),
    "resolution over budget": (GOOD.replace("[16, 16]", "[65536, 65536]"), "camera.resolution: a 65536 x 65536"),
    "local spp over budget": (GOOD.replace("[16, 16]", "[1024, 1024]") + "\n[render]\nspp = 1048576\n",
                              "render.spp: 1048576 samples per pixel"),
    "too many lights": (GOOD + '\n[[lights]]\ntype = "point"\n' * 4097, "lights: List should have at most 4096"),
}


def run_cli(args):
    return CliRunner().invoke(app, [str(a) for a in args])


def assert_one_line_error(result, *fragments):
    assert result.exit_code == 2, result.output
    text = result.stderr.strip() if hasattr(result, "stderr") else result.output.strip()
    assert "\n" not in text, text
    assert "Traceback" not in text
    for fragment in fragments:
        assert fragment in text, text


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scene_files(tmp_path, case):
    text, fragment = CASES[case]
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    output = tmp_path / "out.png"
    result = run_cli(["render", scene, "-o", output])
    assert_one_line_error(result, str(scene), fragment)
    assert not output.exists()
    assert list(tmp_path.iterdir()) == [scene]  # nothing half-written either


def write_mesh_scene(tmp_path, mesh_name, mesh_text):
    (tmp_path / mesh_name).write_text(mesh_text)
    scene = tmp_path / "scene.toml"
    scene.write_text(GOOD.replace('primitive = "sphere"\nmaterial = "m"', f'mesh = "{mesh_name}"'))
    return scene


@pytest.mark.parametrize("name, text, fragment", [
    ("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "zero.obj"),
    ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "range.obj"),
    ("nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
    ("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "no faces"),
    ("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n", "garbage.ply"),
    ("points.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
])
def test_bad_meshes(tmp_path, name, text, fragment):
    scene = write_mesh_scene(tmp_path, name, text)
    output = tmp_path / "out.png"
    assert_one_line_error(run_cli(["render", scene, "-o", output]), fragment)
    assert not output.exists()


def test_missing_mtl_file_is_an_error(tmp_path):
    scene = write_mesh_scene(tmp_path, "tri.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    assert_one_line_error(run_cli(["render", scene, "-o", tmp_path / "out.png"]), "missing.mtl")


@pytest.mark.parametrize("asset, fragment", [
    ("tinyobjloader/models/issue-140-zero-face-idx.obj", "issue-140-zero-face-idx.obj"),
    ("tinyobjloader/models/invalid-relative-vertex-index.obj", "invalid-relative-vertex-index.obj"),
    ("trimesh/models/empty.obj", "empty.obj"),
    ("trimesh/models/empty.ply", "empty.ply"),
    ("assimp/test/models/PLY/issue623.ply", "no faces"),
])
def test_peer_edge_cases_through_the_cli(tmp_path, asset, fragment):
    scene = tmp_path / "scene.toml"
    scene.write_text(GOOD.replace('primitive = "sphere"\nmaterial = "m"', f'mesh = "{(ASSETS / asset).as_posix()}"'))
    assert_one_line_error(run_cli(["render", scene, "-o", tmp_path / "out.png"]), fragment)


@pytest.mark.parametrize("args, fragment", [
    (["--spp", "0"], "spp"),
    (["--size", "10by10"], "--size"),
    (["--specular", "cook-torrance"], "specular"),
    (["--convention", "directx"], "convention"),
    (["--shading", "toon"], "shading"),
])
def test_bad_overrides(tmp_path, args, fragment):
    scene = tmp_path / "scene.toml"
    scene.write_text(GOOD)
    output = tmp_path / "out.png"
    assert_one_line_error(run_cli(["render", scene, "-o", output, *args]), fragment)
    assert not output.exists()


def test_bad_output_suffix(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(GOOD)
    assert_one_line_error(run_cli(["render", scene, "-o", tmp_path / "out.gif"]), "-o")


def test_missing_scene_file(tmp_path):
    assert_one_line_error(run_cli(["render", tmp_path / "nope.toml", "-o", tmp_path / "o.png"]), "file not found")


@pytest.mark.slow
def test_real_process_exit_status_and_stderr(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(CASES["nan in a vector"][0])
    process = subprocess.run([sys.executable, "-m", "inei", "render", str(scene), "-o", str(tmp_path / "o.png")],
                             capture_output=True, text=True)
    assert process.returncode == 2
    assert process.stderr.count("\n") == 1 and "Traceback" not in process.stderr
    assert process.stderr.startswith(f"inei: {scene}: lights[0].position")


# --- signals, in a real process -------------------------------------------------------------

import os  # noqa: E402
import signal  # noqa: E402
import time  # noqa: E402

STARTUP_SECONDS = 0.4   # inside the imports of typer, numba and the kernels


def start_render(tmp_path, *args):
    scene = tmp_path / "scene.toml"
    scene.write_text(GOOD)
    return subprocess.Popen([sys.executable, "-m", "inei", "render", str(scene), *map(str, args)],
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
def test_ctrl_c_during_start_up_is_one_line_and_exit_130(tmp_path):
    process = start_render(tmp_path, "-o", tmp_path / "out.png", "--size", "512x512", "--spp", "16")
    time.sleep(STARTUP_SECONDS)
    process.send_signal(signal.SIGINT)
    stderr = process.communicate(timeout=120)[1]
    assert "wrote" not in stderr, "the render finished before the signal: start-up was not interrupted"
    assert process.returncode in (130, -signal.SIGINT)  # Python may leave by SIGINT itself: a shell shows 130
    assert stderr == "inei: interrupted\n"
    assert not (tmp_path / "out.png").exists()


@pytest.mark.slow
def test_sigterm_during_a_render_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    output = tmp_path / "out.exr"
    output.write_bytes(b"old")
    process = start_render(tmp_path, "-o", output, "--integrator", "path", "--size", "256x256",
                           "--spp", "100000", "--time", "60")
    time.sleep(3.0)
    process.send_signal(signal.SIGTERM)
    stderr = process.communicate(timeout=120)[1]
    assert process.returncode == 128 + signal.SIGTERM, stderr
    assert stderr == "inei: terminated\n"
    assert output.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.exr", "scene.toml"]
