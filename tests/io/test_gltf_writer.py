"""inei convert: a scene written as glTF and read back keeps what glTF can say."""
import math
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

from inei.api import load_scene
from inei.cli import app
from inei.io.gltf import read_gltf
from inei.io.gltf_writer import roughness_for_shininess, write_gltf
from inei.lights import DirectionalLight, PointLight, SpotLight
from inei.materials.metallic_roughness import blinn_exponent
from tests.paths import EXAMPLES

SCENE = """
[camera]
position = [1, 2, 6]
look_at = [0, 0, 0]
fov = 35
resolution = [320, 200]

[materials.red]
diffuse = [0.8, 0.1, 0.1]
specular = 0.04
shininess = 50
emission = [0, 3, 0]

[[lights]]
type = "point"
position = [2, 3, 4]
color = [1, 0.5, 0.25]
intensity = 2
distance_falloff = "windowed"
range = 12

[[lights]]
type = "spot"
position = [0, 4, 0]
direction = [0, -1, 0.2]
spot_cutoff = 40
cone_falloff = "smooth"
inner_cone = 25
distance_falloff = "windowed"

[[lights]]
type = "directional"
direction = [-1, -1, -1]
intensity = 0.5

[[objects]]
primitive = "sphere"
material = "red"
translate = [0, 1, 0]
"""


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_round_trip_keeps_lights_camera_and_materials(tmp_path, suffix):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    scene = load_scene(path)
    out = write_gltf(scene, tmp_path / f"scene{suffix}")
    back = read_gltf(out)
    assert [type(light) for light in back.lights] == [PointLight, SpotLight, DirectionalLight]
    for original, read in zip(scene.lights, back.lights):
        assert np.allclose(read.diffuse, original.diffuse)
        if not isinstance(original, DirectionalLight):
            assert np.allclose(read.position, original.position)
        if not isinstance(original, PointLight):
            assert np.allclose(read.direction, original.direction)
    assert back.lights[0].range == 12 and math.isinf(back.lights[1].range)
    assert back.lights[1].inner_cone == pytest.approx(25) and back.lights[1].spot_cutoff == pytest.approx(40)
    camera = back.camera
    assert camera.fov == pytest.approx(35) and np.allclose(camera.position, (1, 2, 6))
    assert np.allclose(camera.basis()[2], scene.camera.basis()[2]) and camera.aspect == pytest.approx(1.6, rel=1e-2)
    (material,) = back.mesh.materials
    assert material.diffuse == pytest.approx((0.8, 0.1, 0.1))
    assert material.emission == pytest.approx((0, 3, 0))
    assert np.allclose(back.mesh.positions, scene.objects[0].mesh.positions, atol=1e-6)


def test_roughness_inverts_the_blinn_rule():
    for shininess in (1.0, 10.0, 200.0):
        assert blinn_exponent(roughness_for_shininess(shininess)) == pytest.approx(shininess)


def test_convert_through_the_cli(tmp_path):
    out = tmp_path / "spot.glb"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = CliRunner().invoke(app, ["convert", str(EXAMPLES / "light_spot.toml"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert any(isinstance(light, SpotLight) for light in read_gltf(out).lights)
    bad = CliRunner().invoke(app, ["convert", str(EXAMPLES / "light_spot.toml"), "-o", str(tmp_path / "x.obj")])
    assert bad.exit_code == 2 and not (tmp_path / "x.obj").exists()
